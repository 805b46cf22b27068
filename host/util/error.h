#pragma once
// One error type for every host stage. The CLI catches it and prints exactly one line
// ("dpga <cmd>: error: <what>") with a non-zero exit, so bad input never yields a stack trace.
#include <stdexcept>
#include <string>

namespace dpga {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// Throws dpga::Error(msg) when cond is false. Use for input validation, not for invariants.
void require(bool cond, const std::string& msg);

}  // namespace dpga
