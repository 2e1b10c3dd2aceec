#include "nodes/flags.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace mimic::nodes {
namespace {

std::string Join(const std::vector<std::string>& items, const char* sep) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

std::string FormatDouble(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

Flags::Flags(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

void Flags::Add(Flag flag) {
  for (const Flag& f : flags_) {
    if (f.name == flag.name) throw std::logic_error("flag --" + flag.name + " declared twice");
  }
  flags_.push_back(std::move(flag));
}

void Flags::Int(const std::string& name, int* value, const std::string& help, int min, int max) {
  Flag f;
  f.name = name;
  f.help = help + " [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  f.default_text = std::to_string(*value);
  f.set = [name, value, min, max](const std::string& text) {
    errno = 0;
    char* end = nullptr;
    const long v = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno == ERANGE || v < min || v > max) {
      throw FlagError("--" + name + ": expected an integer in [" + std::to_string(min) + ", " +
                      std::to_string(max) + "], got '" + text + "'");
    }
    *value = static_cast<int>(v);
  };
  Add(std::move(f));
}

void Flags::Double(const std::string& name, double* value, const std::string& help, double min, double max) {
  Flag f;
  f.name = name;
  f.help = help + " [" + FormatDouble(min) + ", " + FormatDouble(max) + "]";
  f.default_text = FormatDouble(*value);
  f.set = [name, value, min, max](const std::string& text) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !std::isfinite(v) || v < min || v > max) {
      throw FlagError("--" + name + ": expected a number in [" + FormatDouble(min) + ", " +
                      FormatDouble(max) + "], got '" + text + "'");
    }
    *value = v;
  };
  Add(std::move(f));
}

void Flags::String(const std::string& name, std::string* value, const std::string& help,
                   std::vector<std::string> choices) {
  std::string h = help;
  if (!choices.empty()) h += " (" + Join(choices, "|") + ")";
  Flag f;
  f.name = name;
  f.help = h;
  f.default_text = *value;
  f.set = [name, value, choices](const std::string& text) {
    if (!choices.empty()) {
      bool ok = false;
      for (const std::string& c : choices) ok = ok || c == text;
      if (!ok) throw FlagError("--" + name + ": expected one of " + Join(choices, ", ") + ", got '" + text + "'");
    } else if (text.empty()) {
      throw FlagError("--" + name + ": expected a value, got an empty string");
    }
    *value = text;
  };
  Add(std::move(f));
}

void Flags::Bool(const std::string& name, bool* value, const std::string& help) {
  Flag f;
  f.name = name;
  f.help = help;
  f.default_text = *value ? "true" : "false";
  f.is_bool = true;
  f.set = [name, value](const std::string& text) {
    if (text == "true" || text == "on" || text == "1") {
      *value = true;
    } else if (text == "false" || text == "off" || text == "0") {
      *value = false;
    } else {
      throw FlagError("--" + name + ": expected true or false, got '" + text + "'");
    }
  };
  Add(std::move(f));
}

Flags::Result Flags::Parse(int argc, const char* const* argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(Help().c_str(), stdout);
      return kHelp;
    }
    if (arg.rfind("--", 0) != 0 || arg.size() == 2) {
      throw FlagError("unexpected argument '" + arg + "' (flags start with --; see --help)");
    }
    const size_t eq = arg.find('=');
    const std::string name = arg.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
    Flag* flag = nullptr;
    for (Flag& f : flags_) {
      if (f.name == name) flag = &f;
    }
    if (!flag) throw FlagError("--" + name + ": unknown flag (see --help)");
    if (eq != std::string::npos) {
      flag->set(arg.substr(eq + 1));
    } else if (flag->is_bool) {
      flag->set("true");
    } else {
      if (i + 1 >= argc) throw FlagError("--" + name + ": missing value");
      flag->set(argv[++i]);
    }
  }
  return kRun;
}

std::string Flags::Help() const {
  std::ostringstream out;
  out << "usage: " << program_ << " [flags]\n\n" << summary_ << "\n\nflags:\n";
  for (const Flag& f : flags_) {
    out << "  --" << f.name << (f.is_bool ? "" : " VALUE") << "\n      " << f.help
        << " (default: " << (f.default_text.empty() ? "none" : f.default_text) << ")\n";
  }
  out << "  --help\n      this text\n";
  return out.str();
}

}  // namespace mimic::nodes
