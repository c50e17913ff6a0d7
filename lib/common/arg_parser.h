// Command-line parsing shared by every radarplace program.
//
// A program declares its options, then parses argv. Accepted forms:
//   --name value   --name=value   --flag   --list a b c   positional
// Unknown options, missing values and missing required options are errors
// naming the option, so a typo never silently falls back to a default.
//
// Not thread-safe; parse once at start-up.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace radarplace {

class ArgParser {
 public:
  ArgParser(std::string program, std::string summary);

  // A boolean switch: present means true.
  ArgParser& Flag(const std::string& name, const std::string& help);
  // An option taking one value. An empty default with required=false means "unset".
  ArgParser& Option(const std::string& name, const std::string& value_name,
                    const std::string& help, const std::string& default_value = "",
                    bool required = false);
  // An option taking one or more values (until the next "--option"); may repeat.
  ArgParser& List(const std::string& name, const std::string& value_name,
                  const std::string& help, bool required = false);
  // A positional argument, in declaration order; all declared positionals are required.
  ArgParser& Positional(const std::string& name, const std::string& help);

  // Parses argv[first..argc). "--help"/"-h" sets help_requested() and returns OK.
  absl::Status Parse(int argc, char** argv, int first = 1);
  absl::Status Parse(const std::vector<std::string>& args);

  // For a command's entry point: parses `args`; on an error prints it and the usage to
  // stderr and returns 2, on --help prints the usage to stdout and returns 0; returns
  // nullopt when the command should go on.
  std::optional<int> ParseOrExitCode(const std::vector<std::string>& args);

  bool help_requested() const { return help_requested_; }
  std::string Usage() const;

  // A command's own errors, after parsing. Each writes "<program>: <message>" to stderr,
  // naming the program once (this parser's own messages already start with it).
  // UsageError then prints the usage and returns 2: the command line asks for something
  // that cannot be done as written. Failure returns 1: what was asked could not be done
  // (a missing file, a failed write, a malformed foray).
  int UsageError(absl::string_view message) const;
  int Failure(absl::string_view message) const;
  int Failure(const absl::Status& status) const { return Failure(status.message()); }

  bool Has(const std::string& name) const;  // given on the command line (or has a default)
  bool GetBool(const std::string& name) const;
  std::string Get(const std::string& name) const;
  std::vector<std::string> GetList(const std::string& name) const;
  absl::StatusOr<int64_t> GetInt(const std::string& name) const;
  absl::StatusOr<double> GetDouble(const std::string& name) const;

 private:
  // `message` with "<program>: " in front unless it already starts so.
  std::string NamedByProgram(absl::string_view message) const;

  enum class Kind { kFlag, kOption, kList };
  struct Spec {
    Kind kind;
    std::string value_name;
    std::string help;
    std::string default_value;
    bool required = false;
  };
  const Spec* Find(const std::string& name) const;

  std::string program_;
  std::string summary_;
  std::vector<std::string> order_;  // options in declaration order, for Usage()
  std::map<std::string, Spec> specs_;
  std::vector<std::pair<std::string, std::string>> positionals_;  // name, help
  std::map<std::string, std::vector<std::string>> values_;
  bool help_requested_ = false;
};

}  // namespace radarplace
