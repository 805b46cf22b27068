#include "util/error.h"

namespace dpga {
void require(bool cond, const std::string& msg) {
  if (!cond) throw Error(msg);
}
}  // namespace dpga
