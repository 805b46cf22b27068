#include "nn/gradcheck.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "nn/rng.h"
#include "util/error.h"

namespace dpga::nn {

GradCheckReport gradcheck(const std::function<double()>& loss, const std::vector<GradCheckEntry>& entries,
                          const GradCheckOptions& opt) {
  GradCheckReport rep;
  Rng rng(opt.seed, 0x9c);
  for (const GradCheckEntry& e : entries) {
    std::vector<size_t> idx;
    if (e.n <= static_cast<size_t>(opt.samples_per_entry)) {
      for (size_t i = 0; i < e.n; ++i) idx.push_back(i);
    } else {
      for (int s = 0; s < opt.samples_per_entry; ++s)
        idx.push_back(static_cast<size_t>(rng.next_u64() % e.n));
    }
    for (size_t i : idx) {
      const double v0 = e.value[i];
      e.value[i] = v0 + opt.eps;
      const double lp = loss();
      e.value[i] = v0 - opt.eps;
      const double lm = loss();
      e.value[i] = v0;
      const double num = (lp - lm) / (2 * opt.eps), a = e.analytic[i];
      const double abs_err = std::fabs(a - num);
      const double rel = abs_err / std::max({std::fabs(a), std::fabs(num), opt.floor});
      ++rep.checked;
      rep.max_abs_err = std::max(rep.max_abs_err, abs_err);
      if (rel > rep.max_rel_err || !std::isfinite(rel)) {
        rep.max_rel_err = std::isfinite(rel) ? rel : INFINITY;
        char buf[160];
        std::snprintf(buf, sizeof buf, "[%zu]: analytic %.10g, numeric %.10g", i, a, num);
        rep.worst = e.name + buf;
      }
    }
  }
  return rep;
}

std::vector<GradCheckEntry> entries_from(ParamList<double>& params) {
  std::vector<GradCheckEntry> out;
  for (auto& r : params.items())
    if (r.p->kind != ParamKind::Buffer && r.p->size() > 0)
      out.push_back({r.name, r.p->value.ptr(), r.p->grad.ptr(), r.p->size()});
  return out;
}

GradCheckEntry entry_for(const std::string& name, Tensor<double>& value, const Tensor<double>& grad) {
  require(value.size() == grad.size(), "gradcheck: gradient of '" + name + "' has the wrong size");
  return {name, value.ptr(), grad.ptr(), value.size()};
}

}  // namespace dpga::nn
