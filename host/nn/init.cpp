#include "nn/init.h"

#include <cmath>

namespace dpga::nn {

template <typename T>
void init_uniform(Parameter<T>& p, double bound, Rng& rng) {
  for (T& v : p.value.data) v = static_cast<T>(rng.uniform(-bound, bound));
}

template <typename T>
void init_kaiming_uniform(Parameter<T>& p, int fan_in, Rng& rng) {
  // gain = sqrt(2 / (1 + a^2)) with a = sqrt(5) -> sqrt(1/3); bound = sqrt(3) * gain / sqrt(fan_in).
  init_uniform(p, fan_in > 0 ? 1.0 / std::sqrt(static_cast<double>(fan_in)) : 0.0, rng);
}

template <typename T>
void init_xavier_uniform(Parameter<T>& p, int fan_in, int fan_out, Rng& rng) {
  init_uniform(p, std::sqrt(6.0 / static_cast<double>(fan_in + fan_out)), rng);
}

template <typename T>
void init_constant(Parameter<T>& p, T v) {
  p.value.fill(v);
}

#define DPGA_INST(T)                                                  \
  template void init_uniform(Parameter<T>&, double, Rng&);            \
  template void init_kaiming_uniform(Parameter<T>&, int, Rng&);       \
  template void init_xavier_uniform(Parameter<T>&, int, int, Rng&);   \
  template void init_constant(Parameter<T>&, T);
DPGA_INST(float)
DPGA_INST(double)
#undef DPGA_INST

}  // namespace dpga::nn
