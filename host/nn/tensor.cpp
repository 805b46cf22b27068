#include "nn/tensor.h"

#include <set>

#include "nn/layer.h"
#include "util/error.h"

namespace dpga::nn {

std::string shape_str(const std::vector<int>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

template <typename T>
void require_rank(const Tensor<T>& t, int r, const char* what) {
  require(t.rank() == r, std::string(what) + ": expected rank " + std::to_string(r) + ", got " +
                             shape_str(t.shape));
}

template <typename T>
void ParamList<T>::check_unique_names() const {
  std::set<std::string> seen;
  for (auto& r : items_) require(seen.insert(r.name).second, "duplicate parameter name '" + r.name + "'");
}

template void require_rank(const Tensor<float>&, int, const char*);
template void require_rank(const Tensor<double>&, int, const char*);
template class ParamList<float>;
template class ParamList<double>;

}  // namespace dpga::nn
