// Bad shapes and configurations: one dpga::Error with a message naming the layer, never UB.
#include <gtest/gtest.h>

#include <string>

#include "nn/attention.h"
#include "nn/conv1d.h"
#include "nn/linear.h"
#include "nn/norm.h"
#include "nn/ops.h"
#include "nn/optim.h"
#include "util/error.h"

namespace dpga::nn {
namespace {

template <typename F>
std::string error_of(F f) {
  try {
    f();
  } catch (const dpga::Error& e) {
    return e.what();
  }
  return "";
}

TEST(BadInput, ShapeMismatchesNameTheLayer) {
  Rng rng(1);
  Linear<float> lin(4, 3, true, rng);
  Tensor<float> x({2, 5}), y;
  EXPECT_NE(error_of([&] { lin.forward(x, y); }).find("Linear"), std::string::npos);
  Tensor<float> ok({2, 4}), bad_dy({2, 2});
  lin.forward(ok, y);
  EXPECT_NE(error_of([&] { lin.backward(bad_dy, nullptr); }).find("Linear"), std::string::npos);

  BatchNorm2d<float> bn(3);
  Tensor<float> img({1, 4, 2, 2});
  EXPECT_NE(error_of([&] { bn.forward(img, y); }).find("BatchNorm2d"), std::string::npos);

  MultiheadAttention<float> mha(8, 2, rng);
  Tensor<float> q({1, 3, 8}), k({1, 4, 6});
  EXPECT_NE(error_of([&] { mha.forward(q, k, k, y); }).find("MultiheadAttention"), std::string::npos);
  EXPECT_THROW(MultiheadAttention<float>(10, 3, rng), dpga::Error);

  Conv1d<float> conv(2, 2, 5, 1, 0, true, rng);
  Tensor<float> short_seq({1, 2, 3});
  EXPECT_NE(error_of([&] { conv.forward(short_seq, y); }).find("Conv1d"), std::string::npos);

  Tensor<float> a({2, 3}), b({3, 3}), c({2, 4});
  EXPECT_THROW(add(a, b, y), dpga::Error);
  EXPECT_THROW(concat<float>({&a, &c}, 0, y), dpga::Error);  // dims other than the axis differ
  EXPECT_NO_THROW(concat<float>({&a, &c}, 1, y));
  EXPECT_EQ(y.shape, std::vector<int>({2, 7}));
  // an output aliasing an input would be resized under the reader: rejected
  EXPECT_NE(error_of([&] { concat<float>({&a, &y}, 1, y); }).find("must not"), std::string::npos);
  Tensor<float> img4({1, 2, 2, 2});
  EXPECT_THROW(nchw_to_tokens(img4, img4), dpga::Error);
  EXPECT_THROW(reshape(a, {4, 2}), dpga::Error);
}

TEST(BadInput, OptimiserRejectsAChangedParameterList) {
  Parameter<float> w;
  w.init_shape({2}, ParamKind::Weight);
  ParamList<float> list;
  list.add("w", w);
  AdamW<float> opt(list, AdamWConfig{});
  list.add("w2", w);
  EXPECT_THROW(opt.step(), dpga::Error);
  ParamList<float> dup;
  dup.add("w", w);
  dup.add("w", w);
  EXPECT_THROW(dup.check_unique_names(), dpga::Error);
}

}  // namespace
}  // namespace dpga::nn
