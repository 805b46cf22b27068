// The override path z = A^+ (p - b): exact inverse of the head and its backward.
#include <gtest/gtest.h>

#include <cmath>

#include "nn/gradcheck.h"
#include "nn/rng.h"
#include "policy/pinv.h"
#include "util/error.h"

using namespace dpga;
using namespace dpga::policy;

namespace {

void random_head(nn::Parameter<double>& A, nn::Parameter<double>& b, int E, nn::Rng& rng) {
  A.init_shape({2, E}, nn::ParamKind::Weight);
  b.init_shape({2}, nn::ParamKind::NoDecay);
  for (double& v : A.value.data) v = rng.normal();
  for (double& v : b.value.data) v = rng.normal();
}

TEST(Pinv, HeadOfInverseIsIdentity) {
  nn::Rng rng(3);
  for (int E : {2, 3, 8, 64}) {
    for (int trial = 0; trial < 20; ++trial) {
      nn::Parameter<double> A, b;
      random_head(A, b, E, rng);
      nn::Tensor<double> P({5, 2}), Z;
      for (double& v : P.data) v = rng.uniform(-3, 3);
      CoordInverse<double> inv;
      inv.forward(A, b, P, Z);
      ASSERT_EQ(Z.shape, (std::vector<int>{5, E}));
      for (int n = 0; n < 5; ++n)
        for (int r = 0; r < 2; ++r) {
          double h = b.value[r];
          for (int j = 0; j < E; ++j) h += A.value[r * E + j] * Z[n * E + j];
          EXPECT_NEAR(h, P[n * 2 + r], 1e-6) << "E " << E;
        }
      // Minimum norm: z lies in the row space of A, so z = A^T w; check against pseudo_inverse_2xE.
      std::vector<double> Ap(2 * E);
      pseudo_inverse_2xE(A.value.ptr(), E, Ap.data());
      for (int j = 0; j < E; ++j) {
        const double z = Ap[2 * j] * (P[0] - b.value[0]) + Ap[2 * j + 1] * (P[1] - b.value[1]);
        EXPECT_NEAR(z, Z[j], 1e-9);
      }
    }
  }
}

TEST(Pinv, RankDeficientHeadIsAnError) {
  nn::Parameter<double> A, b;
  A.init_shape({2, 4}, nn::ParamKind::Weight);
  b.init_shape({2}, nn::ParamKind::NoDecay);
  for (int j = 0; j < 4; ++j) A.value[j] = A.value[4 + j] = j + 1.0;  // equal rows
  nn::Tensor<double> P({1, 2}), Z;
  CoordInverse<double> inv;
  EXPECT_THROW(inv.forward(A, b, P, Z), Error);
}

TEST(Pinv, BackwardMatchesFiniteDifferences) {
  nn::Rng rng(5);
  for (int E : {2, 5, 16}) {
    nn::Parameter<double> A, b;
    random_head(A, b, E, rng);
    nn::Tensor<double> P({7, 2}), Z, W({7, E}), dP;
    for (double& v : P.data) v = rng.uniform(-2, 2);
    for (double& v : W.data) v = rng.normal();
    CoordInverse<double> inv;
    auto loss = [&] {
      inv.forward(A, b, P, Z);
      double s = 0;
      for (size_t i = 0; i < Z.size(); ++i) s += W[i] * Z[i];
      return s;
    };
    loss();
    inv.backward(W, &dP);
    nn::GradCheckOptions opt;
    opt.samples_per_entry = 64;
    auto rep = nn::gradcheck(loss, {{"A", A.value.ptr(), A.grad.ptr(), A.size()},
                                    {"b", b.value.ptr(), b.grad.ptr(), b.size()},
                                    nn::entry_for("p", P, dP)},
                           opt);
    EXPECT_LE(rep.max_rel_err, 1e-6) << rep.worst;
    EXPECT_EQ(rep.checked, static_cast<int>(std::min<size_t>(A.size(), 64) + 2 + 14));
    double gA = 0;
    for (double v : A.grad.data) gA += std::fabs(v);
    EXPECT_GT(gA, 0.0);
  }
}

}  // namespace
