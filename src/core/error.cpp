#include "stmc/error.h"

namespace stmc {

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidInput:
      return "invalid input";
    case ErrorCode::kIo:
      return "i/o error";
    case ErrorCode::kFormat:
      return "format error";
    case ErrorCode::kUnsupported:
      return "unsupported";
    case ErrorCode::kCancelled:
      return "cancelled";
    case ErrorCode::kInternal:
      return "internal error";
  }
  return "error";
}

void throw_invalid(const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, message);
}
void throw_io(const std::string& message) {
  throw Error(ErrorCode::kIo, message);
}
void throw_format(const std::string& message) {
  throw Error(ErrorCode::kFormat, message);
}
void throw_internal(const std::string& message) {
  throw Error(ErrorCode::kInternal, message);
}

}  // namespace stmc
