// The one error model of v4d: every fallible call returns a Status or a Result<T>.
//
// A Status carries a stable code, a human-readable message and, for errors found in a file, the
// byte offset and the name of the field at fault. Codes are a stable enum: programs may switch on
// them; messages are for people and may change. "Truncated" (the data ends early) is a different
// code from "corrupt" (the bytes are there but wrong), so a streaming reader can ask for more data.
#ifndef V4D_STATUS_H_
#define V4D_STATUS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace v4d {

// Stable error codes. Values are part of the API: never renumber, only append.
enum class ErrorCode : uint8_t {
  kOk = 0,
  kInvalidArgument = 1,   // the caller passed something out of range (bad option, bad dims)
  kIoError = 2,           // the operating system refused (open, read, write, rename, fsync)
  kTruncated = 3,         // the data ends before a complete structure
  kCorrupt = 4,           // the bytes are present but violate the format
  kChecksumMismatch = 5,  // a CRC-32 does not match the bytes it covers
  kUnsupported = 6,       // valid but not handled: an unknown version, a voxel type we lack
  kLimitExceeded = 7,     // would need more memory or time than the configured limits allow
  kNotFound = 8,          // a named file, step or key does not exist
  kInternal = 9,          // a bug in v4d: please report it
};

// "ok", "invalid argument", ... — stable, lower case, for messages and logs.
const char* error_code_name(ErrorCode code);

class [[nodiscard]] Status {
 public:
  // The default Status is success.
  Status() = default;
  // byte_offset < 0 means "not located in a file".
  Status(ErrorCode code, std::string message, int64_t byte_offset = -1, std::string field = {});

  bool ok() const { return code_ == ErrorCode::kOk; }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // Absolute byte offset in the input where the problem was found, or -1.
  int64_t byte_offset() const { return byte_offset_; }
  // Name of the on-disk field at fault (as the spec names it), or empty.
  const std::string& field() const { return field_; }

  // "corrupt: bad magic (field 'magic' at byte 0)"
  std::string to_string() const;
  // The same error with "context: " in front of the message, e.g. the file name.
  Status with_context(std::string_view context) const;

  friend bool operator==(const Status&, const Status&) = default;

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
  int64_t byte_offset_ = -1;
  std::string field_;
};

inline Status ok_status() { return Status(); }

// A value or the Status saying why there is none. Constructing a Result from an OK Status is a
// bug and yields an kInternal error instead.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  Result(Status status)                          // NOLINT(google-explicit-constructor)
      : state_(status.ok() ? Status(ErrorCode::kInternal, "Result built from an OK status")
                           : std::move(status)) {}

  bool ok() const { return std::holds_alternative<T>(state_); }
  // The error, or an OK Status when there is a value.
  Status status() const { return ok() ? Status() : std::get<Status>(state_); }

  // Precondition: ok().
  T& value() & { return std::get<T>(state_); }
  const T& value() const& { return std::get<T>(state_); }
  T&& value() && { return std::get<T>(std::move(state_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Status> state_;
};

}  // namespace v4d

#define V4D_STATUS_CONCAT_INNER_(a, b) a##b
#define V4D_STATUS_CONCAT_(a, b) V4D_STATUS_CONCAT_INNER_(a, b)

// Returns the Status of `expr` from the enclosing function if it is an error.
#define V4D_RETURN_IF_ERROR(expr)                   \
  do {                                              \
    ::v4d::Status v4d_status_ = (expr);             \
    if (!v4d_status_.ok()) return v4d_status_;      \
  } while (0)

// `lhs = value of expr`, or returns its error from the enclosing function.
#define V4D_ASSIGN_OR_RETURN(lhs, expr) \
  V4D_ASSIGN_OR_RETURN_IMPL_(V4D_STATUS_CONCAT_(v4d_result_, __LINE__), lhs, expr)
#define V4D_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                               \
  if (!tmp.ok()) return tmp.status();              \
  lhs = std::move(tmp).value()

// Returns Status(code, args...) from the enclosing function when `cond` holds. One readable line
// per check, after zstd's RETURN_ERROR_IF.
#define V4D_RETURN_ERROR_IF(cond, code, ...) \
  do {                                       \
    if (cond) return ::v4d::Status((code), __VA_ARGS__); \
  } while (0)

#endif  // V4D_STATUS_H_
