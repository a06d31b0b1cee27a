// The AVX2 + FMA copies of the register-blocked kernels of dense_kernels_internal.h and
// the choice between them and the SSE2 ones. Each copy is the kernel's template on
// AvxRows, inlined (flatten) into a function compiled for AVX2 and FMA; nothing else in
// the library is, so the library runs on any x86-64 CPU.

#include <cstdlib>
#include <cstring>

#include "ampc/solvers/linalg/dense_kernels_internal.h"

namespace ampc::internal {

bool CpuHasAvx2Fma() {
#ifdef AMPC_DENSE_KERNELS_AVX2
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

DenseKernels StartupDenseKernels() {
  static const DenseKernels kChosen = [] {
    const char* env = std::getenv("AMPC_DENSE_KERNELS");
    if (env != nullptr && std::strcmp(env, "baseline") == 0)
      return DenseKernels::kBaseline;
    return CpuHasAvx2Fma() ? DenseKernels::kAvx2 : DenseKernels::kBaseline;
  }();
  return kChosen;
}

#ifdef AMPC_DENSE_KERNELS_AVX2
namespace avx2 {

#define AMPC_AVX2_FMA __attribute__((target("avx2,fma"), flatten))

AMPC_AVX2_FMA void AddGramLower(double* h, int ld, int n, const double* w, int ldw,
                                int k) {
  AddGramLowerImpl<AvxRows>(h, ld, n, w, ldw, k);
}

AMPC_AVX2_FMA void SubtractGramLower(double* h, int ld, int n, const double* w, int ldw,
                                     int k) {
  AddGramLowerImpl<AvxRows, true>(h, ld, n, w, ldw, k);
}

AMPC_AVX2_FMA void MultiplyAdd(const double* a, int lda, int m, int n, const double* x,
                               double* y) {
  MultiplyAddImpl<AvxRows>(a, lda, m, n, x, y);
}

AMPC_AVX2_FMA void ColumnDots(const double* a, int lda, int m, int n, const double* x,
                              double* y) {
  ColumnDotsImpl<AvxRows>(a, lda, m, n, x, y);
}

AMPC_AVX2_FMA void MultiplyByLower(const double* g, int ldg, int m, const double* l,
                                   int ldl, int n, double* v, int ldv) {
  MultiplyByLowerImpl<AvxRows>(g, ldg, m, l, ldl, n, v, ldv);
}

AMPC_AVX2_FMA bool CholeskyLower(double* a, int ld, int n) {
  return CholeskyLowerImpl<AvxRows>(a, ld, n);
}

#undef AMPC_AVX2_FMA

}  // namespace avx2
#endif

}  // namespace ampc::internal
