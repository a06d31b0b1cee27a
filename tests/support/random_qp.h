#pragma once

// Seeded random convex QPs with a known optimum, built as manufactured solutions: pick
// x* and multipliers y* that satisfy complementary slackness with bounds placed around
// A x*, then set q = −P x* − Aᵀ y*. The KKT conditions hold at (x*, y*) by
// construction, and for a convex QP they are sufficient, so f(x*) is the optimal value
// (x* itself need not be unique when P is singular). Test helper, header only.

#include <algorithm>
#include <random>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "ampc/solvers/qp/qp_problem.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

// Status names in GoogleTest failure messages.
inline void PrintTo(QpStatus status, std::ostream* os) { *os << to_string(status); }

}  // namespace ampc

namespace ampc::testing {

struct RandomQpOptions {
  int n = 12;             // Variables.
  int active_upper = 3;   // Inequality rows active at u (y > 0).
  int active_lower = 3;   // Inequality rows active at l (y < 0).
  int inactive = 4;       // Inequality rows with slack on both sides (y = 0).
  int one_sided = 2;      // Inactive rows with one infinite side.
  int weakly_active = 1;  // Rows at a bound with y = 0 (degenerate).
  int equalities = 2;     // Rows with l = u (y of either sign).
  int duplicated = 1;     // Copies of active rows (multiplier split between them).
  int bounds = 4;         // Identity rows (variable bounds), half of them active.
  int rank_deficit = 2;   // n − rank(P): P singular positive semidefinite if > 0.
  double density = 0.5;   // Fraction of nonzeros in the random factors and rows.
  bool dense = true;      // Storage of P and A.
  unsigned seed = 1;
};

struct ManufacturedQp {
  QpProblem problem;
  Eigen::VectorXd x_star;  // n, an optimal point.
  Eigen::VectorXd y_star;  // m, optimal multipliers (seam's sign).
  double objective = 0.0;  // The optimal value f(x*), r included.
};

namespace internal_random_qp {

inline Eigen::MatrixXd SparseRandom(int rows, int cols, double density,
                                    std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      if (unit(*rng) < density) m(i, j) = normal(*rng);
    }
    // No empty row: a row of A must constrain something.
    if (m.row(i).isZero(0.0) && cols > 0) {
      m(i, std::uniform_int_distribution<int>(0, cols - 1)(*rng)) = 1.0 + unit(*rng);
    }
  }
  return m;
}

inline QpMatrix Store(const Eigen::MatrixXd& m, bool dense) {
  if (dense) return QpMatrix(m);
  SparseMatrixd s = m.sparseView(0.0, 0.0);
  return QpMatrix(s);
}

}  // namespace internal_random_qp

inline ManufacturedQp MakeRandomQp(const RandomQpOptions& o) {
  using internal_random_qp::SparseRandom;
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> mult(0.5, 2.0);
  std::uniform_real_distribution<double> slack(0.5, 3.0);
  const int n = o.n;

  // P = M Mᵀ with M n × k, so rank(P) = k (almost surely) and P ⪰ 0.
  const int k = std::max(0, n - o.rank_deficit);
  Eigen::MatrixXd M = SparseRandom(n, k, o.density, &rng);
  Eigen::MatrixXd P = M * M.transpose();
  P = 0.5 * (P + P.transpose());

  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) x(i) = normal(rng);

  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> l, u, y;
  const double inf = std::numeric_limits<double>::infinity();
  const auto add = [&](const Eigen::RowVectorXd& a, double lo, double hi, double yi) {
    rows.push_back(a);
    l.push_back(lo);
    u.push_back(hi);
    y.push_back(yi);
  };
  const auto row = [&] {
    return Eigen::RowVectorXd(SparseRandom(1, n, o.density, &rng));
  };
  std::vector<int> active_rows;
  for (int i = 0; i < o.active_upper; ++i) {
    const Eigen::RowVectorXd a = row();
    const double ax = a.dot(x);
    active_rows.push_back(static_cast<int>(rows.size()));
    add(a, i % 2 == 0 ? -inf : ax - slack(rng), ax, mult(rng));
  }
  for (int i = 0; i < o.active_lower; ++i) {
    const Eigen::RowVectorXd a = row();
    const double ax = a.dot(x);
    active_rows.push_back(static_cast<int>(rows.size()));
    add(a, ax, i % 2 == 0 ? kQpInfinity : ax + slack(rng), -mult(rng));
  }
  for (int i = 0; i < o.inactive; ++i) {
    const Eigen::RowVectorXd a = row();
    const double ax = a.dot(x);
    add(a, ax - slack(rng), ax + slack(rng), 0.0);
  }
  for (int i = 0; i < o.one_sided; ++i) {
    const Eigen::RowVectorXd a = row();
    const double ax = a.dot(x);
    if (i % 2 == 0) {
      add(a, -kQpInfinity, ax + slack(rng), 0.0);
    } else {
      add(a, ax - slack(rng), inf, 0.0);
    }
  }
  for (int i = 0; i < o.weakly_active; ++i) {
    const Eigen::RowVectorXd a = row();
    const double ax = a.dot(x);
    add(a, i % 2 == 0 ? ax : ax - slack(rng), i % 2 == 0 ? ax + slack(rng) : ax, 0.0);
  }
  for (int i = 0; i < o.equalities; ++i) {
    const Eigen::RowVectorXd a = row();
    const double ax = a.dot(x);
    add(a, ax, ax, (i % 2 == 0 ? 1.0 : -1.0) * mult(rng));
  }
  for (int i = 0; i < o.duplicated && !active_rows.empty(); ++i) {
    const int src = active_rows[static_cast<size_t>(i) % active_rows.size()];
    // The copy takes half of the original's multiplier: Aᵀy is unchanged.
    y[static_cast<size_t>(src)] *= 0.5;
    add(rows[static_cast<size_t>(src)], l[static_cast<size_t>(src)],
        u[static_cast<size_t>(src)], y[static_cast<size_t>(src)]);
  }
  for (int i = 0; i < std::min(o.bounds, n); ++i) {
    Eigen::RowVectorXd e = Eigen::RowVectorXd::Zero(n);
    e(i) = 1.0;
    if (i % 4 == 0) {
      add(e, x(i) - slack(rng), x(i), mult(rng));  // Active upper bound.
    } else if (i % 4 == 1) {
      add(e, x(i), x(i) + slack(rng), -mult(rng));  // Active lower bound.
    } else {
      add(e, x(i) - slack(rng), x(i) + slack(rng), 0.0);
    }
  }

  const int m = static_cast<int>(rows.size());
  Eigen::MatrixXd A(m, n);
  for (int i = 0; i < m; ++i) A.row(i) = rows[static_cast<size_t>(i)];
  ManufacturedQp out;
  out.x_star = x;
  out.y_star = Eigen::Map<const Eigen::VectorXd>(y.data(), m);
  QpProblem& p = out.problem;
  p.name = "random";
  p.P = internal_random_qp::Store(P, o.dense);
  p.A = internal_random_qp::Store(A, o.dense);
  p.q = -P * x - A.transpose() * out.y_star;
  p.r = normal(rng);
  p.l = Eigen::Map<const Eigen::VectorXd>(l.data(), m);
  p.u = Eigen::Map<const Eigen::VectorXd>(u.data(), m);
  out.objective = p.Objective(x);
  return out;
}

// A convex QP with no feasible point: 1ᵀx ≥ 1 and 1ᵀx ≤ −1 among random rows.
inline QpProblem MakeInfeasibleQp(unsigned seed, bool dense) {
  RandomQpOptions o;
  o.seed = seed;
  o.dense = dense;
  o.duplicated = 0;
  ManufacturedQp base = MakeRandomQp(o);
  QpProblem p = base.problem;
  const int n = p.n();
  const int m = p.m();
  Eigen::MatrixXd A(m + 2, n);
  A.topRows(m) = p.A.ToDense();
  A.row(m).setOnes();
  A.row(m + 1).setOnes();
  Eigen::VectorXd l(m + 2), u(m + 2);
  l << p.l, 1.0, -kQpInfinity;
  u << p.u, kQpInfinity, -1.0;
  p.A = internal_random_qp::Store(A, dense);
  p.l = l;
  p.u = u;
  return p;
}

// A convex QP unbounded below: P is singular along the last coordinate e, which no
// row of A involves, and qᵀe < 0.
inline QpProblem MakeUnboundedQp(unsigned seed, bool dense) {
  RandomQpOptions o;
  o.seed = seed;
  o.dense = dense;
  o.rank_deficit = 0;
  o.bounds = 0;
  ManufacturedQp base = MakeRandomQp(o);
  QpProblem p = base.problem;
  const int n = p.n();
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n + 1, n + 1);
  P.topLeftCorner(n, n) = p.P.ToDense();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(p.m(), n + 1);
  A.leftCols(n) = p.A.ToDense();
  Eigen::VectorXd q(n + 1);
  q << p.q, -1.0;
  p.P = internal_random_qp::Store(P, dense);
  p.A = internal_random_qp::Store(A, dense);
  p.q = q;
  return p;
}

}  // namespace ampc::testing
