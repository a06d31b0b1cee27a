#pragma once

// The LDLᵀ factorization of a sparse symmetric matrix given with both triangles (CSC,
// int indices), with AMD ordering, on SuiteSparse's LDL: the symbolic analysis once, then
// numeric factorizations of matrices with that pattern into preallocated storage, as
// often as needed (several factors of one pattern may share the analysis). Used by the
// admm and ipm backends for their quasi-definite KKT systems.

#include <algorithm>
#include <cmath>
#include <vector>

#include <amd.h>
extern "C" {
#include <ldl.h>  // No C++ guards of its own.
}

namespace ampc::internal {

class SparseLdl {
 public:
  // One numeric factor: L's values and D. Its row indices are the analysis' (the same
  // for every factor of the pattern).
  struct Factor {
    std::vector<double> lx;
    std::vector<double> d;

    // Number of positive entries of D (n for a positive definite matrix; for a
    // quasi-definite KKT matrix, the size of its positive definite block).
    int PositivePivots() const {
      int count = 0;
      for (double v : d) count += v > 0.0 ? 1 : 0;
      return count;
    }
  };

  // AMD ordering and symbolic factorization of the n × n pattern (ap, ai); false when
  // AMD refuses the pattern.
  bool Analyze(int n, const std::vector<int>& ap, const std::vector<int>& ai) {
    n_ = n;
    perm_.assign(n, 0);
    perm_inv_.assign(n, 0);
    if (n > 0 &&
        amd_order(n, ap.data(), ai.data(), perm_.data(), nullptr, nullptr) < AMD_OK) {
      return false;
    }
    for (int k = 0; k < n; ++k) perm_inv_[perm_[k]] = k;
    lp_.assign(n + 1, 0);
    parent_.assign(n, 0);
    lnz_.assign(n, 0);
    flag_.assign(n, 0);
    pattern_.assign(n, 0);
    y_.assign(n, 0.0);
    ldl_symbolic(n, const_cast<int*>(ap.data()), const_cast<int*>(ai.data()), lp_.data(),
                 parent_.data(), lnz_.data(), flag_.data(), perm_.data(),
                 perm_inv_.data());
    li_.assign(std::max(1, lp_[n]), 0);
    return true;
  }

  // Storage of a numeric factor (after Analyze).
  void Allocate(Factor* f) const {
    f->lx.assign(std::max(1, lp_[n_]), 0.0);
    f->d.assign(n_, 0.0);
  }

  // Numeric factorization of the analyzed pattern (ap, ai) with values ax into *f;
  // false when a pivot is zero or not finite.
  bool Numeric(const std::vector<int>& ap, const std::vector<int>& ai,
               const std::vector<double>& ax, Factor* f) {
    const int rank =
        ldl_numeric(n_, const_cast<int*>(ap.data()), const_cast<int*>(ai.data()),
                    const_cast<double*>(ax.data()), lp_.data(), parent_.data(),
                    lnz_.data(), li_.data(), f->lx.data(), f->d.data(), y_.data(),
                    pattern_.data(), flag_.data(), perm_.data(), perm_inv_.data());
    if (rank != n_) return false;
    for (int k = 0; k < n_; ++k) {
      if (!std::isfinite(f->d[k])) return false;
    }
    return true;
  }

  // b ← K⁻¹ b with the factor f of K.
  void Solve(const Factor& f, double* b) {
    ldl_perm(n_, y_.data(), b, perm_.data());
    ldl_lsolve(n_, y_.data(), lp_.data(), li_.data(), const_cast<double*>(f.lx.data()));
    ldl_dsolve(n_, y_.data(), const_cast<double*>(f.d.data()));
    ldl_ltsolve(n_, y_.data(), lp_.data(), li_.data(), const_cast<double*>(f.lx.data()));
    ldl_permt(n_, b, y_.data(), perm_.data());
  }

  // Nonzeros of L (after Analyze).
  int fill() const { return lp_.empty() ? 0 : lp_[n_]; }

  // Flops of one numeric factorization, Σ_j |L_{:,j}|² (after Analyze).
  double Flops() const {
    double f = 0.0;
    for (int j = 0; j < n_; ++j) f += static_cast<double>(lnz_[j]) * lnz_[j];
    return f;
  }

 private:
  int n_ = 0;
  std::vector<int> perm_, perm_inv_, lp_, parent_, lnz_, flag_, pattern_, li_;
  std::vector<double> y_;
};

}  // namespace ampc::internal
