#pragma once
// Generic finite-difference gradient checker (double precision).
//
// The caller computes the analytic gradient once (forward, then backward with dL/dy), then
// hands over (a) a closure that recomputes the scalar loss from the current values and (b) the
// values to probe with their analytic gradients: any mix of parameters and inputs. For a random
// sample of the entries of each, the checker evaluates the central difference
//   n = (L(v + eps) - L(v - eps)) / (2 eps)
// restores v, and compares  rel = |a - n| / max(|a|, |n|, floor).
// Modules with parameters anywhere in a model are covered by listing them (entries_from).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "nn/layer.h"

namespace dpga::nn {

struct GradCheckEntry {
  std::string name;
  double* value;          // perturbed in place (restored afterwards)
  const double* analytic; // dL/dvalue computed by backward
  size_t n;
};

struct GradCheckOptions {
  int samples_per_entry = 24;  // all entries when n <= this
  double eps = 1e-5;
  double floor = 1e-4;         // denominator floor: gradients below it are compared absolutely
  uint64_t seed = 1;
};

struct GradCheckReport {
  double max_rel_err = 0.0;
  double max_abs_err = 0.0;
  std::string worst;  // "name[index]: analytic a, numeric n"
  int checked = 0;
};

GradCheckReport gradcheck(const std::function<double()>& loss, const std::vector<GradCheckEntry>& entries,
                          const GradCheckOptions& opt = {});

// Entries for every trainable parameter of a list (values and grads).
std::vector<GradCheckEntry> entries_from(ParamList<double>& params);
// An entry for an input tensor with its assigned gradient.
GradCheckEntry entry_for(const std::string& name, Tensor<double>& value, const Tensor<double>& grad);

}  // namespace dpga::nn
