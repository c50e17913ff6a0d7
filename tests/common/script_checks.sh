# Checks shared by the shell tests (sourced, not run).
# field FILE PYTHON-EXPRESSION-OF-m: prints the value of the expression over the JSON file.
field() { /usr/bin/python3 -c 'import json, sys; m = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"; }
# expect WHAT GOT WANT: fails the test, naming WHAT, unless GOT equals WANT.
expect() {
  if [ "$2" != "$3" ]; then echo "FAIL: $1: expected '$3', got '$2'" >&2; exit 1; fi
}
