#!/usr/bin/env bash
# The client must stay thin: neither radarplace-client nor the health probe may load
# libtorch or OpenBLAS, or contain FAISS (a static library, so look at the symbols).
#   link_check.sh BINARY...
set -euo pipefail
status=0
for binary in "$@"; do
  if objdump -p "$binary" | grep -E 'NEEDED +(libtorch|libc10|libopenblas|libblas|liblapack|libgomp|libfaiss)'; then
    echo "link_check: $binary loads a library the client must not depend on" >&2
    status=1
  fi
  # Captured first: under pipefail, grep -q closing the pipe at the first match would
  # fail nm with SIGPIPE and turn a found symbol into "not found".
  symbols=$(nm -C "$binary" 2>/dev/null || true)
  if grep -qE ' (faiss|torch|at|c10)::' <<<"$symbols"; then
    echo "link_check: $binary contains faiss/torch symbols" >&2
    status=1
  fi
done
exit $status
