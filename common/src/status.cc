#include "v4d/status.h"

namespace v4d {

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kOk: return "ok";
    case ErrorCode::kInvalidArgument: return "invalid argument";
    case ErrorCode::kIoError: return "i/o error";
    case ErrorCode::kTruncated: return "truncated";
    case ErrorCode::kCorrupt: return "corrupt";
    case ErrorCode::kChecksumMismatch: return "checksum mismatch";
    case ErrorCode::kUnsupported: return "unsupported";
    case ErrorCode::kLimitExceeded: return "limit exceeded";
    case ErrorCode::kNotFound: return "not found";
    case ErrorCode::kInternal: return "internal error";
  }
  return "unknown error";
}

Status::Status(ErrorCode code, std::string message, int64_t byte_offset, std::string field)
    : code_(code), message_(std::move(message)), byte_offset_(byte_offset), field_(std::move(field)) {}

std::string Status::to_string() const {
  if (ok()) return "ok";
  std::string out = error_code_name(code_);
  out += ": ";
  out += message_;
  if (!field_.empty() || byte_offset_ >= 0) {
    out += " (";
    if (!field_.empty()) out += "field '" + field_ + "'";
    if (!field_.empty() && byte_offset_ >= 0) out += " ";
    if (byte_offset_ >= 0) out += "at byte " + std::to_string(byte_offset_);
    out += ")";
  }
  return out;
}

Status Status::with_context(std::string_view context) const {
  if (ok()) return *this;
  return Status(code_, std::string(context) + ": " + message_, byte_offset_, field_);
}

}  // namespace v4d
