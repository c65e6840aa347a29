#include "args.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <utility>

namespace v4d::cli {

namespace {

// The short options every command spells alike (gzip's and zstd's letters); a command accepts
// one where it accepts the long form.
constexpr std::pair<char, std::string_view> kShortOptions[] = {
    {'h', "--help"}, {'o', "--output"}, {'f', "--force"}, {'T', "--threads"}, {'q', "--quiet"}, {'v', "--verbose"},
};

std::string_view long_form(char letter) {
  for (const auto& [short_letter, long_name] : kShortOptions) {
    if (short_letter == letter) return long_name;
  }
  return {};
}

bool is_in(std::initializer_list<std::string_view> list, std::string_view s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

}  // namespace

void Args::add_switch(std::string_view flag) { values_[std::string(flag)] = ""; }

// "-fq" (switches), "-T2" or "-T 2", "-oFILE" or "-o FILE".
Status Args::parse_short(int argc, char** argv, int& i, const FlagSets& flags) {
  const std::string_view word = argv[i];
  for (size_t k = 1; k < word.size(); ++k) {
    const std::string_view flag = long_form(word[k]);
    const bool is_switch = flag == "--help" || is_in(flags.switches, flag);
    if (flag.empty() || (!is_switch && !is_in(flags.values, flag))) {
      return Status(ErrorCode::kInvalidArgument, "unknown option -" + std::string(1, word[k]));
    }
    if (is_switch) {
      add_switch(flag);
      continue;
    }
    if (k + 1 < word.size()) {
      values_[std::string(flag)] = std::string(word.substr(k + 1));
    } else {
      V4D_RETURN_ERROR_IF(i + 1 >= argc, ErrorCode::kInvalidArgument,
                          "-" + std::string(1, word[k]) + " needs a value");
      values_[std::string(flag)] = argv[++i];
    }
    return ok_status();
  }
  return ok_status();
}

// "--flag value", "--flag=value", "--switch".
Status Args::parse_long(int argc, char** argv, int& i, const FlagSets& flags) {
  const std::string_view word = argv[i];
  std::string_view flag = word, inline_value;
  bool has_inline = false;
  if (auto eq = word.find('='); eq != std::string_view::npos) {
    flag = word.substr(0, eq);
    inline_value = word.substr(eq + 1);
    has_inline = true;
  }
  if (flag == "--help" || is_in(flags.switches, flag)) {
    V4D_RETURN_ERROR_IF(has_inline, ErrorCode::kInvalidArgument, std::string(flag) + " takes no value");
    add_switch(flag);
    return ok_status();
  }
  V4D_RETURN_ERROR_IF(!is_in(flags.values, flag), ErrorCode::kInvalidArgument, "unknown option " + std::string(flag));
  if (has_inline) {
    values_[std::string(flag)] = std::string(inline_value);
  } else {
    V4D_RETURN_ERROR_IF(i + 1 >= argc, ErrorCode::kInvalidArgument, std::string(flag) + " needs a value");
    values_[std::string(flag)] = argv[++i];
  }
  return ok_status();
}

Result<Args> Args::parse(int argc, char** argv, std::initializer_list<std::string_view> value_flags,
                         std::initializer_list<std::string_view> switch_flags) {
  Args args;
  const FlagSets flags{value_flags, switch_flags};
  bool only_positional = false;
  for (int i = 0; i < argc; ++i) {
    const std::string_view word = argv[i];
    if (only_positional || word.size() < 2 || word[0] != '-') {  // "-" alone is stdin or stdout
      args.positional_.emplace_back(word);
    } else if (word == "--") {
      only_positional = true;
    } else if (word[1] != '-') {
      V4D_RETURN_IF_ERROR(args.parse_short(argc, argv, i, flags));
    } else {
      V4D_RETURN_IF_ERROR(args.parse_long(argc, argv, i, flags));
    }
  }
  return args;
}

std::optional<std::string> Args::value(std::string_view flag) const {
  auto it = values_.find(flag);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

bool Args::has(std::string_view flag) const { return values_.find(flag) != values_.end(); }

Result<uint64_t> parse_uint(std::string_view text, std::string_view what) {
  const std::string s(text);
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
  V4D_RETURN_ERROR_IF(s.empty() || s[0] == '-' || end != s.c_str() + s.size() || errno == ERANGE,
                      ErrorCode::kInvalidArgument,
                      std::string(what) + ": '" + s + "' is not a non-negative integer");
  return static_cast<uint64_t>(v);
}

Result<double> parse_double(std::string_view text, std::string_view what) {
  const std::string s(text);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  V4D_RETURN_ERROR_IF(s.empty() || end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v),
                      ErrorCode::kInvalidArgument,
                      std::string(what) + ": '" + s + "' is not a finite number");
  return v;
}

Result<std::vector<uint32_t>> parse_uint_list(std::string_view text, std::string_view what) {
  std::vector<uint32_t> out;
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    const std::string_view item = text.substr(start, comma == std::string_view::npos ? text.npos : comma - start);
    V4D_ASSIGN_OR_RETURN(uint64_t v, parse_uint(item, what));
    V4D_RETURN_ERROR_IF(v == 0 || v > UINT32_MAX, ErrorCode::kInvalidArgument,
                        std::string(what) + ": every entry must be in 1..2^32-1");
    out.push_back(static_cast<uint32_t>(v));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace v4d::cli
