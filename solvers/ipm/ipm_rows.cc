// The ipm backend's row classification (IpmRows, ipm_engine_internal.h).

#include <vector>

#include "ampc/solvers/ipm/ipm_engine_internal.h"

namespace ampc::internal {

void IpmRows::Classify(const SparseMatrixd& A0, const Eigen::VectorXd& l,
                       const Eigen::VectorXd& u) {
  const int n = static_cast<int>(A0.cols());
  const int m = static_cast<int>(A0.rows());
  kind.assign(m, kFreeRow);
  has_l.assign(m, 0);
  has_u.assign(m, 0);
  bound_col.assign(m, -1);
  bound_a.assign(m, 0.0);
  nonzeros.assign(m, 0);
  std::vector<int>& count = nonzeros;
  const int* outer = A0.outerIndexPtr();
  const int* inner = A0.innerIndexPtr();
  for (int j = 0; j < n; ++j) {
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      ++count[inner[k]];
      bound_col[inner[k]] = j;
    }
  }
  n_ineq_sides = 0;
  for (int i = 0; i < m; ++i) {
    const bool lo = l[i] > -kIpmNoBound;
    const bool up = u[i] < kIpmNoBound;
    if (lo && up && l[i] == u[i]) {
      kind[i] = kEqualityRow;
    } else if (!lo && !up) {
      kind[i] = kFreeRow;
    } else if (count[i] == 0) {
      kind[i] = kGeneralRow;  // An empty row with a bound: 0 ∈ [l, u] or infeasible.
    } else {
      kind[i] = count[i] == 1 ? kBoundRow : kGeneralRow;
    }
    if (IsInequality(i)) {
      has_l[i] = lo;
      has_u[i] = up;
      n_ineq_sides += (lo ? 1 : 0) + (up ? 1 : 0);
    }
    if (kind[i] != kBoundRow) bound_col[i] = -1;
  }
  // As runs of consecutive rows, so that the loops stay direct (the stage-wise
  // builders put the dynamics rows first: one run of each).
  const auto runs = [m](std::vector<RowRun>* r, auto&& in) {
    r->clear();
    for (int i = 0; i < m; ++i) {
      if (!in(i)) continue;
      if (r->empty() || r->back().end != i) r->push_back({i, i});
      r->back().end = i + 1;
    }
  };
  runs(&ineq_runs, [this](int i) { return IsInequality(i); });
  runs(&eq_runs, [this](int i) { return kind[i] == kEqualityRow; });
}

void IpmRows::SetBoundValues(const SparseMatrixd& A) {
  const int m = static_cast<int>(kind.size());
  for (int i = 0; i < m; ++i) {
    if (kind[i] != kBoundRow) continue;
    bound_a[i] = 0.0;
  }
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  for (int j = 0; j < A.cols(); ++j) {
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      if (kind[inner[k]] == kBoundRow) bound_a[inner[k]] = A.valuePtr()[k];
    }
  }
}

}  // namespace ampc::internal
