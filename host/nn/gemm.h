#pragma once
// Matrix products used by every layer. Row-major throughout:
//   C[M x N] = op(A) * op(B)          (accumulate = false)
//   C[M x N] += op(A) * op(B)         (accumulate = true)
// op(A) is A[M x K] (lda = row stride) or, with transA, A stored as [K x M]; same for B.
// gemm() is single-threaded (layers call it inside their own OpenMP loops); gemm_rows()
// splits the M rows over the OpenMP threads (each C row is computed by exactly one thread, so
// the result is deterministic for a fixed thread count).
//
// Implementation note (gemm.cpp): Eigen's GEBP kernels compiled with this library's -O3
// -march=native, in one translation unit that uses a distinct Eigen index type, so that its
// template instantiations cannot be merged with other rooms' differently compiled ones.
namespace dpga::nn {

template <typename T>
void gemm(bool transA, bool transB, int M, int N, int K, const T* A, int lda, const T* B, int ldb, T* C,
          int ldc, bool accumulate);

template <typename T>
void gemm_rows(bool transA, bool transB, int M, int N, int K, const T* A, int lda, const T* B, int ldb,
               T* C, int ldc, bool accumulate);

}  // namespace dpga::nn
