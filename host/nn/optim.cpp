#include "nn/optim.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace dpga::nn {

template <typename T>
AdamW<T>::AdamW(const ParamList<T>& params, const AdamWConfig& cfg) : params_(params), cfg_(cfg) {
  m.resize(params.size());
  v.resize(params.size());
  for (size_t i = 0; i < params.size(); ++i) {
    const size_t n = params[i].p->kind == ParamKind::Buffer ? 0 : params[i].p->size();
    m[i].assign(n, T(0));
    v[i].assign(n, T(0));
  }
}

template <typename T>
void AdamW<T>::step(double lr) {
  require(m.size() == params_.size(), "AdamW: the parameter list changed after construction");
  ++t;
  const double bc1 = 1.0 - std::pow(cfg_.beta1, static_cast<double>(t));
  const double bc2_sqrt = std::sqrt(1.0 - std::pow(cfg_.beta2, static_cast<double>(t)));
  const T step_size = static_cast<T>(lr / bc1), inv_bc2 = static_cast<T>(1.0 / bc2_sqrt);
  const T b1 = static_cast<T>(cfg_.beta1), b2 = static_cast<T>(cfg_.beta2), eps = static_cast<T>(cfg_.eps);
  for (size_t i = 0; i < params_.size(); ++i) {
    Parameter<T>& p = *params_[i].p;
    if (p.kind == ParamKind::Buffer) continue;
    const bool decay = cfg_.decay_all || p.kind == ParamKind::Weight;
    const T keep = static_cast<T>(1.0 - lr * (decay ? cfg_.weight_decay : 0.0));
    T* w = p.value.ptr();
    const T* g = p.grad.ptr();
    T* mi = m[i].data();
    T* vi = v[i].data();
    const long n = static_cast<long>(p.size());
#pragma omp parallel for schedule(static) if (n > 65536)
    for (long j = 0; j < n; ++j) {
      w[j] *= keep;
      mi[j] = b1 * mi[j] + (T(1) - b1) * g[j];
      vi[j] = b2 * vi[j] + (T(1) - b2) * g[j] * g[j];
      w[j] -= step_size * mi[j] / (std::sqrt(vi[j]) * inv_bc2 + eps);
    }
  }
}

double cosine_schedule_with_warmup(int64_t step, int64_t warmup, int64_t total, double base_lr, double num_cycles) {
  if (step < warmup) return base_lr * static_cast<double>(step) / static_cast<double>(std::max<int64_t>(1, warmup));
  const double progress =
      static_cast<double>(step - warmup) / static_cast<double>(std::max<int64_t>(1, total - warmup));
  return base_lr * std::max(0.0, 0.5 * (1.0 + std::cos(M_PI * num_cycles * 2.0 * progress)));
}

double ema_decay(int64_t optimization_step, const EmaConfig& cfg) {
  const int64_t s = std::max<int64_t>(0, optimization_step - cfg.update_after_step - 1);
  if (s <= 0) return 0.0;
  const double value = 1.0 - std::pow(1.0 + static_cast<double>(s) / cfg.inv_gamma, -cfg.power);
  return std::max(cfg.min_value, std::min(value, cfg.max_value));
}

template <typename T>
Ema<T>::Ema(const ParamList<T>& params, const EmaConfig& cfg, std::vector<bool> copy_only)
    : params_(params), cfg_(cfg), copy_only_(std::move(copy_only)) {
  if (copy_only_.empty()) copy_only_.assign(params.size(), false);
  require(copy_only_.size() == params.size(), "Ema: copy_only has the wrong size");
  averaged.resize(params.size());
  for (size_t i = 0; i < params.size(); ++i) averaged[i] = params[i].p->value;
}

template <typename T>
void Ema<T>::step() {
  require(averaged.size() == params_.size(), "Ema: the parameter list changed after construction");
  decay_ = ema_decay(optimization_step, cfg_);
  const T d = static_cast<T>(decay_), od = static_cast<T>(1.0 - decay_);
  for (size_t i = 0; i < params_.size(); ++i) {
    const Parameter<T>& p = *params_[i].p;
    Tensor<T>& a = averaged[i];
    if (p.kind == ParamKind::Buffer || copy_only_[i]) {
      a.data = p.value.data;
      continue;
    }
    for (size_t j = 0; j < a.size(); ++j) a[j] = d * a[j] + od * p.value[j];
  }
  ++optimization_step;
}

template <typename T>
void Ema<T>::copy_to(ParamList<T>& params) const {
  require(params.size() == averaged.size(), "Ema::copy_to: parameter lists differ");
  for (size_t i = 0; i < params.size(); ++i) {
    require(params[i].p->value.same_shape(averaged[i]), "Ema::copy_to: shape of " + params[i].name + " differs");
    params[i].p->value.data = averaged[i].data;
  }
}

template <typename T>
double clip_grad_norm(ParamList<T>& params, double max_norm) {
  double sq = 0;
  for (auto& r : params.items())
    if (r.p->kind != ParamKind::Buffer)
      for (T g : r.p->grad.data) sq += static_cast<double>(g) * g;
  const double total = std::sqrt(sq);
  const double coef = max_norm / (total + 1e-6);
  if (coef < 1.0)
    for (auto& r : params.items())
      if (r.p->kind != ParamKind::Buffer)
        for (T& g : r.p->grad.data) g = static_cast<T>(g * coef);
  return total;
}

template class AdamW<float>;
template class AdamW<double>;
template class Ema<float>;
template class Ema<double>;
template double clip_grad_norm(ParamList<float>&, double);
template double clip_grad_norm(ParamList<double>&, double);

}  // namespace dpga::nn
