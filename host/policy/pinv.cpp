#include "policy/pinv.h"

#include <cmath>

#include "util/error.h"

namespace dpga::policy {

namespace {
// S = (A A^T)^-1 in double (2x2 closed form), row-major.
template <typename T>
void gram_inverse(const T* A, int E, double S[4]) {
  double m00 = 0, m01 = 0, m11 = 0;
  for (int j = 0; j < E; ++j) {
    m00 += double(A[j]) * A[j];
    m01 += double(A[j]) * A[E + j];
    m11 += double(A[E + j]) * A[E + j];
  }
  const double det = m00 * m11 - m01 * m01;
  require(det > 1e-12 * m00 * m11 && det > 0,
          "coordinate head: A A^T is singular (A has no full row rank), the override path is undefined");
  S[0] = m11 / det;
  S[1] = S[2] = -m01 / det;
  S[3] = m00 / det;
}
}  // namespace

template <typename T>
void pseudo_inverse_2xE(const T* A, int E, T* Aplus) {
  double S[4];
  gram_inverse(A, E, S);
  for (int j = 0; j < E; ++j) {
    Aplus[2 * j + 0] = static_cast<T>(A[j] * S[0] + A[E + j] * S[2]);
    Aplus[2 * j + 1] = static_cast<T>(A[j] * S[1] + A[E + j] * S[3]);
  }
}

template <typename T>
void CoordInverse<T>::forward(nn::Parameter<T>& A, nn::Parameter<T>& b, const nn::Tensor<T>& P, nn::Tensor<T>& Z) {
  require(A.value.rank() == 2 && A.value.dim(0) == 2 && b.size() == 2 && P.dim(-1) == 2,
          "CoordInverse: expects A [2, E], b [2], P [.., 2]");
  A_ = &A;
  b_ = &b;
  P_ = &P;
  const int E = A.value.dim(1);
  const int N = static_cast<int>(P.size() / 2);
  gram_inverse(A.value.ptr(), E, S_);
  W_.resize({N, 2});
  std::vector<int> zs = P.shape;
  zs.back() = E;
  Z.resize(zs);
  const T* a = A.value.ptr();
  for (int n = 0; n < N; ++n) {
    const double u0 = double(P[2 * n]) - b.value[0], u1 = double(P[2 * n + 1]) - b.value[1];
    const T w0 = static_cast<T>(S_[0] * u0 + S_[1] * u1), w1 = static_cast<T>(S_[2] * u0 + S_[3] * u1);
    W_[2 * n] = w0;
    W_[2 * n + 1] = w1;
    T* z = Z.ptr() + static_cast<size_t>(n) * E;
    for (int j = 0; j < E; ++j) z[j] = a[j] * w0 + a[E + j] * w1;
  }
}

template <typename T>
void CoordInverse<T>::backward(const nn::Tensor<T>& dZ, nn::Tensor<T>* dP) {
  require(A_ != nullptr && P_ != nullptr, "CoordInverse: backward without forward");
  const int E = A_->value.dim(1), N = W_.dim(0);
  require(dZ.size() == static_cast<size_t>(N) * E, "CoordInverse: dZ shape " + nn::shape_str(dZ.shape));
  const T* a = A_->value.ptr();
  T* ga = A_->grad.ptr();
  // dA += W^T dZ;  dW = dZ A^T;  dU = dW S;  dM = -dU^T W (summed over rows)
  double dm[4] = {0, 0, 0, 0}, db0 = 0, db1 = 0;
  if (dP) dP->resize(P_->shape);
  for (int n = 0; n < N; ++n) {
    const T* dz = dZ.ptr() + static_cast<size_t>(n) * E;
    const T w0 = W_[2 * n], w1 = W_[2 * n + 1];
    double dw0 = 0, dw1 = 0;
    for (int j = 0; j < E; ++j) {
      ga[j] += w0 * dz[j];
      ga[E + j] += w1 * dz[j];
      dw0 += double(a[j]) * dz[j];
      dw1 += double(a[E + j]) * dz[j];
    }
    const double du0 = S_[0] * dw0 + S_[1] * dw1, du1 = S_[2] * dw0 + S_[3] * dw1;
    dm[0] -= du0 * w0;
    dm[1] -= du0 * w1;
    dm[2] -= du1 * w0;
    dm[3] -= du1 * w1;
    db0 -= du0;
    db1 -= du1;
    if (dP) {
      (*dP)[2 * n] = static_cast<T>(du0);
      (*dP)[2 * n + 1] = static_cast<T>(du1);
    }
  }
  // M = A A^T:  dA += (dM + dM^T) A
  const double s00 = 2 * dm[0], s01 = dm[1] + dm[2], s11 = 2 * dm[3];
  for (int j = 0; j < E; ++j) {
    const double a0 = a[j], a1 = a[E + j];
    ga[j] += static_cast<T>(s00 * a0 + s01 * a1);
    ga[E + j] += static_cast<T>(s01 * a0 + s11 * a1);
  }
  b_->grad[0] += static_cast<T>(db0);
  b_->grad[1] += static_cast<T>(db1);
}

template void pseudo_inverse_2xE(const float*, int, float*);
template void pseudo_inverse_2xE(const double*, int, double*);
template class CoordInverse<float>;
template class CoordInverse<double>;

}  // namespace dpga::policy
