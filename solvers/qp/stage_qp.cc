#include "ampc/solvers/qp/stage_qp.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ampc {
namespace {

template <typename... Parts>
std::string Say(const Parts&... parts) {
  std::ostringstream s;
  (s << ... << parts);
  return s.str();
}

// Whether a stage's state bounds are rows of the flattened QP (x_0 is given).
bool HasStateBoundRows(const StageQpStage& s, int k) {
  return k > 0 && s.x_min.size() > 0;
}
bool HasInputBoundRows(const StageQpStage& s) { return s.u_min.size() > 0; }

QpStageStructure MakeStructure(const StageQp& qp, int* n, int* m) {
  const int stages = static_cast<int>(qp.stages.size());
  QpStageStructure st;
  for (auto* v : {&st.x_offset, &st.nx, &st.u_offset, &st.nu, &st.bound_row,
                  &st.num_bound_rows, &st.general_row, &st.num_general_rows}) {
    v->assign(stages, 0);
  }
  st.dynamics_row.assign(stages - 1, 0);
  int var = 0;
  int row = 0;
  for (int k = 0; k < stages; ++k) {
    const StageQpStage& s = qp.stages[k];
    st.x_offset[k] = var;
    st.nx[k] = k > 0 ? s.nx() : 0;
    var += st.nx[k];
    st.u_offset[k] = var;
    st.nu[k] = s.nu();
    var += st.nu[k];
    st.bound_row[k] = row;
    st.num_bound_rows[k] =
        (HasStateBoundRows(s, k) ? s.nx() : 0) + (HasInputBoundRows(s) ? s.nu() : 0);
    row += st.num_bound_rows[k];
    st.general_row[k] = row;
    st.num_general_rows[k] = s.ng();
    row += s.ng();
    if (k + 1 < stages) {
      st.dynamics_row[k] = row;
      row += qp.stages[k + 1].nx();
    }
  }
  *n = var;
  *m = row;
  return st;
}

// Walks the entries of P (column by column, rows increasing within a column) and calls
// put(row, value) for each, col_end(column) after each column.
template <typename Put, typename ColEnd>
void WalkP(const StageQp& qp, const QpStageStructure& st, Put put, ColEnd col_end) {
  int col = 0;
  for (int k = 0; k < st.num_stages(); ++k) {
    const StageQpStage& s = qp.stages[k];
    const int xo = st.x_offset[k];
    const int uo = st.u_offset[k];
    for (int i = 0; i < st.nx[k]; ++i) {  // column of x_k,i
      for (int r = 0; r < s.nx(); ++r) put(xo + r, s.Q(r, i));
      for (int r = 0; r < s.nu(); ++r) put(uo + r, s.S(r, i));
      col_end(col++);
    }
    for (int i = 0; i < st.nu[k]; ++i) {  // column of u_k,i
      for (int r = 0; r < st.nx[k]; ++r) put(xo + r, s.S(i, r));
      for (int r = 0; r < s.nu(); ++r) put(uo + r, s.R(r, i));
      col_end(col++);
    }
  }
}

// The same for A: a column of x_k meets the dynamics k−1 (identity), its bound row,
// stage k's general rows and the dynamics k (−A_k); a column of u_k its bound row, the
// general rows and the dynamics k (−B_k).
template <typename Put, typename ColEnd>
void WalkA(const StageQp& qp, const QpStageStructure& st, Put put, ColEnd col_end) {
  int col = 0;
  const int last = st.num_stages() - 1;
  for (int k = 0; k <= last; ++k) {
    const StageQpStage& s = qp.stages[k];
    const bool x_rows = HasStateBoundRows(s, k);
    for (int i = 0; i < st.nx[k]; ++i) {
      put(st.dynamics_row[k - 1] + i, 1.0);
      if (x_rows) put(st.bound_row[k] + i, 1.0);
      for (int r = 0; r < s.ng(); ++r) put(st.general_row[k] + r, s.C(r, i));
      if (k < last) {
        for (int r = 0; r < s.A.rows(); ++r) put(st.dynamics_row[k] + r, -s.A(r, i));
      }
      col_end(col++);
    }
    const int u_first = st.bound_row[k] + (x_rows ? s.nx() : 0);
    for (int i = 0; i < st.nu[k]; ++i) {
      if (HasInputBoundRows(s)) put(u_first + i, 1.0);
      for (int r = 0; r < s.ng(); ++r) put(st.general_row[k] + r, s.D(r, i));
      if (k < last) {
        for (int r = 0; r < s.B.rows(); ++r) put(st.dynamics_row[k] + r, -s.B(r, i));
      }
      col_end(col++);
    }
  }
}

// Builds a CSC matrix of the walked pattern and values.
template <typename Walk>
SparseMatrixd BuildCsc(int rows, int cols, Walk walk) {
  std::vector<int> outer(cols + 1, 0);
  std::vector<int> inner;
  std::vector<double> values;
  walk(
      [&](int r, double v) {
        inner.push_back(r);
        values.push_back(v);
      },
      [&](int c) { outer[c + 1] = static_cast<int>(inner.size()); });
  SparseMatrixd m(rows, cols);
  m.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), m.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), m.innerIndexPtr());
  std::copy(values.begin(), values.end(), m.valuePtr());
  return m;
}

// Overwrites the values of a CSC matrix built by BuildCsc; true when one changed.
template <typename Walk>
bool RewriteCsc(SparseMatrixd* m, Walk walk) {
  double* value = m->valuePtr();
  bool changed = false;
  walk(
      [&](int, double v) {
        changed |= (*value != v);
        *value++ = v;
      },
      [](int) {});
  return changed;
}

// Writes q, l, u and r of the flattened QP.
void WriteVectors(const StageQp& qp, const QpStageStructure& st, QpProblem* out) {
  const StageQpStage& s0 = qp.stages[0];
  const int last = st.num_stages() - 1;
  // x_0ᵀ Q_0 x_0 column by column: a product inside dot() would allocate a temporary
  // (values-only rewrites must not allocate).
  double x0_q_x0 = 0.0;
  for (Eigen::Index i = 0; i < qp.x0.size(); ++i) {
    x0_q_x0 += qp.x0(i) * s0.Q.col(i).dot(qp.x0);
  }
  out->r = qp.c + 0.5 * x0_q_x0 + s0.q.dot(qp.x0);
  for (int k = 0; k <= last; ++k) {
    const StageQpStage& s = qp.stages[k];
    out->q.segment(st.x_offset[k], st.nx[k]) = s.q.head(st.nx[k]);
    auto qu = out->q.segment(st.u_offset[k], st.nu[k]);
    qu = s.r;
    if (k == 0) qu.noalias() += s.S * qp.x0;
    int row = st.bound_row[k];
    if (HasStateBoundRows(s, k)) {
      out->l.segment(row, s.nx()) = s.x_min;
      out->u.segment(row, s.nx()) = s.x_max;
      row += s.nx();
    }
    if (HasInputBoundRows(s)) {
      out->l.segment(row, s.nu()) = s.u_min;
      out->u.segment(row, s.nu()) = s.u_max;
    }
    auto gl = out->l.segment(st.general_row[k], s.ng());
    auto gu = out->u.segment(st.general_row[k], s.ng());
    gl = s.g_min;
    gu = s.g_max;
    if (k == 0 && s.ng() > 0) {
      // C_0 x_0 is known: it shifts both sides (infinite sides stay infinite).
      for (int r = 0; r < s.ng(); ++r) {
        const double shift = s.C.row(r).dot(qp.x0);
        if (gl(r) > -kQpInfinity) gl(r) -= shift;
        if (gu(r) < kQpInfinity) gu(r) -= shift;
      }
    }
    if (k < last) {
      auto bl = out->l.segment(st.dynamics_row[k], s.b.size());
      bl = s.b;
      if (k == 0) bl.noalias() += s.A * qp.x0;
      out->u.segment(st.dynamics_row[k], s.b.size()) = bl;
    }
  }
}

std::string CheckSize(int k, const char* field, Eigen::Index rows, Eigen::Index cols,
                      Eigen::Index want_rows, Eigen::Index want_cols) {
  if (rows == want_rows && cols == want_cols) return {};
  return Say("stage ", k, ": ", field, " is ", rows, "×", cols, ", expected ", want_rows,
             "×", want_cols);
}

std::string CheckBounds(int k, const char* name, const Eigen::VectorXd& lo,
                        const Eigen::VectorXd& hi, Eigen::Index size) {
  if (lo.size() == 0 && hi.size() == 0) return {};
  if (lo.size() != size || hi.size() != size) {
    return Say("stage ", k, ": ", name, " bounds have sizes ", lo.size(), " and ",
               hi.size(), ", expected ", size, " each (or both empty)");
  }
  for (Eigen::Index i = 0; i < size; ++i) {
    if (std::isnan(lo(i)) || std::isnan(hi(i))) {
      return Say("stage ", k, ": ", name, " bound ", i, " is NaN");
    }
    if (lo(i) > hi(i)) {
      return Say("stage ", k, ": ", name, " bound ", i, " has min ", lo(i), " > max ",
                 hi(i));
    }
  }
  return {};
}

}  // namespace

std::string QpStageStructure::Validate(int n, int m) const {
  const auto stages = static_cast<size_t>(num_stages());
  for (const auto* v : {&x_offset, &nx, &u_offset, &bound_row, &num_bound_rows,
                        &general_row, &num_general_rows}) {
    if (v->size() != stages) return Say("per-stage lists differ in length");
  }
  if (stages < 2) return "fewer than two stages";
  if (dynamics_row.size() + 1 != stages)
    return "dynamics rows: expected one per stage but the last";
  if (nx[0] != 0) return "stage 0 has state variables (x_0 is eliminated)";
  int var = 0;
  int row = 0;
  for (size_t k = 0; k < stages; ++k) {
    if (x_offset[k] != var || nx[k] < 0)
      return Say("stage ", k, ": x block out of order");
    var += nx[k];
    if (u_offset[k] != var || nu[k] < 0)
      return Say("stage ", k, ": u block out of order");
    var += nu[k];
    if (bound_row[k] != row || num_bound_rows[k] < 0) {
      return Say("stage ", k, ": bound rows out of order");
    }
    row += num_bound_rows[k];
    if (general_row[k] != row || num_general_rows[k] < 0) {
      return Say("stage ", k, ": general rows out of order");
    }
    row += num_general_rows[k];
    if (k + 1 < stages) {
      if (dynamics_row[k] != row) return Say("stage ", k, ": dynamics rows out of order");
      row += nx[k + 1];
    }
  }
  if (var != n) return Say("the blocks cover ", var, " variables, the QP has ", n);
  if (row != m) return Say("the blocks cover ", row, " rows, the QP has ", m);
  return {};
}

void StageQp::Validate() const {
  const auto fail = [](const std::string& why) {
    if (!why.empty()) throw std::invalid_argument("StageQp: " + why);
  };
  if (stages.size() < 2) fail("needs at least two stages (N ≥ 1)");
  const int last = horizon();
  if (x0.size() != stages[0].nx()) {
    fail(Say("x0 has size ", x0.size(), ", expected n_x,0 = ", stages[0].nx()));
  }
  if (!x0.allFinite()) fail("x0 has a NaN or infinite entry");
  if (!std::isfinite(c)) fail("c is NaN or infinite");
  for (int k = 0; k <= last; ++k) {
    const StageQpStage& s = stages[k];
    const int nx = s.nx();
    const int nu = s.nu();
    const int ng = s.ng();
    fail(CheckSize(k, "Q", s.Q.rows(), s.Q.cols(), nx, nx));
    fail(CheckSize(k, "R", s.R.rows(), s.R.cols(), nu, nu));
    fail(CheckSize(k, "S", s.S.rows(), s.S.cols(), nu, nx));
    fail(CheckSize(k, "q", s.q.size(), 1, nx, 1));
    fail(CheckSize(k, "r", s.r.size(), 1, nu, 1));
    if (k == last && nu != 0)
      fail(Say("stage ", k, ": the last stage has inputs (n_u = ", nu, ")"));
    const int next = k < last ? stages[k + 1].nx() : 0;
    fail(CheckSize(k, "A", s.A.rows(), s.A.cols(), next, k < last ? nx : s.A.cols()));
    fail(CheckSize(k, "B", s.B.rows(), s.B.cols(), next, k < last ? nu : s.B.cols()));
    fail(CheckSize(k, "b", s.b.size(), 1, next, 1));
    fail(CheckSize(k, "C", s.C.rows(), s.C.cols(), ng, ng > 0 ? nx : s.C.cols()));
    fail(CheckSize(k, "D", s.D.rows(), s.D.cols(), ng, ng > 0 ? nu : s.D.cols()));
    fail(CheckSize(k, "g_max", s.g_max.size(), 1, ng, 1));
    fail(CheckBounds(k, "x", s.x_min, s.x_max, nx));
    fail(CheckBounds(k, "u", s.u_min, s.u_max, nu));
    fail(CheckBounds(k, "g", s.g_min, s.g_max, ng));
    for (const auto* mat : {&s.Q, &s.S, &s.R, &s.A, &s.B, &s.C, &s.D}) {
      if (!mat->allFinite())
        fail(Say("stage ", k, ": a matrix has a NaN or infinite entry"));
    }
    if (!s.q.allFinite() || !s.r.allFinite() || !s.b.allFinite()) {
      fail(Say("stage ", k, ": q, r or b has a NaN or infinite entry"));
    }
    const auto asymmetric = [](const Eigen::MatrixXd& M) {
      return M.size() > 0 && (M - M.transpose()).cwiseAbs().maxCoeff() >
                                 1e-10 * std::max(1.0, M.cwiseAbs().maxCoeff());
    };
    if (asymmetric(s.Q) || asymmetric(s.R))
      fail(Say("stage ", k, ": Q or R is not symmetric"));
  }
}

QpProblem StageQp::ToQpProblem() const {
  Validate();
  int n = 0;
  int m = 0;
  auto st = std::make_shared<QpStageStructure>(MakeStructure(*this, &n, &m));
  QpProblem qp;
  qp.name = "stage_qp";
  qp.P = BuildCsc(n, n, [&](auto put, auto end) { WalkP(*this, *st, put, end); });
  qp.A = BuildCsc(m, n, [&](auto put, auto end) { WalkA(*this, *st, put, end); });
  qp.q.setZero(n);
  qp.l.setZero(m);
  qp.u.setZero(m);
  WriteVectors(*this, *st, &qp);
  qp.stages = std::move(st);
  return qp;
}

bool StageQp::WriteValues(QpProblem* qp) const {
  if (!qp->stages || qp->P.is_dense() || qp->A.is_dense()) {
    throw std::invalid_argument(
        "StageQp::WriteValues: the QP was not built by ToQpProblem");
  }
  const QpStageStructure& st = *qp->stages;
  if (static_cast<int>(stages.size()) != st.num_stages() || x0.size() != stages[0].nx()) {
    throw std::invalid_argument(
        "StageQp::WriteValues: the number of stages or x0 differs");
  }
  for (int k = 0; k < st.num_stages(); ++k) {
    const StageQpStage& s = stages[k];
    const int want_bounds =
        (HasStateBoundRows(s, k) ? s.nx() : 0) + (HasInputBoundRows(s) ? s.nu() : 0);
    if ((k > 0 && s.nx() != st.nx[k]) || s.nu() != st.nu[k] ||
        s.ng() != st.num_general_rows[k] || want_bounds != st.num_bound_rows[k] ||
        s.C.rows() != s.ng() || s.D.rows() != s.ng() || s.g_max.size() != s.ng() ||
        s.Q.rows() != s.nx() || s.S.rows() != s.nu() || s.S.cols() != s.nx() ||
        s.q.size() != s.nx() || s.r.size() != s.nu() ||
        (k + 1 < st.num_stages() &&
         (s.A.rows() != st.nx[k + 1] || s.B.rows() != st.nx[k + 1] ||
          s.b.size() != st.nx[k + 1] || s.A.cols() != s.nx() || s.B.cols() != s.nu()))) {
      throw std::invalid_argument(Say("StageQp::WriteValues: stage ", k,
                                      " has other sizes than the QP was built with"));
    }
  }
  // Values only: the patterns stay those ToQpProblem built (QpMatrix has no mutable
  // accessor; MPC builders rewrite their QPs the same way, mpc_layout.h).
  auto& P = const_cast<SparseMatrixd&>(qp->P.sparse());
  auto& A = const_cast<SparseMatrixd&>(qp->A.sparse());
  bool changed = RewriteCsc(&P, [&](auto put, auto end) { WalkP(*this, st, put, end); });
  changed |= RewriteCsc(&A, [&](auto put, auto end) { WalkA(*this, st, put, end); });
  WriteVectors(*this, st, qp);
  return changed;
}

void StageQp::SplitSolution(const QpProblem& qp, const Eigen::VectorXd& z,
                            std::vector<Eigen::VectorXd>* x,
                            std::vector<Eigen::VectorXd>* u) const {
  if (!qp.stages || z.size() != qp.n()) {
    throw std::invalid_argument(Say("StageQp::SplitSolution: z has size ", z.size(),
                                    ", expected ", qp.n(), " (a QP from ToQpProblem)"));
  }
  const QpStageStructure& st = *qp.stages;
  const int stages_n = st.num_stages();
  x->resize(stages_n);
  u->resize(stages_n - 1);
  (*x)[0] = x0;
  for (int k = 1; k < stages_n; ++k) (*x)[k] = z.segment(st.x_offset[k], st.nx[k]);
  for (int k = 0; k + 1 < stages_n; ++k) (*u)[k] = z.segment(st.u_offset[k], st.nu[k]);
}

}  // namespace ampc
