#pragma once
/// Command-line flags of the nodes: declared once with their help text and valid range, parsed and
/// validated in one place (STYLE habit 10). Errors name the flag: "--rate: expected a number in
/// [1, 5000], got 'fast'".
///
///   Flags flags("mimic-limiter", "Limits body poses to DB's joint limits.");
///   flags.Double("timeout", &config.timeout, "upstream silence before holding, s", 0.001, 10.0);
///   if (flags.Parse(argc, argv) == Flags::kHelp) return 0;   // throws FlagError on bad input
///
/// Accepted forms: --name value, --name=value; a bool flag alone means true (--name=false too).

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace mimic::nodes {

/// A bad command line; the message names the flag.
class FlagError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Flags {
 public:
  enum Result { kRun, kHelp };

  Flags(std::string program, std::string summary);

  /// An integer flag in [min, max].
  void Int(const std::string& name, int* value, const std::string& help, int min, int max);
  /// A real flag in [min, max] (finite).
  void Double(const std::string& name, double* value, const std::string& help, double min, double max);
  /// A string flag; `choices` non-empty restricts it to those values.
  void String(const std::string& name, std::string* value, const std::string& help,
              std::vector<std::string> choices = {});
  /// A boolean flag: --name, --name=true|false|on|off|1|0.
  void Bool(const std::string& name, bool* value, const std::string& help);

  /// Parses argv[1..]; kHelp after printing the help for --help / -h. Throws FlagError for an unknown
  /// flag, a missing or invalid value, or a positional argument.
  Result Parse(int argc, const char* const* argv);
  /// The help text: usage, summary, every flag with its default.
  std::string Help() const;

 private:
  struct Flag {
    std::string name;
    std::string help;
    std::string default_text;
    bool is_bool = false;
    std::function<void(const std::string&)> set;  // throws FlagError naming the flag
  };
  void Add(Flag flag);

  std::string program_;
  std::string summary_;
  std::vector<Flag> flags_;
};

}  // namespace mimic::nodes
