#include "nn/resnet.h"

#include "nn/ops.h"
#include "util/error.h"

namespace dpga::nn {

// ============================== BasicBlock ================================================
template <typename T>
BasicBlock<T>::BasicBlock(int cin, int cout, int stride, Rng& rng)
    : conv1({cin, cout, 3, stride, 1, false}, rng),
      conv2({cout, cout, 3, 1, 1, false}, rng),
      bn1(cout, /*fused_relu=*/true),
      bn2(cout),
      has_down_(stride != 1 || cin != cout) {
  if (has_down_) {
    down_conv = Conv2d<T>({cin, cout, 1, stride, 0, false}, rng);
    down_bn = BatchNorm2d<T>(cout);
  }
}

template <typename T>
void BasicBlock<T>::collect(ParamList<T>& list, const std::string& prefix) {
  conv1.collect(list, join_name(prefix, "conv1"));
  bn1.collect(list, join_name(prefix, "bn1"));
  conv2.collect(list, join_name(prefix, "conv2"));
  bn2.collect(list, join_name(prefix, "bn2"));
  if (has_down_) {
    down_conv.collect(list, join_name(prefix, "downsample.0"));
    down_bn.collect(list, join_name(prefix, "downsample.1"));
  }
}

template <typename T>
void BasicBlock<T>::set_training(bool on) {
  bn1.set_training(on);
  bn2.set_training(on);
  down_bn.set_training(on);
}

// x -> conv1 -> a1 -> bn1+relu -> a2 -> conv2 -> a3 -> bn2 -> a4;  s = a4 + skip;  y = relu(s)
template <typename T>
void BasicBlock<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  conv1.forward(x, a1_);
  bn1.forward(a1_, a2_);
  conv2.forward(a2_, a3_);
  bn2.forward(a3_, a4_);
  if (has_down_) {
    down_conv.forward(x, d1_);
    down_bn.forward(d1_, d2_);
    add(a4_, d2_, s_);
  } else {
    add(a4_, x, s_);
  }
  relu_.forward(s_, y);
}

template <typename T>
void BasicBlock<T>::backward(const Tensor<T>& dy, Tensor<T>* dx) {
  relu_.backward(dy, g_s_);
  bn2.backward(g_s_, g_a3_);
  conv2.backward(g_a3_, &g_a2_);
  bn1.backward(g_a2_, g_a1_);
  conv1.backward(g_a1_, dx);
  if (has_down_) {
    down_bn.backward(g_s_, g_d1_);
    down_conv.backward(g_d1_, dx ? &g_dx_ : nullptr);
    if (dx) add_into(*dx, g_dx_);
  } else if (dx) {
    add_into(*dx, g_s_);
  }
}

// ============================== ResNetBackbone ============================================
template <typename T>
ResNetBackbone<T>::ResNetBackbone(const std::vector<int>& widths, int in_channels, Rng& rng, int per_stage)
    : stem({in_channels, widths.empty() ? 1 : widths[0], 7, 2, 3, false}, rng),
      stem_bn(widths.empty() ? 1 : widths[0], /*fused_relu=*/true),
      pool(3, 2, 1),
      widths_(widths) {
  require(!widths.empty() && per_stage > 0, "ResNetBackbone: needs at least one stage");
  int cin = widths[0];
  for (size_t s = 0; s < widths.size(); ++s)
    for (int b = 0; b < per_stage; ++b) {
      blocks.emplace_back(cin, widths[s], (s > 0 && b == 0) ? 2 : 1, rng);
      cin = widths[s];
    }
  acts_.resize(2 + blocks.size());
  grads_.resize(2 + blocks.size());
}

template <typename T>
void ResNetBackbone<T>::collect(ParamList<T>& list, const std::string& prefix) {
  stem.collect(list, join_name(prefix, "conv1"));
  stem_bn.collect(list, join_name(prefix, "bn1"));
  const int per = static_cast<int>(blocks.size() / widths_.size());
  for (size_t i = 0; i < blocks.size(); ++i)
    blocks[i].collect(list, join_name(prefix, "layer" + std::to_string(i / per + 1) + "." + std::to_string(i % per)));
}

template <typename T>
void ResNetBackbone<T>::set_training(bool on) {
  stem_bn.set_training(on);
  for (auto& b : blocks) b.set_training(on);
}

// acts: [0] stem conv, [1] bn+relu, [2] maxpool, [3..] block outputs (the last block writes y)
template <typename T>
void ResNetBackbone<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require(x.rank() == 4, "ResNetBackbone: input " + shape_str(x.shape) + " is not [B, C, H, W]");
  acts_.resize(2 + blocks.size() + 1);
  grads_.resize(acts_.size());
  stem.forward(x, acts_[0]);
  stem_bn.forward(acts_[0], acts_[1]);
  pool.forward(acts_[1], acts_[2]);
  for (size_t i = 0; i < blocks.size(); ++i)
    blocks[i].forward(acts_[2 + i], i + 1 == blocks.size() ? y : acts_[3 + i]);
}

template <typename T>
void ResNetBackbone<T>::backward(const Tensor<T>& dy) {
  const Tensor<T>* g = &dy;
  for (size_t i = blocks.size(); i-- > 0;) {
    blocks[i].backward(*g, &grads_[2 + i]);
    g = &grads_[2 + i];
  }
  pool.backward(*g, grads_[1]);
  stem_bn.backward(grads_[1], grads_[0]);
  stem.backward(grads_[0], nullptr);
}

template class BasicBlock<float>;
template class BasicBlock<double>;
template class ResNetBackbone<float>;
template class ResNetBackbone<double>;

}  // namespace dpga::nn
