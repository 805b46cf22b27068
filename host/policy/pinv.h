#pragma once
// The override path of DP-GA: the inverse of the coordinate head p = A f + b through the
// Moore-Penrose pseudoinverse of the SAME A (forward-inverse weight sharing, paper eq. 4):
//   z = A^+ (p - b),   A^+ = A^T (A A^T)^-1   (A [2, E] of full row rank, E >= 2)
// so that A z + b = p exactly (A A^+ = I_2) and z is the minimum-norm feature mapping to p.
//
// Backward (derived for this layer; M = A A^T, S = M^-1 symmetric 2x2 in closed form):
//   w = S (p - b)         [2]   so  z = A^T w
//   given dz [E]:   dA += w dz^T                (the A^T in z = A^T w)
//                   dw  = A dz,  du = S dw       (u = p - b)
//                   dM  = -du w^T,  dA += (dM + dM^T) A
//                   db -= du,       dp  = du
// Batched over N rows that share A and b, every sum above runs over the rows.
//
// Shapes:   A [2, E], b [2], P [N, 2] -> Z [N, E]
// Cache:    pointers to A, b (the head's Parameters) and P; W [N, 2] and S (layer-owned).
// Backward: A.grad, b.grad accumulated; dP assigned when not nullptr.
#include "nn/layer.h"

namespace dpga::policy {

// A^+ of a [2, E] row-major matrix into Aplus [E, 2]; throws dpga::Error when A A^T is singular
// (relative determinant below 1e-12).
template <typename T>
void pseudo_inverse_2xE(const T* A, int E, T* Aplus);

template <typename T>
class CoordInverse {
 public:
  void forward(nn::Parameter<T>& A, nn::Parameter<T>& b, const nn::Tensor<T>& P, nn::Tensor<T>& Z);
  void backward(const nn::Tensor<T>& dZ, nn::Tensor<T>* dP);

 private:
  nn::Parameter<T>* A_ = nullptr;
  nn::Parameter<T>* b_ = nullptr;
  const nn::Tensor<T>* P_ = nullptr;
  nn::Tensor<T> W_, dW_;
  double S_[4] = {0, 0, 0, 0};
};

}  // namespace dpga::policy
