// stmc::Error: the one exception type of the library. It carries a code and a message that
// names the offending file/line/field/tensor and says what to do about it.
#pragma once

#include <stdexcept>
#include <string>

namespace stmc {

enum class ErrorCode {
  kInvalidInput,  // user input (timeline, option, motion) rejected with a reason
  kIo,            // a file could not be read or written
  kFormat,        // a file is not in the format it claims (safetensors, npz, BVH, ...)
  kUnsupported,   // a valid input we do not handle
  kCancelled,     // the caller cancelled the job
  kInternal,      // a broken invariant: a bug in stmc
};

const char* error_code_name(ErrorCode code);

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const { return code_; }

 private:
  ErrorCode code_;
};

// Shorthands used throughout the library.
[[noreturn]] void throw_invalid(const std::string& message);
[[noreturn]] void throw_io(const std::string& message);
[[noreturn]] void throw_format(const std::string& message);
[[noreturn]] void throw_internal(const std::string& message);

}  // namespace stmc
