// A small command-line parser for v4d subcommands: positional arguments, "--flag value" (or
// "--flag=value") options and "--switch" flags, each subcommand naming the ones it accepts, and
// the short forms gzip users know (-h -o -f -T -q -v), which may be grouped ("-fq", "-T2").
#ifndef V4D_TOOLS_ARGS_H_
#define V4D_TOOLS_ARGS_H_

#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "v4d/status.h"

namespace v4d::cli {

class Args {
 public:
  // Parses argv[0..argc) (the words after the subcommand). Unknown flags, a value flag with no
  // value, or a switch given a value are kInvalidArgument. "--help"/"-h" is always a switch. A
  // short option is accepted where its long form is: -o --output, -f --force, -T --threads,
  // -q --quiet, -v --verbose.
  static Result<Args> parse(int argc, char** argv, std::initializer_list<std::string_view> value_flags,
                            std::initializer_list<std::string_view> switch_flags = {});

  const std::vector<std::string>& positional() const { return positional_; }
  std::optional<std::string> value(std::string_view flag) const;
  bool has(std::string_view flag) const;
  bool wants_help() const { return has("--help"); }

 private:
  struct FlagSets {
    std::initializer_list<std::string_view> values, switches;
  };
  Status parse_short(int argc, char** argv, int& i, const FlagSets& flags);
  Status parse_long(int argc, char** argv, int& i, const FlagSets& flags);
  void add_switch(std::string_view flag);

  std::vector<std::string> positional_;
  std::map<std::string, std::string, std::less<>> values_;
};

// "128,96,24,2" → {128, 96, 24, 2}; every entry a positive integer below 2^32.
Result<std::vector<uint32_t>> parse_uint_list(std::string_view text, std::string_view what);
Result<double> parse_double(std::string_view text, std::string_view what);
Result<uint64_t> parse_uint(std::string_view text, std::string_view what);

}  // namespace v4d::cli

#endif  // V4D_TOOLS_ARGS_H_
