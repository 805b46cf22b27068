#pragma once
// PyTorch's default initialisations, drawn from the project's own Rng (so values differ from
// PyTorch's, the distributions do not).
//   kaiming_uniform(a = sqrt(5)) : U(-1/sqrt(fan_in), 1/sqrt(fan_in))   conv / linear weights
//   bias                          : U(-1/sqrt(fan_in), 1/sqrt(fan_in))   conv / linear biases
//   xavier_uniform                : U(-sqrt(6/(fan_in+fan_out)), +...)  MHA in_proj
//   norm layers                   : weight 1, bias 0
#include "nn/layer.h"
#include "nn/rng.h"

namespace dpga::nn {

template <typename T>
void init_uniform(Parameter<T>& p, double bound, Rng& rng);
template <typename T>
void init_kaiming_uniform(Parameter<T>& p, int fan_in, Rng& rng);  // bound 1/sqrt(fan_in)
template <typename T>
void init_xavier_uniform(Parameter<T>& p, int fan_in, int fan_out, Rng& rng);
template <typename T>
void init_constant(Parameter<T>& p, T v);

}  // namespace dpga::nn
