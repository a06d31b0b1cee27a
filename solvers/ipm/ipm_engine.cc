// The ipm backend's engine factory and what the engines share (ipm_engine_internal.h).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "ampc/solvers/ipm/ipm_engine_internal.h"
#include "ampc/solvers/linalg/csc_kernels_internal.h"

namespace ampc::internal {

namespace {

// The normal matrix's analysis, at the method's starting weights.
std::unique_ptr<IpmLinearEngine> MakeNormal(const IpmData& d, const IpmSettings& s) {
  return MakeIpmNormalEngine(d, s.rho_init, std::max(s.delta_init, s.reg_min));
}

// Whether kAuto takes the sparse normal equations (CHOLMOD supernodal) over the KKT
// LDLᵀ of kkt_flops: when the KKT factorization costs more than normal_min_flops and the
// normal matrix's Cholesky factor fewer than normal_flop_ratio times as many flops;
// never when AᵀA could hold more than normal_max_entries entries (a dense row: BOYD1).
// The bound of AᵀA's entries first, then the normal matrix's analysis (into *normal).
bool PreferNormal(const IpmData& d, const IpmSettings& s, double kkt_flops,
                  std::unique_ptr<IpmLinearEngine>* normal) {
  if (!(kkt_flops > s.normal_min_flops)) return false;
  const IpmRows& rows = d.rows;
  std::vector<int> row_count(d.m, 0);
  for (int k = 0; k < d.A.nonZeros(); ++k) ++row_count[d.A.innerIndexPtr()[k]];
  double entries = d.P.nonZeros() + d.n;
  for (int i = 0; i < d.m; ++i) {
    if (rows.kind[i] != kEqualityRow && rows.kind[i] != kGeneralRow) continue;
    entries += static_cast<double>(row_count[i]) * row_count[i];
  }
  if (entries > s.normal_max_entries) return false;
  *normal = MakeNormal(d, s);
  return *normal != nullptr && (*normal)->FactorFlops() < s.normal_flop_ratio * kkt_flops;
}

// kSpeed under kAuto: whether the dense engine (dense Cholesky of the normal matrix)
// takes over from the sparse KKT LDLᵀ of kkt_flops: no equality rows (their weight 1/δ
// is 1e9 in the normal matrix), n ≤ dense_max_n, its dense copy of A
// small (m·n ≤ 4e6 entries), and its factorization's flops, n³/3 for the Cholesky and
// r·n² for the rank update of the r general rows, below 3 times the
// LDLᵀ's: the dense kernels do several times more flops per second than the sparse
// up-looking LDLᵀ (bench/RESULTS.md).
bool PreferDense(const IpmData& d, const IpmSettings& s, double kkt_flops) {
  if (d.n > s.dense_max_n || static_cast<double>(d.m) * d.n > 4e6) return false;
  double r = 0.0;
  for (int i = 0; i < d.m; ++i) {
    if (d.rows.kind[i] == kEqualityRow) return false;  // 1/δ in N: kept sparse.
    if (d.rows.kind[i] == kGeneralRow) ++r;
  }
  const double n = d.n;
  return n * n * n / 3.0 + r * n * n <= 3.0 * kkt_flops;
}

}  // namespace

// kAuto in either mode, before any analysis: the dense engine outright where P fills a
// quarter of its n × n or more (the KKT factor is at least as dense), with at most n
// general rows and no equality rows, within PreferDense's sizes (the MPC set's QPs:
// n = 16 … 50 with a full P, stored sparse). On P0: the method asks before it scales.
bool IpmClearlyDense(const IpmData& d, const IpmSettings& s) {
  if (d.n > s.dense_max_n || static_cast<double>(d.m) * d.n > 4e6) return false;
  int r = 0;
  for (int i = 0; i < d.m; ++i) {
    if (d.rows.kind[i] == kEqualityRow) return false;  // 1/δ in N: kept sparse.
    if (d.rows.kind[i] == kGeneralRow) ++r;
  }
  const double n = d.n;
  return r <= d.n && static_cast<double>(d.P0.nonZeros()) >= 0.25 * n * n;
}

// One pass counting each column's nonzeros, one writing them: no copy of the stored
// pattern (zeros included) first, as ToSparse and prune would make.
SparseMatrixd IpmEngineMatrix(const QpMatrix& matrix) {
  const Eigen::Index rows = matrix.rows();
  const Eigen::Index cols = matrix.cols();
  SparseMatrixd s(rows, cols);
  // Calls f(row, value) for column c's stored entries, in increasing row order.
  const bool dense = matrix.is_dense();
  const SparseMatrixd* sp = dense ? nullptr : &matrix.sparse();
  const int* s_outer = dense ? nullptr : sp->outerIndexPtr();
  const int* s_nnz = dense ? nullptr : sp->innerNonZeroPtr();  // Null when compressed.
  const int* s_inner = dense ? nullptr : sp->innerIndexPtr();
  const double* s_val = dense ? nullptr : sp->valuePtr();
  const auto column = [&](Eigen::Index c, auto&& f) {
    if (dense) {
      const double* v = matrix.dense().data() + c * rows;
      for (Eigen::Index r = 0; r < rows; ++r) f(r, v[r]);
    } else {
      const int end = s_nnz != nullptr ? s_outer[c] + s_nnz[c] : s_outer[c + 1];
      for (int k = s_outer[c]; k < end; ++k) f(s_inner[k], s_val[k]);
    }
  };
  int* outer = s.outerIndexPtr();
  int nnz = 0;
  for (Eigen::Index c = 0; c < cols; ++c) {
    outer[c] = nnz;
    column(c, [&nnz](Eigen::Index, double v) { nnz += v != 0.0 ? 1 : 0; });
  }
  outer[cols] = nnz;
  s.resizeNonZeros(nnz);
  int* inner = s.innerIndexPtr();
  double* values = s.valuePtr();
  int k = 0;
  for (Eigen::Index c = 0; c < cols; ++c) {
    column(c, [&](Eigen::Index r, double v) {
      if (v == 0.0) return;
      inner[k] = static_cast<int>(r);
      values[k++] = v;
    });
  }
  return s;
}

void IpmLinearEngine::Products(const Eigen::VectorXd& x, const Eigen::VectorXd& yfull,
                               Eigen::VectorXd* ax, Eigen::VectorXd* px,
                               Eigen::VectorXd* aty) {
  Multiply(data_.A, x, ax);
  Multiply(data_.P, x, px);
  MultiplyTransposed(data_.A, yfull, aty);
}

void IpmLinearEngine::CompleteRowProducts(const Eigen::VectorXd&, Eigen::VectorXd*) {}

bool IpmLinearEngine::AcceptsValues(const QpProblem&, const SparseMatrixd&,
                                    const SparseMatrixd&) const {
  return true;
}

std::unique_ptr<IpmLinearEngine> MakeIpmLinearEngine(const IpmEngineRequest& request,
                                                     const IpmData& data,
                                                     std::string* error) {
  std::unique_ptr<IpmLinearEngine> engine;
  double kkt_flops = 0.0;
  if (request.stages_fit) {
    const IpmDenseKernels k = request.settings.dense_kernels;
    const DenseKernels kernels = k == IpmDenseKernels::kStartup ? StartupDenseKernels()
                                 : k == IpmDenseKernels::kAvx2  ? DenseKernels::kAvx2
                                                                : DenseKernels::kBaseline;
    engine = MakeIpmRiccatiEngine(data, *request.stages, request.settings.refinements,
                                  kernels, request.settings.mode);
  } else if (request.engine == IpmEngine::kDense ||
             (request.engine == IpmEngine::kAuto && request.dense_storage &&
              data.n <= request.settings.dense_max_n) ||
             (request.engine == IpmEngine::kAuto &&
              IpmClearlyDense(data, request.settings))) {
    // Forced, sparse storage is converted (n ≤ dense_max_n: DoCanSolve).
    return MakeIpmDenseEngine(data, request.settings.mode == IpmMode::kSpeed);
  } else if (request.engine == IpmEngine::kNormal) {
    engine = MakeNormal(data, request.settings);
    if (engine == nullptr) {
      *error = "CHOLMOD analysis of the normal matrix failed";
      return nullptr;
    }
  } else {
    engine = MakeIpmKktEngine(data, request.settings.refinements);
    if (engine == nullptr) {
      *error = "AMD ordering of the KKT matrix failed";
      return nullptr;
    }
    kkt_flops = engine->FactorFlops();
    if (request.engine == IpmEngine::kAuto && request.settings.mode == IpmMode::kSpeed &&
        PreferDense(data, request.settings, kkt_flops)) {
      engine = MakeIpmDenseEngine(data, true);
    }
    std::unique_ptr<IpmLinearEngine> normal;
    if (request.engine == IpmEngine::kAuto && engine->kind() == IpmEngine::kKkt &&
        PreferNormal(data, request.settings, kkt_flops, &normal)) {
      engine = std::move(normal);
    }
  }
  if (request.verbose) {
    const IpmEngine kind = engine->kind();
    int nk = engine->order();
    if (kind == IpmEngine::kNormal) IpmKktIndices(data, &nk);
    std::fprintf(stderr, "ipm: KKT %d, LDL flops %.2e, normal flops %.2e: %s\n", nk,
                 kkt_flops, kind == IpmEngine::kNormal ? engine->FactorFlops() : 0.0,
                 kind == IpmEngine::kRiccati  ? "Riccati"
                 : kind == IpmEngine::kNormal ? "normal equations"
                 : kind == IpmEngine::kDense  ? "dense"
                                              : "KKT");
  }
  return engine;
}

std::vector<int> IpmKktIndices(const IpmData& data, int* nk) {
  std::vector<int> kidx(data.m, -1);
  *nk = data.n;
  for (int i = 0; i < data.m; ++i) {
    const signed char k = data.rows.kind[i];
    if (k == kEqualityRow || k == kGeneralRow) kidx[i] = (*nk)++;
  }
  return kidx;
}

void IpmKktRhs(const IpmData& data, const std::vector<int>& kidx, const IpmNewton& nt,
               Eigen::VectorXd* bp) {
  Eigen::VectorXd& b = *bp;
  const IpmRows& rows = data.rows;
  b.head(data.n) = nt.rhs_x;  // − Σ_b a c over the bound rows: one nonzero each.
  // One pass: a bound row writes b's head, an equality or general row its own entry
  // past it (a bound row has none), so the order of the writes is that of two passes.
  for (int i = 0; i < data.m; ++i) {
    const signed char kind = rows.kind[i];
    if (kind == kBoundRow) {
      b[rows.bound_col[i]] -= rows.bound_a[i] * nt.cvec[i];
    } else if (kidx[i] >= 0) {
      b[kidx[i]] = kind == kEqualityRow ? nt.rhs_e[i] : -nt.cvec[i] / nt.theta[i];
    }
  }
}

void IpmKktRowSteps(const IpmData& data, const std::vector<int>& kidx,
                    const Eigen::VectorXd& sol, IpmNewton* nt) {
  const IpmRows& rows = data.rows;
  for (int i = 0; i < data.m; ++i) {
    if (rows.kind[i] == kEqualityRow) {
      nt->dyw[i] = sol[kidx[i]];
    } else if (rows.IsInequality(i)) {
      nt->dyw[i] = nt->theta[i] * nt->adx[i] + nt->cvec[i];
    } else {
      nt->dyw[i] = 0.0;
    }
  }
}

void IpmNormalRhs(const IpmData& data, const IpmNewton& nt, Eigen::VectorXd* t_m,
                  Eigen::VectorXd* b) {
  const IpmRows& rows = data.rows;
  for (int i = 0; i < data.m; ++i) {
    (*t_m)[i] = rows.kind[i] == kEqualityRow ? nt.rhs_e[i] / nt.delta_eq
                : rows.IsInequality(i)       ? -nt.cvec[i]
                                             : 0.0;
  }
  MultiplyTransposed(data.A, *t_m, b);
  *b = nt.rhs_x + *b;
}

void IpmNormalRowSteps(const IpmData& data, IpmNewton* nt) {
  const IpmRows& rows = data.rows;
  Multiply(data.A, nt->dx, &nt->adx);
  for (int i = 0; i < data.m; ++i) {
    if (rows.kind[i] == kEqualityRow) {
      nt->dyw[i] = (nt->adx[i] - nt->rhs_e[i]) / nt->delta_eq;
    } else if (rows.IsInequality(i)) {
      nt->dyw[i] = nt->theta[i] * nt->adx[i] + nt->cvec[i];
    } else {
      nt->dyw[i] = 0.0;
    }
  }
}

}  // namespace ampc::internal

// --- issue 43: the per-phase profile ---
namespace ampc::internal {

namespace {

// The current profile of this thread and where its clock stands.
struct ProfileState {
  IpmProfile* profile = nullptr;
  bool timed = false;
  int phase = IpmProfile::kOther;
  std::chrono::steady_clock::time_point last;
};
thread_local ProfileState profile_state;

// Charges the time since the last mark to the current phase.
void ChargeElapsed(ProfileState& s) {
  const auto now = std::chrono::steady_clock::now();
  s.profile->seconds[s.phase] += std::chrono::duration<double>(now - s.last).count();
  s.last = now;
}

}  // namespace

IpmProfile* CurrentIpmProfile() { return profile_state.profile; }

IpmProfileScope::IpmProfileScope(IpmProfile* profile, bool timed)
    : previous_(profile_state.profile),
      previous_timed_(profile_state.timed),
      previous_phase_(profile_state.phase) {
  ProfileState& s = profile_state;
  if (s.profile != nullptr && s.timed) ChargeElapsed(s);
  s.profile = profile;
  s.timed = timed && profile != nullptr;
  s.phase = IpmProfile::kOther;
  if (s.timed) s.last = std::chrono::steady_clock::now();
}

IpmProfileScope::~IpmProfileScope() {
  ProfileState& s = profile_state;
  if (s.timed) ChargeElapsed(s);
  s.profile = previous_;
  s.timed = previous_timed_;
  s.phase = previous_phase_;
  if (s.timed) s.last = std::chrono::steady_clock::now();
}

IpmPhase::IpmPhase(IpmProfile::Phase phase) {
  ProfileState& s = profile_state;
  if (!s.timed) return;
  ChargeElapsed(s);
  outer_ = s.phase;
  s.phase = phase;
}

IpmPhase::~IpmPhase() {
  if (outer_ < 0) return;
  ProfileState& s = profile_state;
  ChargeElapsed(s);
  s.phase = outer_;
}

}  // namespace ampc::internal
