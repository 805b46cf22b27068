// The only translation unit of host/nn that includes Eigen. EIGEN_DEFAULT_DENSE_INDEX_TYPE=int
// gives every Eigen symbol instantiated here a different mangled name from the (long-indexed)
// instantiations elsewhere in the program, so the linker can never replace these AVX-512 GEBP
// kernels with a copy compiled for baseline x86-64 by another library (or vice versa).
#define EIGEN_DEFAULT_DENSE_INDEX_TYPE int
#define EIGEN_DONT_PARALLELIZE
#include <Eigen/Core>
#include <omp.h>

#include <algorithm>

#include "nn/gemm.h"

namespace dpga::nn {
namespace {

template <typename T>
using RowMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <typename T>
using CMap = Eigen::Map<const RowMat<T>, 0, Eigen::OuterStride<>>;
template <typename T>
using MMap = Eigen::Map<RowMat<T>, 0, Eigen::OuterStride<>>;

template <typename T, typename MA, typename MB>
void product(const MA& a, const MB& b, MMap<T>& c, bool accumulate) {
  if (accumulate)
    c.noalias() += a * b;
  else
    c.noalias() = a * b;
}

}  // namespace

template <typename T>
void gemm(bool transA, bool transB, int M, int N, int K, const T* A, int lda, const T* B, int ldb, T* C,
          int ldc, bool accumulate) {
  if (M <= 0 || N <= 0) return;
  MMap<T> c(C, M, N, Eigen::OuterStride<>(ldc));
  if (K <= 0) {
    if (!accumulate) c.setZero();
    return;
  }
  CMap<T> a(A, transA ? K : M, transA ? M : K, Eigen::OuterStride<>(lda));
  CMap<T> b(B, transB ? N : K, transB ? K : N, Eigen::OuterStride<>(ldb));
  if (!transA && !transB) product<T>(a, b, c, accumulate);
  else if (transA && !transB) product<T>(a.transpose(), b, c, accumulate);
  else if (!transA && transB) product<T>(a, b.transpose(), c, accumulate);
  else product<T>(a.transpose(), b.transpose(), c, accumulate);
}

template <typename T>
void gemm_rows(bool transA, bool transB, int M, int N, int K, const T* A, int lda, const T* B, int ldb,
               T* C, int ldc, bool accumulate) {
  const int threads = omp_in_parallel() ? 1 : omp_get_max_threads();
  // Small products are not worth a fork.
  if (threads <= 1 || static_cast<double>(M) * N * K < 2e5 || M < 2 * threads) {
    gemm(transA, transB, M, N, K, A, lda, B, ldb, C, ldc, accumulate);
    return;
  }
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const int r0 = static_cast<int>(static_cast<long>(M) * t / nt);
    const int r1 = static_cast<int>(static_cast<long>(M) * (t + 1) / nt);
    if (r1 > r0) {
      const T* a0 = transA ? A + r0 : A + static_cast<long>(r0) * lda;
      gemm(transA, transB, r1 - r0, N, K, a0, lda, B, ldb, C + static_cast<long>(r0) * ldc, ldc, accumulate);
    }
  }
}

template void gemm<float>(bool, bool, int, int, int, const float*, int, const float*, int, float*, int, bool);
template void gemm<double>(bool, bool, int, int, int, const double*, int, const double*, int, double*, int,
                           bool);
template void gemm_rows<float>(bool, bool, int, int, int, const float*, int, const float*, int, float*, int,
                               bool);
template void gemm_rows<double>(bool, bool, int, int, int, const double*, int, const double*, int, double*,
                                int, bool);

}  // namespace dpga::nn
