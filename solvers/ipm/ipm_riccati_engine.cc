// The ipm backend's Riccati engine: a QP with stages that fit (CheckIpmStages) solved
// by a backward and a forward recursion over the stages, as the file comment of
// ipm_solver.h describes; the stage blocks live in one arena
// (ipm_block_arena_internal.h), their kernels are dense_kernels_internal.h's.

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "ampc/solvers/ipm/ipm_block_arena_internal.h"
#include "ampc/solvers/ipm/ipm_engine_internal.h"
#include "ampc/solvers/linalg/csc_kernels_internal.h"
#include "ampc/solvers/linalg/dense_kernels_internal.h"
#include "ampc/solvers/qp/stage_qp.h"

namespace ampc::internal {

std::string CheckIpmStages(const QpStageStructure& st, const SparseMatrixd& P,
                           const SparseMatrixd& A, const Eigen::VectorXd& l,
                           const Eigen::VectorXd& u, IpmStageMap* map) {
  const int n = static_cast<int>(P.cols());
  const int m = static_cast<int>(A.rows());
  if (std::string why = st.Validate(n, m); !why.empty()) return "stages: " + why;
  const int stages = st.num_stages();
  if (static_cast<int>(st.dynamics_row.size()) != stages - 1 ||
      static_cast<int>(st.nx.size()) != stages ||
      static_cast<int>(st.x_offset.size()) != stages ||
      static_cast<int>(st.u_offset.size()) != stages) {
    return "stages: inconsistent vector sizes";
  }
  map->var_stage.assign(n, -1);
  map->var_local.assign(n, -1);
  map->row_stage.assign(m, -1);
  map->is_dynamics.assign(m, 0);
  for (int k = 0; k < stages; ++k) {
    for (int i = 0; i < st.nx[k]; ++i) {
      map->var_stage[st.x_offset[k] + i] = k;
      map->var_local[st.x_offset[k] + i] = i;
    }
    for (int i = 0; i < st.nu[k]; ++i) {
      map->var_stage[st.u_offset[k] + i] = k;
      map->var_local[st.u_offset[k] + i] = st.nx[k] + i;
    }
  }
  for (int k = 0; k + 1 < stages; ++k) {
    for (int i = 0; i < st.nx[k + 1]; ++i) {
      const int r = st.dynamics_row[k] + i;
      if (r < 0 || r >= m) return "stages: a dynamics row is out of range";
      map->row_stage[r] = k;
      map->is_dynamics[r] = 1;
      if (!(l[r] == u[r]) || !std::isfinite(l[r])) {
        return "dynamics row " + std::to_string(r) + " (stage " + std::to_string(k) +
               ") is not an equality";
      }
    }
  }
  for (int j = 0; j < n; ++j) {
    if (map->var_stage[j] < 0) return "stages: a variable is in no stage";
    for (SparseMatrixd::InnerIterator it(P, j); it; ++it) {
      if (map->var_stage[it.row()] != map->var_stage[j]) {
        return "P couples stages " + std::to_string(map->var_stage[it.row()]) + " and " +
               std::to_string(map->var_stage[j]);
      }
    }
  }
  map->has_diagonal.assign(m, 0);
  std::vector<char>& has_diagonal = map->has_diagonal;
  for (int j = 0; j < n; ++j) {
    const int s = map->var_stage[j];
    for (SparseMatrixd::InnerIterator it(A, j); it; ++it) {
      const int r = static_cast<int>(it.row());
      if (map->is_dynamics[r]) {
        const int k = map->row_stage[r];
        if (s == k) continue;
        const int local = r - st.dynamics_row[k];
        if (s != k + 1 || map->var_local[j] >= st.nx[k + 1]) {
          return "dynamics row " + std::to_string(r) + " (stage " + std::to_string(k) +
                 ") touches stage " + std::to_string(s);
        }
        if (map->var_local[j] != local) {
          if (it.value() != 0.0) {
            return "dynamics row " + std::to_string(r) +
                   ": the x_{k+1} block is not diagonal";
          }
          continue;
        }
        if (it.value() == 0.0) {
          return "dynamics row " + std::to_string(r) + ": a zero on the x_{k+1} diagonal";
        }
        has_diagonal[r] = 1;
      } else if (map->row_stage[r] < 0) {
        map->row_stage[r] = s;
      } else if (map->row_stage[r] != s) {
        return "row " + std::to_string(r) + " of A touches stages " +
               std::to_string(map->row_stage[r]) + " and " + std::to_string(s);
      }
    }
  }
  for (int r = 0; r < m; ++r) {
    if (map->is_dynamics[r] && !has_diagonal[r]) {
      return "dynamics row " + std::to_string(r) + ": a zero on the x_{k+1} diagonal";
    }
  }
  return {};
}

namespace {

// v[0] where v[i] = v[0] + i for every i (v not empty), else −1.
int Consecutive(const std::vector<int>& v) {
  for (size_t i = 0; i < v.size(); ++i) {
    if (v[i] != v[0] + static_cast<int>(i)) return -1;
  }
  return v.empty() ? -1 : v[0];
}

// to[i] = from[index[i]] for i < n, from one block from[start …] where start ≥ 0.
inline void Gather(const double* from, const std::vector<int>& index, int start, int n,
                   double* to) {
  if (start >= 0) {  // Eigen's packets, not a call of memcpy for a stage's entries.
    Eigen::Map<Eigen::VectorXd>(to, n) =
        Eigen::Map<const Eigen::VectorXd>(from + start, n);
  } else {
    for (int i = 0; i < n; ++i) to[i] = from[index[i]];
  }
}

// to[index[i]] = from[i] for i < n, into one block to[start …] where start ≥ 0.
inline void Scatter(const double* from, const std::vector<int>& index, int start, int n,
                    double* to) {
  if (start >= 0) {
    Eigen::Map<Eigen::VectorXd>(to + start, n) =
        Eigen::Map<const Eigen::VectorXd>(from, n);
  } else {
    for (int i = 0; i < n; ++i) to[index[i]] = from[i];
  }
}

class RiccatiEngine final : public IpmLinearEngine {
 public:
  RiccatiEngine(const IpmData& data, const QpStageStructure& stages, int refinements,
                DenseKernels kernels, IpmMode mode)
      : IpmLinearEngine(data),
        refinements_(mode == IpmMode::kSpeed ? 0 : refinements),
        kernels_(kernels),
        n_(data.n),
        m_(data.m),
        kind_(data.rows.kind),
        bound_col_(data.rows.bound_col),
        bound_a_(data.rows.bound_a),
        P_(data.P),
        A_(data.A),
        map_(data.stage_map) {
    kidx_ = IpmKktIndices(data, &nk_);
    BuildStages(stages);
    sol_.setZero(nk_);
    b_.setZero(nk_);
    ref_.setZero(nk_);
  }

  IpmEngine kind() const override { return IpmEngine::kRiccati; }
  int order() const override { return nk_; }
  bool KeepsAnalysis() const override { return true; }
  bool CheckConvex(double shift) override;
  // The backward recursion of the file comment: H_k with the stage's bounds, rows and
  // the dynamics k → k+1 eliminated; a factor that is not positive definite means K lost
  // the inertia of the step (as a wrong pivot count of the LDLᵀ).
  bool Factor(const IpmNewton& nt) override;
  void Solve(IpmNewton* nt) override;
  // ax = A x (free rows: 0), px = P x, aty = Aᵀ yfull from the stage blocks.
  void Products(const Eigen::VectorXd& x, const Eigen::VectorXd& yfull,
                Eigen::VectorXd* ax, Eigen::VectorXd* px, Eigen::VectorXd* aty) override;
  void CompleteRowProducts(const Eigen::VectorXd& dx, Eigen::VectorXd* adx) override {
    Multiply(A_, dx, adx);  // The dynamics rows too.
  }
  // The x_{k+1} diagonal must stay nonzero (the pattern alone does not say so).
  bool AcceptsValues(const QpProblem& p, const SparseMatrixd& P0,
                     const SparseMatrixd& A0) const override {
    return CheckIpmStages(*p.stages, P0, A0, p.l, p.u, &accepts_map_).empty();
  }
  void UpdateValues() override { StageValues(); }

 private:
  // Riccati engine: per stage k the block H_k of [x_k; u_k] (bounds, the stage's own
  // general and equality rows eliminated), the dynamics k → k+1 as [G_k, M_k] with M_k
  // diagonal, and the factors of the backward recursion (see the file comment). All
  // sized at Setup. The factors, the products and the vector solves are
  // dense_kernels_internal.h's; the row and dynamics blocks are held transposed, so that
  // the kernels read them by contiguous columns.
  struct Stage {
    int nx = 0, nu = 0, d = 0;  // d = nx + nu; the stage's local order is [x; u].
    std::vector<int> vars;      // Local index → variable.
    // vars[0] where vars[a] = vars[0] + a for every a (the stage-wise builders' order),
    // else −1; dyn0 the same of dyn_kkt. Where set, the solves copy the stage's entries
    // as one contiguous block instead of gathering them by index.
    int var0 = -1, dyn0 = -1;
    std::vector<int> rows;  // Its equality and general rows (not dynamics).
    // Scaled P block, as its entries (both triangles, column by column: local row,
    // local column, value): the stage-wise builders' Q, S, R are mostly zeros (16 of the
    // 400 entries of a stage on the scaling family's nx = 16, nu = 2 QP), and the
    // iteration reads this block three times (H_k, the residual, P x). H: the
    // iteration's H_k, lower triangle only: the factor leaves there, in place, the
    // Cholesky factors L_u of H_uu (u block) and L_P of P_k (x block); W goes to Wt.
    std::vector<int> hb_row, hb_col;
    std::vector<double> hb_val;
    // H, C, Gm, Pk and Wt are views of the workspace's block arena (BuildStages).
    Eigen::Map<Eigen::MatrixXd> H{nullptr, 0, 0};
    // y += Hb w (w, y stage vectors in the order [x; u]).
    void HbMultiplyAdd(const double* w, double* y) const;
    // d × rows: StageValues writes in column e the scaled values of rows[e], GroupRows
    // then keeps in column g those of group g (g < reps.size()), in place.
    Eigen::Map<Eigen::MatrixXd> C{nullptr, 0, 0};
    Eigen::VectorXd weight;  // Per row: Θ or 1/δ.
    // Rows of equal values (a two-sided bound written as two one-sided rows) share one
    // term of the factor's rank update and one dot product or axpy in the solves: row e
    // is in group group[e], whose first row is reps[group[e]]. gw: a group's weight
    // (the factor); gv, gr: a group's sums or dot products (the solve, the residual).
    std::vector<int> reps, group;
    Eigen::VectorXd gw, gv, gr;
    int dyn_row = -1, ndyn = 0;  // Dynamics rows k → k+1 (k < N).
    std::vector<int> dyn_kkt;    // Their KKT indices.
    Eigen::VectorXd M;           // ndyn, the x_{k+1} diagonal.
    // d × ndyn: G_kᵀM_k⁻¹ (StageValues writes G_kᵀ first).
    Eigen::Map<Eigen::MatrixXd> Gm{nullptr, 0, 0};
    // P_k = L_P L_Pᵀ, both triangles (nx × nx): the solve's products with P_{k+1} as one
    // register-blocked product each, not two triangular ones.
    Eigen::Map<Eigen::MatrixXd> Pk{nullptr, 0, 0};
    // Wᵀ = H_xu L_u⁻ᵀ (nx × nu, W = L_u⁻¹H_ux): by columns of nx entries, so that the
    // factor's P_k = H_xx − WᵀW and the solve's Wᵀy and W x run in the register-blocked
    // kernels (W itself has nu rows, often 1 or 2).
    Eigen::Map<Eigen::MatrixXd> Wt{nullptr, 0, 0};
    // Solve: y = L_u⁻¹ r_u; c = M_k⁻¹e_k (e_k: the dynamics rows' right-hand side).
    Eigen::VectorXd r, p, y, c, t, wv, lam;
    Eigen::VectorXd hd;      // ρ + the bounds' Θa² on H's diagonal.
    Eigen::VectorXd rv, rk;  // RiccatiResidual: v's [x; u], K v there;
    Eigen::VectorXd gd;      // and G_k times v's [x; u].

    void GroupRows();  // reps, group and C's groups (no allocation after BuildStages).
    // gv[g] = group g's row values · w, w a stage vector in the order [x; u].
    void GroupDots(DenseKernels kernels, const double* w);
  };
  void BuildStages(const QpStageStructure& s);  // The blocks (values too).
  void StageValues();                           // Hb, C, G, M from the scaled P, A.
  void SolveRiccati(Eigen::VectorXd* b);        // K⁻¹b in place (KKT index space).
  // r = b − K v by the stage blocks (KKT index space; the engine has no K).
  void RiccatiResidual(const Eigen::VectorXd& v, const Eigen::VectorXd& b,
                       Eigen::VectorXd* r);
  // adx = A dx on every row but the dynamics (which the step does not read), from the
  // bounds and the stages' rows.
  void RowProducts(const Eigen::VectorXd& dx, Eigen::VectorXd* adx);

  // Iterative refinement steps at most: 0 in speed mode, where Solve computes no
  // residual of K either (HPIPM's speed mode refines neither predictor nor corrector).
  const int refinements_;
  const DenseKernels kernels_;  // The copy of the dense kernels this engine runs.
  const int n_, m_;
  const std::vector<signed char>& kind_;
  const std::vector<int>& bound_col_;
  const std::vector<double>& bound_a_;
  const SparseMatrixd& P_;
  const SparseMatrixd& A_;
  IpmStageMap map_;        // The data's, with the rows' places in their stages (row_pos).
  std::vector<int> kidx_;  // Per row of A: its KKT index, or −1.
  int nk_ = 0;
  std::vector<Stage> st_;
  BlockArena stage_blocks_;  // Every stage's H, C, Gm, Pk and Wt, stage after stage.
  // Factor's scratch, sized for the largest stage: a stage's [Cᵀ diag(√weight), V]
  // (one group a column; V = G_kᵀM_k⁻¹L_{k+1}, L_{k+1} the Cholesky factor of P_{k+1}),
  // for one rank update H_k += cw cwᵀ.
  Eigen::MatrixXd cw_;
  // Whether no solve has used the current factorization yet (so also before the
  // first), and whether the first one that did needed refinement (Solve).
  bool factor_unused_ = true;
  bool first_solve_refined_ = false;
  Eigen::VectorXd b_, sol_, ref_;     // nk: right-hand side, solution, refinement.
  std::vector<double> convex_block_;  // CheckConvex's stage block (grown, never shrunk).
  mutable IpmStageMap accepts_map_;   // AcceptsValues' map (kept: sized once).
};

void RiccatiEngine::BuildStages(const QpStageStructure& ss) {
  const int stages = ss.num_stages();
  st_.clear();
  st_.resize(stages);  // Default-constructed in place: an LLT is not copied.
  map_.row_pos.assign(m_, -1);
  for (int k = 0; k < stages; ++k) {
    Stage& s = st_[k];
    s.nx = ss.nx[k];
    s.nu = ss.nu[k];
    s.d = s.nx + s.nu;
    for (int i = 0; i < s.nx; ++i) s.vars.push_back(ss.x_offset[k] + i);
    for (int i = 0; i < s.nu; ++i) s.vars.push_back(ss.u_offset[k] + i);
  }
  for (int i = 0; i < m_; ++i) {
    if (map_.is_dynamics[i] || (kind_[i] != kEqualityRow && kind_[i] != kGeneralRow))
      continue;
    Stage& s = st_[std::max(map_.row_stage[i], 0)];
    map_.row_pos[i] = static_cast<int>(s.rows.size());
    s.rows.push_back(i);
  }
  for (int k = 0; k < stages; ++k) {
    Stage& s = st_[k];
    const int nr = static_cast<int>(s.rows.size());
    s.weight.setZero(nr);
    s.reps.reserve(nr);
    s.group.assign(nr, 0);
    for (Eigen::VectorXd* v : {&s.gw, &s.gv, &s.gr}) v->setZero(nr);
    if (k + 1 < stages) {
      s.dyn_row = ss.dynamics_row[k];
      s.ndyn = ss.nx[k + 1];
      for (int i = 0; i < s.ndyn; ++i) s.dyn_kkt.push_back(kidx_[s.dyn_row + i]);
    }
    s.var0 = Consecutive(s.vars);
    s.dyn0 = Consecutive(s.dyn_kkt);
    s.M.setZero(s.ndyn);
    for (Eigen::VectorXd* v : {&s.r, &s.wv, &s.hd, &s.rv, &s.rk}) v->setZero(s.d);
    s.p.setZero(s.nx);
    s.y.setZero(s.nu);
    for (Eigen::VectorXd* v : {&s.c, &s.t, &s.lam, &s.gd}) v->setZero(s.ndyn);
  }
  // The blocks' views, stage after stage in one zeroed arena, each on its own cache
  // lines: H (d × d), C (d × rows), Gm (d × ndyn), Pk (nx × nx), Wt (nx × nu).
  const auto blocks = [](const Stage& s) {
    const Eigen::Index d = s.d, nx = s.nx;
    return std::array<std::pair<Eigen::Index, Eigen::Index>, 5>{
        {{d, d},
         {d, static_cast<Eigen::Index>(s.rows.size())},
         {d, s.ndyn},
         {nx, nx},
         {nx, s.nu}}};
  };
  Eigen::Index total = 0;
  for (const Stage& s : st_) {
    for (const auto& [r, c] : blocks(s)) total += BlockSize(r, c);
  }
  stage_blocks_ = AllocateBlocks(static_cast<size_t>(total));
  double* next_block = stage_blocks_.get();
  std::fill(next_block, next_block + total, 0.0);
  for (Stage& s : st_) {
    Eigen::Map<Eigen::MatrixXd>* views[] = {&s.H, &s.C, &s.Gm, &s.Pk, &s.Wt};
    const auto sizes = blocks(s);
    for (int b = 0; b < 5; ++b) {
      const auto [r, c] = sizes[b];
      new (views[b]) Eigen::Map<Eigen::MatrixXd>(next_block, r, c);  // Re-seated.
      next_block += BlockSize(r, c);
    }
  }
  Eigen::Index d_max = 0, cols_max = 0;
  for (const Stage& s : st_) {
    d_max = std::max(d_max, static_cast<Eigen::Index>(s.d));
    cols_max = std::max(cols_max, static_cast<Eigen::Index>(s.rows.size() + s.ndyn));
  }
  cw_.setZero(d_max, cols_max);
  StageValues();
}

void RiccatiEngine::StageValues() {
  for (Stage& s : st_) {
    s.hb_row.clear();  // Capacity kept: a values-only update does not allocate here.
    s.hb_col.clear();
    s.hb_val.clear();
    s.C.setZero();
    s.Gm.setZero();
    s.M.setZero();
  }
  const std::vector<int>& vs = map_.var_stage;
  const std::vector<int>& vl = map_.var_local;
  for (int j = 0; j < n_; ++j) {
    Stage& s = st_[vs[j]];
    const int a = vl[j];
    for (SparseMatrixd::InnerIterator it(P_, j); it; ++it) {
      // One entry per (row, column): P has no duplicates and the stages do not overlap.
      s.hb_row.push_back(vl[it.row()]);
      s.hb_col.push_back(a);
      s.hb_val.push_back(it.value());
    }
    for (SparseMatrixd::InnerIterator it(A_, j); it; ++it) {
      const int r = static_cast<int>(it.row());
      if (map_.is_dynamics[r]) {
        Stage& sd = st_[map_.row_stage[r]];
        const int local = r - sd.dyn_row;
        if (&sd == &s) {
          sd.Gm(a, local) = it.value();
        } else if (a == local) {
          sd.M[local] = it.value();  // Else a zero off the diagonal (checked).
        }
      } else if (map_.row_pos[r] >= 0) {
        st_[std::max(map_.row_stage[r], 0)].C(a, map_.row_pos[r]) = it.value();
      }
    }
  }
  for (Stage& s : st_) {
    s.GroupRows();
    for (int i = 0; i < s.ndyn; ++i) s.Gm.col(i) /= s.M[i];
  }
}

void RiccatiEngine::Stage::GroupRows() {
  reps.clear();
  for (int e = 0; e < static_cast<int>(rows.size()); ++e) {
    int g = 0;
    const int groups = static_cast<int>(reps.size());
    while (g < groups && !(C.col(reps[g]) == C.col(e))) ++g;
    if (g == groups) reps.push_back(e);
    group[e] = g;
  }
  // reps[g] ≥ g, increasing: column reps[g] is still the row's when it moves to g.
  for (size_t g = 0; g < reps.size(); ++g) C.col(g) = C.col(reps[g]);
}

void RiccatiEngine::Stage::HbMultiplyAdd(const double* w, double* y) const {
  const size_t ne = hb_val.size();
  for (size_t e = 0; e < ne; ++e) y[hb_row[e]] += hb_val[e] * w[hb_col[e]];
}

void RiccatiEngine::Stage::GroupDots(DenseKernels kernels, const double* w) {
  ColumnDots(kernels, C.data(), d, d, static_cast<int>(reps.size()), w, gv.data());
}

// The backward recursion of the file comment: H_k with the stage's bounds, rows and the
// dynamics k → k+1 eliminated; a factor that is not positive definite means K lost the
// inertia of the step (as a wrong pivot count of the LDLᵀ).
bool RiccatiEngine::Factor(const IpmNewton& nt) {
  const IpmPhase phase(IpmProfile::kFactorization);
  factor_unused_ = true;
  const double de = nt.delta_eq;
  for (Stage& s : st_) s.hd.setConstant(nt.rho);
  for (int i = 0; i < m_; ++i) {
    if (kind_[i] != kBoundRow) continue;
    const int j = bound_col_[i];
    st_[map_.var_stage[j]].hd[map_.var_local[j]] +=
        nt.theta[i] * bound_a_[i] * bound_a_[i];
  }
  for (int k = static_cast<int>(st_.size()) - 1; k >= 0; --k) {
    Stage& s = st_[k];
    const int nx = s.nx, nu = s.nu, d = s.d;
    // H_k = H_b: in the recursion's pass, one sweep over the stages. Only its lower
    // triangle is read and written below, so only that is set.
    double* h = s.H.data();
    for (int j = 0; j < d; ++j) std::fill(h + j + j * d, h + (j + 1) * d, 0.0);
    for (size_t e = 0; e < s.hb_val.size(); ++e) {
      if (s.hb_row[e] >= s.hb_col[e]) h[s.hb_row[e] + s.hb_col[e] * d] = s.hb_val[e];
    }
    s.H.diagonal() += s.hd;
    const int nr = static_cast<int>(s.rows.size());
    for (int e = 0; e < nr; ++e) {
      s.weight[e] = kind_[s.rows[e]] == kEqualityRow ? 1.0 / de : nt.theta[s.rows[e]];
    }
    const int ng = static_cast<int>(s.reps.size());
    s.gw.head(ng).setZero();
    for (int e = 0; e < nr; ++e) s.gw[s.group[e]] += s.weight[e];
    for (int g = 0; g < ng; ++g) {
      cw_.col(g).head(d) = std::sqrt(s.gw[g]) * s.C.col(g);
    }
    if (s.ndyn > 0) {
      // G_kᵀM_k⁻¹P_{k+1}M_k⁻¹G_k = VVᵀ, V = G_kᵀM_k⁻¹L_{k+1} (stage k + 1's factor).
      const Stage& next = st_[k + 1];
      MultiplyByLower(kernels_, s.Gm.data(), d, d, next.H.data(), next.d, next.nx,
                      cw_.data() + ng * cw_.rows(), static_cast<int>(cw_.rows()));
    }
    AddGramLower(kernels_, h, d, d, cw_.data(), static_cast<int>(cw_.rows()),
                 ng + s.ndyn);
    if (nu > 0) {
      double* lu = h + nx + nx * d;
      if (!CholeskyLower(kernels_, lu, d, nu)) return false;
      // Wᵀ = H_xu L_u⁻ᵀ, column t at a time: (H_xu(:, t) − Σ_{c<t} Wᵀ(:, c) L_u(t, c)) /
      // L_u(t, t), H_xu(:, t) being row t of the ux block.
      double* wt = s.Wt.data();
      for (int t = 0; t < nu; ++t) {
        double* col = wt + t * nx;
        for (int a = 0; a < nx; ++a) col[a] = h[nx + t + a * d];
        for (int c = 0; c < t; ++c) {
          const double f = lu[t + c * d];
          if (f != 0.0) Axpy(-f, wt + c * nx, nx, col);
        }
        const double inv = 1.0 / lu[t + t * d];
        for (int a = 0; a < nx; ++a) col[a] *= inv;
      }
    }
    if (nx > 0) {
      if (nu > 0)
        SubtractGramLower(kernels_, h, d, nx, s.Wt.data(), nx, nu);  // P_k = H_xx − WᵀW.
      if (k > 0) {  // Stage 0's P is not multiplied (no dynamics into it).
        for (int j = 0; j < nx; ++j) {
          for (int i = j; i < nx; ++i) s.Pk(i, j) = s.Pk(j, i) = h[i + j * d];
        }
      }
      if (!CholeskyLower(kernels_, h, d, nx)) return false;
    }
  }
  return true;
}

// K⁻¹b by the recursion (b in KKT order, overwritten): the stage's general and equality
// rows folded into its right-hand side, the backward pass for p_k, the forward pass for
// x_k, u_k and λ_k, then the eliminated rows' multipliers.
void RiccatiEngine::SolveRiccati(Eigen::VectorXd* bp) {
  Eigen::VectorXd& b = *bp;
  const int last = static_cast<int>(st_.size()) - 1;
  // One pass over the stages each way: stage k reads its part of b in the backward
  // pass and writes its part of the solution in the forward one (b's entries are each
  // one stage's, and the backward pass has read all of them before the first write).
  for (int k = last; k >= 0; --k) {
    Stage& s = st_[k];
    const int nx = s.nx, nu = s.nu, d = s.d;
    const double* h = s.H.data();
    Gather(b.data(), s.vars, s.var0, d, s.r.data());
    const int ng = static_cast<int>(s.reps.size());
    s.gv.head(ng).setZero();
    for (size_t e = 0; e < s.rows.size(); ++e) {
      s.gv[s.group[e]] += s.weight[static_cast<Eigen::Index>(e)] * b[kidx_[s.rows[e]]];
    }
    MultiplyAdd(kernels_, s.C.data(), d, d, ng, s.gv.data(), s.r.data());
    if (s.ndyn > 0) {  // r_k −= G_kᵀM_k⁻¹(p_{k+1} − P_{k+1}c), c = M_k⁻¹e_k.
      const Stage& next = st_[k + 1];
      Gather(b.data(), s.dyn_kkt, s.dyn0, s.ndyn, s.c.data());
      s.c.array() /= s.M.array();
      s.t = -next.p;
      MultiplyAdd(kernels_, next.Pk.data(), s.ndyn, s.ndyn, s.ndyn, s.c.data(),
                  s.t.data());
      MultiplyAdd(kernels_, s.Gm.data(), d, d, s.ndyn, s.t.data(), s.r.data());
    }
    if (nu > 0) {
      s.y = s.r.tail(nu);
      LowerSolve(h + nx + nx * d, d, nu, s.y.data());
    }
    s.p.setZero();  // p = r_x − Wᵀy.
    MultiplyAdd(kernels_, s.Wt.data(), nx, nx, nu, s.y.data(), s.p.data());
    for (int a = 0; a < nx; ++a) s.p[a] = s.r[a] - s.p[a];
  }
  if (st_[0].nx > 0) {
    st_[0].wv.head(st_[0].nx) = st_[0].p;
    CholeskySolve(st_[0].H.data(), st_[0].d, st_[0].nx, st_[0].wv.data());
  }
  for (int k = 0; k <= last; ++k) {
    Stage& s = st_[k];
    const int nx = s.nx, nu = s.nu, d = s.d;
    const double* h = s.H.data();
    if (nu > 0) {  // u_k = L_u⁻ᵀ(y − W x_k).
      double* u = s.wv.data() + nx;
      ColumnDots(kernels_, s.Wt.data(), nx, nx, nu, s.wv.data(), u);
      for (int i = 0; i < nu; ++i) u[i] = s.y[i] - u[i];
      LowerTransposeSolve(h + nx + nx * d, d, nu, u);
    }
    if (s.ndyn > 0) {  // x_{k+1} = c − M⁻¹G_k w_k, λ_k = M⁻¹(p_{k+1} − P_{k+1}x_{k+1}).
      Stage& next = st_[k + 1];
      ColumnDots(kernels_, s.Gm.data(), d, d, s.ndyn, s.wv.data(), next.wv.data());
      for (int i = 0; i < s.ndyn; ++i) next.wv[i] = s.c[i] - next.wv[i];
      s.lam.setZero();
      MultiplyAdd(kernels_, next.Pk.data(), s.ndyn, s.ndyn, s.ndyn, next.wv.data(),
                  s.lam.data());
      s.lam = (next.p - s.lam).cwiseQuotient(s.M);
    }
    // Stage k is final: its x_k, u_k, λ_k and the multipliers of its rows.
    Scatter(s.wv.data(), s.vars, s.var0, d, b.data());
    Scatter(s.lam.data(), s.dyn_kkt, s.dyn0, s.ndyn, b.data());
    s.GroupDots(kernels_, s.wv.data());
    for (size_t e = 0; e < s.rows.size(); ++e) {
      double& v = b[kidx_[s.rows[e]]];
      v = s.weight[static_cast<Eigen::Index>(e)] * (s.gv[s.group[e]] - v);
    }
  }
}

// The Riccati engine's K by blocks: per stage H_b + diag(hd) on [x; u], the stage's rows
// C with −1/weight on their diagonal, the dynamics [G_k, M_k] with 0 on theirs (FillKkt's
// K but for that 0, where the sparse engines put −δ).
void RiccatiEngine::RiccatiResidual(const Eigen::VectorXd& v, const Eigen::VectorXd& b,
                                    Eigen::VectorXd* rp) {
  Eigen::VectorXd& r = *rp;
  r = b;
  for (size_t k = 0; k < st_.size(); ++k) {
    Stage& s = st_[k];
    const int d = s.d;
    Gather(v.data(), s.vars, s.var0, d, s.rv.data());
    s.rk = s.hd.cwiseProduct(s.rv);
    s.HbMultiplyAdd(s.rv.data(), s.rk.data());
    const int ng = static_cast<int>(s.reps.size());
    s.GroupDots(kernels_, s.rv.data());
    s.gr.head(ng).setZero();
    for (size_t e = 0; e < s.rows.size(); ++e) {
      const int ki_row = kidx_[s.rows[e]];
      const double vr = v[ki_row];
      s.gr[s.group[e]] += vr;
      r[ki_row] -= s.gv[s.group[e]] - vr / s.weight[static_cast<Eigen::Index>(e)];
    }
    MultiplyAdd(kernels_, s.C.data(), d, d, ng, s.gr.data(), s.rk.data());
    if (s.ndyn > 0) {
      const Stage& next = st_[k + 1];
      // G_k = M_k G_mᵀ: G_k v = M_k (G_mᵀv), G_kᵀλ = G_m (M_k λ).
      ColumnDots(kernels_, s.Gm.data(), d, d, s.ndyn, s.rv.data(), s.gd.data());
      for (int i = 0; i < s.ndyn; ++i) {
        const double lv = v[s.dyn_kkt[i]];
        s.t[i] = s.M[i] * lv;
        r[s.dyn_kkt[i]] -= s.M[i] * (s.gd[i] + v[next.vars[i]]);
        r[next.vars[i]] -= s.t[i];
      }
      MultiplyAdd(kernels_, s.Gm.data(), d, d, s.ndyn, s.t.data(), s.rk.data());
    }
    for (int a = 0; a < d; ++a) r[s.vars[a]] -= s.rk[a];
  }
}

void RiccatiEngine::RowProducts(const Eigen::VectorXd& dx, Eigen::VectorXd* adxp) {
  Eigen::VectorXd& adx = *adxp;
  for (int i = 0; i < m_; ++i) {
    if (kind_[i] == kBoundRow) adx[i] = bound_a_[i] * dx[bound_col_[i]];
  }
  for (Stage& s : st_) {
    Gather(dx.data(), s.vars, s.var0, s.d, s.rv.data());
    s.GroupDots(kernels_, s.rv.data());
    for (size_t e = 0; e < s.rows.size(); ++e) adx[s.rows[e]] = s.gv[s.group[e]];
  }
}

void RiccatiEngine::Products(const Eigen::VectorXd& x, const Eigen::VectorXd& yfull,
                             Eigen::VectorXd* axp, Eigen::VectorXd* pxp,
                             Eigen::VectorXd* atyp) {
  Eigen::VectorXd& ax = *axp;
  Eigen::VectorXd& px = *pxp;
  Eigen::VectorXd& aty = *atyp;
  aty.setZero();
  for (int i = 0; i < m_; ++i) {
    ax[i] = 0.0;  // The stages write their rows below.
    if (kind_[i] != kBoundRow) continue;
    ax[i] = bound_a_[i] * x[bound_col_[i]];
    aty[bound_col_[i]] += bound_a_[i] * yfull[i];
  }
  for (size_t k = 0; k < st_.size(); ++k) {
    Stage& s = st_[k];
    const int d = s.d;
    Gather(x.data(), s.vars, s.var0, d, s.rv.data());
    s.rk.setZero();
    s.HbMultiplyAdd(s.rv.data(), s.rk.data());
    Scatter(s.rk.data(), s.vars, s.var0, d, px.data());
    const int ng = static_cast<int>(s.reps.size());
    s.GroupDots(kernels_, s.rv.data());
    s.gr.head(ng).setZero();
    for (size_t e = 0; e < s.rows.size(); ++e) {
      ax[s.rows[e]] = s.gv[s.group[e]];
      s.gr[s.group[e]] += yfull[s.rows[e]];
    }
    s.rk.setZero();
    MultiplyAdd(kernels_, s.C.data(), d, d, ng, s.gr.data(), s.rk.data());
    if (s.ndyn > 0) {  // As in RiccatiResidual: G_k = M_k G_mᵀ.
      const Stage& next = st_[k + 1];
      ColumnDots(kernels_, s.Gm.data(), d, d, s.ndyn, s.rv.data(), s.gd.data());
      for (int i = 0; i < s.ndyn; ++i) {
        const int r = s.dyn_row + i;
        ax[r] = s.M[i] * (s.gd[i] + x[next.vars[i]]);
        s.t[i] = s.M[i] * yfull[r];
        aty[next.vars[i]] += s.t[i];
      }
      MultiplyAdd(kernels_, s.Gm.data(), d, d, s.ndyn, s.t.data(), s.rk.data());
    }
    for (int a = 0; a < d; ++a) aty[s.vars[a]] += s.rk[a];
  }
}

// By a dense Cholesky factor of each stage's block (P is block diagonal over the
// stages).
bool RiccatiEngine::CheckConvex(double shift) {
  const SparseMatrixd& P0 = data_.P0;
  for (const Stage& s : st_) {
    if (s.d == 0) continue;
    const std::size_t size = static_cast<std::size_t>(s.d) * s.d;
    if (convex_block_.size() < size) convex_block_.resize(size);
    Eigen::Map<Eigen::MatrixXd> B0(convex_block_.data(), s.d, s.d);
    B0.setZero();
    B0.diagonal().setConstant(shift);
    for (int a = 0; a < s.d; ++a) {
      for (SparseMatrixd::InnerIterator it(P0, s.vars[a]); it; ++it)
        B0(map_.var_local[it.row()], a) += it.value();
    }
    if (!CholeskyLower(kernels_, B0.data(), s.d, s.d)) return false;
  }
  return true;
}

void RiccatiEngine::Solve(IpmNewton* nt) {
  const IpmPhase phase(IpmProfile::kSolve);
  IpmProfile* profile = CurrentIpmProfile();
  if (profile != nullptr) ++profile->solves;
  Eigen::VectorXd& b = b_;
  IpmKktRhs(data_, kidx_, *nt, &b);
  sol_ = b;
  SolveRiccati(&sol_);
  // Iterative refinement against K (robust mode): the residual of the first solve with
  // a factorization is checked, and of the later ones (the corrector's) only if the
  // first needed refinement: the recursion's rounding is the factor's, whatever the
  // right-hand side, and the check costs about a tenth of the solve.
  Eigen::VectorXd& r = ref_;
  const bool first_solve = factor_unused_;
  const bool check = refinements_ > 0 && (first_solve || first_solve_refined_);
  if (first_solve) {
    factor_unused_ = false;
    first_solve_refined_ = false;
  }
  if (check) {
    const IpmPhase refine(IpmProfile::kRefinement);
    for (int it = 0; it < refinements_; ++it) {
      RiccatiResidual(sol_, b, &r);
      if (profile != nullptr) ++profile->residuals;
      const double rn = r.lpNorm<Eigen::Infinity>();
      if (!(rn > 1e-14 * (1.0 + b.lpNorm<Eigen::Infinity>()))) break;
      if (first_solve) first_solve_refined_ = true;
      SolveRiccati(&r);
      sol_ += r;
      if (profile != nullptr) ++profile->refinements;
    }
  }
  nt->dx = sol_.head(n_);
  RowProducts(nt->dx, &nt->adx);
  IpmKktRowSteps(data_, kidx_, sol_, nt);
}

}  // namespace

std::unique_ptr<IpmLinearEngine> MakeIpmRiccatiEngine(const IpmData& data,
                                                      const QpStageStructure& stages,
                                                      int refinements,
                                                      DenseKernels kernels,
                                                      IpmMode mode) {
  return std::make_unique<RiccatiEngine>(data, stages, refinements, kernels, mode);
}

}  // namespace ampc::internal
