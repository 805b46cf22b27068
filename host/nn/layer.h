#pragma once
// ============================================================================================
// The layer contract of host/nn (every layer in this directory follows it; read it first).
// ============================================================================================
//
// Shape and scalar. Every layer is a class template on the scalar T, explicitly instantiated
// for float (training) and double (finite-difference checks) in its .cpp file. Tensors are
// dense row-major (tensor.h lists the layouts). Each header states its shapes in a legend:
//   B batch, C channels, H/W height/width, L length/tokens, E embedding, F features.
//
// forward(x..., y) — computes the output into the caller's tensor y (resized by the layer) and
//   caches what backward needs. What is cached is written next to each layer; by default a layer
//   caches a POINTER to its input(s), so THE CALLER KEEPS EACH INPUT ALIVE AND UNCHANGED until
//   that layer's backward has run (llm.c style: the model owns all activations). Layers that
//   need derived values (BatchNorm's normalised input, MaxPool's argmax, Dropout's mask,
//   attention's probabilities) store them in layer-owned buffers that are reused every step.
//   Calling forward twice before one backward overwrites the cache: a module used twice in
//   one graph (e.g. the same backbone on two observation steps) is run on the concatenated
//   batch, or as two instances that share Parameter objects (see "shared parameters").
//
// backward(dy, dx...) — given dL/dy (same shape as y):
//   * input gradients are ASSIGNED: dx is resized and overwritten (never read). Outputs never
//     alias inputs (forward(x, x) is rejected with dpga::Error); element-wise layers accept
//     dx == dy, shape-changing ones reject it. When an
//     activation feeds several consumers, the caller sums their dx (ops.h: add_into).
//     Passing nullptr for dx (where the signature takes a pointer) skips that computation
//     (e.g. the first conv, whose input is the image).
//   * parameter gradients are ACCUMULATED: p.grad += dL/dp. The training loop zeroes them
//     once per step (ParamList::zero_grad), so gradient accumulation over micro-batches and
//     parameters shared by several uses both work without special cases.
//   backward must follow the forward whose cache it uses, with the same mode.
//
// Memory ownership. A layer owns its Parameters (value + grad) and its caches and workspaces
// (std::vector, grown on first use, reused afterwards; no allocation in steady state). The
// caller owns inputs, outputs and input gradients. ParamList holds non-owning pointers.
//
// Modes. set_training(true) (the default) selects batch statistics in BatchNorm and active
// Dropout; set_training(false) selects running statistics and identity dropout. Other
// layers behave the same in both modes. Backward is defined in both modes.
//
// Threading. Layers parallelise internally with OpenMP (over batch samples or channels) using
// static schedules; every output element is produced by one thread, and reductions across
// threads (parameter gradients of conv / linear, BatchNorm statistics) are summed in a fixed
// order, so results are bitwise deterministic for a fixed thread count (OMP_NUM_THREADS).
// Layers are not re-entrant: one forward/backward at a time per layer object.
//
// Parameters. Parameter<T> = {value, grad, kind}. kind says how optimisers treat it:
//   Weight (AdamW decays it), NoDecay (biases, norm affine, embeddings/queries),
//   Buffer (BatchNorm running statistics: no grad, not optimised, copied by EMA and checkpoints).
// collect(list, prefix) registers a layer's parameters under "prefix.name", so optimisers,
// checkpoints, EMA and the finite-difference checker iterate over one flat list.
// ============================================================================================
#include <string>
#include <vector>

#include "nn/tensor.h"

namespace dpga::nn {

enum class ParamKind { Weight, NoDecay, Buffer };

template <typename T>
struct Parameter {
  Tensor<T> value;
  Tensor<T> grad;  // same shape as value (empty for buffers)
  ParamKind kind = ParamKind::Weight;

  void init_shape(const std::vector<int>& shape, ParamKind k) {
    kind = k;
    value.resize(shape);
    value.fill(T(0));
    if (k == ParamKind::Buffer)
      grad.resize(std::vector<int>{0});
    else
      grad.zeros_like(value);
  }
  size_t size() const { return value.size(); }
};

template <typename T>
struct ParamRef {
  std::string name;
  Parameter<T>* p;
};

template <typename T>
class ParamList {
 public:
  void add(const std::string& name, Parameter<T>& p) { items_.push_back({name, &p}); }
  const std::vector<ParamRef<T>>& items() const { return items_; }
  size_t size() const { return items_.size(); }
  const ParamRef<T>& operator[](size_t i) const { return items_[i]; }
  // Zeroes every gradient (call once per training step, before backward).
  void zero_grad() {
    for (auto& r : items_) r.p->grad.fill(T(0));
  }
  // Number of scalars in trainable parameters (Weight + NoDecay).
  size_t trainable_count() const {
    size_t n = 0;
    for (auto& r : items_)
      if (r.p->kind != ParamKind::Buffer) n += r.p->size();
    return n;
  }
  // Throws dpga::Error naming the parameter when two entries share a name.
  void check_unique_names() const;

 private:
  std::vector<ParamRef<T>> items_;
};

// "a" + "b" -> "a.b"; "" + "b" -> "b".
inline std::string join_name(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

}  // namespace dpga::nn
