#include "lib/common/arg_parser.h"

#include <cstdio>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace radarplace {

ArgParser::ArgParser(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

ArgParser& ArgParser::Flag(const std::string& name, const std::string& help) {
  specs_[name] = Spec{Kind::kFlag, "", help, "", false};
  order_.push_back(name);
  return *this;
}

ArgParser& ArgParser::Option(const std::string& name, const std::string& value_name,
                             const std::string& help, const std::string& default_value,
                             bool required) {
  specs_[name] = Spec{Kind::kOption, value_name, help, default_value, required};
  order_.push_back(name);
  return *this;
}

ArgParser& ArgParser::List(const std::string& name, const std::string& value_name,
                           const std::string& help, bool required) {
  specs_[name] = Spec{Kind::kList, value_name, help, "", required};
  order_.push_back(name);
  return *this;
}

ArgParser& ArgParser::Positional(const std::string& name, const std::string& help) {
  positionals_.emplace_back(name, help);
  return *this;
}

const ArgParser::Spec* ArgParser::Find(const std::string& name) const {
  auto it = specs_.find(name);
  return it == specs_.end() ? nullptr : &it->second;
}

absl::Status ArgParser::Parse(int argc, char** argv, int first) {
  std::vector<std::string> args;
  for (int i = first; i < argc; ++i) args.emplace_back(argv[i]);
  return Parse(args);
}

absl::Status ArgParser::Parse(const std::vector<std::string>& args) {
  values_.clear();
  size_t next_positional = 0;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      help_requested_ = true;
      return absl::OkStatus();
    }
    if (arg.rfind("--", 0) != 0 || arg.size() == 2) {
      if (next_positional >= positionals_.size()) {
        return absl::InvalidArgumentError(
            absl::StrCat(program_, ": unexpected argument '", arg, "' (see --help)"));
      }
      values_[positionals_[next_positional++].first].push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::string inline_value;
    bool has_inline = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_inline = true;
    }
    const Spec* spec = Find(name);
    if (spec == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat(program_, ": unknown option '--", name, "' (see --help)"));
    }
    auto& slot = values_[name];
    switch (spec->kind) {
      case Kind::kFlag:
        if (has_inline && inline_value != "true" && inline_value != "false") {
          return absl::InvalidArgumentError(absl::StrCat(
              program_, ": --", name, " is a switch; expected no value, got '", inline_value, "'"));
        }
        slot = {has_inline ? inline_value : "true"};
        break;
      case Kind::kOption:
        if (!has_inline) {
          if (i + 1 >= args.size() || args[i + 1].rfind("--", 0) == 0) {
            return absl::InvalidArgumentError(absl::StrCat(
                program_, ": --", name, " expects a value <", spec->value_name, ">"));
          }
          inline_value = args[++i];
        }
        slot = {inline_value};
        break;
      case Kind::kList:
        if (has_inline) slot.push_back(inline_value);
        while (i + 1 < args.size() && args[i + 1].rfind("--", 0) != 0) slot.push_back(args[++i]);
        if (slot.empty()) {
          return absl::InvalidArgumentError(absl::StrCat(
              program_, ": --", name, " expects one or more values <", spec->value_name, ">"));
        }
        break;
    }
  }
  if (next_positional < positionals_.size()) {
    return absl::InvalidArgumentError(absl::StrCat(program_, ": missing argument <",
                                                   positionals_[next_positional].first,
                                                   "> (see --help)"));
  }
  for (const auto& name : order_) {
    const Spec& spec = specs_.at(name);
    if (spec.required && !values_.count(name)) {
      return absl::InvalidArgumentError(
          absl::StrCat(program_, ": missing required option --", name, " (see --help)"));
    }
  }
  return absl::OkStatus();
}

std::optional<int> ArgParser::ParseOrExitCode(const std::vector<std::string>& args) {
  if (absl::Status status = Parse(args); !status.ok()) {
    std::fprintf(stderr, "%s\n\n%s", std::string(status.message()).c_str(), Usage().c_str());
    return 2;
  }
  if (help_requested_) {
    std::printf("%s", Usage().c_str());
    return 0;
  }
  return std::nullopt;
}

std::string ArgParser::NamedByProgram(absl::string_view message) const {
  if (absl::StartsWith(message, absl::StrCat(program_, ": "))) return std::string(message);
  return absl::StrCat(program_, ": ", message);
}

int ArgParser::UsageError(absl::string_view message) const {
  std::fprintf(stderr, "%s\n\n%s", NamedByProgram(message).c_str(), Usage().c_str());
  return 2;
}

int ArgParser::Failure(absl::string_view message) const {
  std::fprintf(stderr, "%s\n", NamedByProgram(message).c_str());
  return 1;
}

std::string ArgParser::Usage() const {
  std::ostringstream out;
  out << "usage: " << program_;
  for (const auto& [name, help] : positionals_) out << " <" << name << ">";
  if (!order_.empty()) out << " [options]";
  out << "\n\n" << summary_ << "\n";
  if (!positionals_.empty()) {
    out << "\narguments:\n";
    for (const auto& [name, help] : positionals_) out << "  " << name << "\n      " << help << "\n";
  }
  if (!order_.empty()) {
    out << "\noptions:\n";
    for (const auto& name : order_) {
      const Spec& spec = specs_.at(name);
      out << "  --" << name;
      if (spec.kind == Kind::kOption) out << " <" << spec.value_name << ">";
      if (spec.kind == Kind::kList) out << " <" << spec.value_name << ">...";
      if (spec.required) out << "   (required)";
      out << "\n      " << spec.help;
      if (!spec.default_value.empty()) out << " [default: " << spec.default_value << "]";
      out << "\n";
    }
  }
  out << "  --help\n      show this help\n";
  return out.str();
}

bool ArgParser::Has(const std::string& name) const {
  if (values_.count(name)) return true;
  const Spec* spec = Find(name);
  return spec != nullptr && !spec->default_value.empty();
}

bool ArgParser::GetBool(const std::string& name) const {
  auto it = values_.find(name);
  return it != values_.end() && !it->second.empty() && it->second.front() == "true";
}

std::string ArgParser::Get(const std::string& name) const {
  auto it = values_.find(name);
  if (it != values_.end() && !it->second.empty()) return it->second.front();
  const Spec* spec = Find(name);
  return spec ? spec->default_value : "";
}

std::vector<std::string> ArgParser::GetList(const std::string& name) const {
  auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

absl::StatusOr<int64_t> ArgParser::GetInt(const std::string& name) const {
  int64_t value = 0;
  const std::string text = Get(name);
  if (!absl::SimpleAtoi(text, &value)) {
    return absl::InvalidArgumentError(
        absl::StrCat(program_, ": --", name, " expects an integer, got '", text, "'"));
  }
  return value;
}

absl::StatusOr<double> ArgParser::GetDouble(const std::string& name) const {
  double value = 0;
  const std::string text = Get(name);
  if (!absl::SimpleAtod(text, &value)) {
    return absl::InvalidArgumentError(
        absl::StrCat(program_, ": --", name, " expects a number, got '", text, "'"));
  }
  return value;
}

}  // namespace radarplace
