// SolveDare timings: the paper's 4-state pendulum (badly scaled weights, paper Table 3)
// and a 20-state random system.

#include <random>

#include <benchmark/benchmark.h>

#include "ampc/core/design/riccati.h"
#include "ampc/core/systems/discretize.h"

namespace {

ampc::StateSpace Pendulum() {
  const double me = 19.0, m = 2.8, l = 0.24431, g = 9.81;
  Eigen::Matrix2d mass, stiff;
  mass << me + m, m * l, m * l, m * l * l;
  stiff << 0, 0, 0, m * g * l;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(4, 4), b = Eigen::MatrixXd::Zero(4, 1),
                  c = Eigen::MatrixXd::Zero(2, 4);
  a.topRightCorner(2, 2).setIdentity();
  a.bottomLeftCorner(2, 2) = mass.inverse() * stiff;
  b.bottomRows(2) = mass.inverse() * Eigen::Vector2d(1, 0);
  c.leftCols(2).setIdentity();
  return ampc::DiscretizeZoh(ampc::MakeStateSpace(a, b, c), 0.01);
}

void BM_SolveDarePendulum(benchmark::State& state) {
  const ampc::StateSpace p = Pendulum();
  const Eigen::MatrixXd Q = 0.01 * Eigen::MatrixXd::Identity(4, 4);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 1e-5);
  for (auto _ : state) {
    benchmark::DoNotOptimize(ampc::SolveDare(p.A, p.B, Q, R));
  }
}
BENCHMARK(BM_SolveDarePendulum);

void BM_SolveDareRandom20(benchmark::State& state) {
  std::mt19937 gen(1);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd A(20, 20), B(20, 4);
  for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = n(gen) / 4.0;
  for (Eigen::Index i = 0; i < B.size(); ++i) B.data()[i] = n(gen);
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(20, 20);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(4, 4);
  for (auto _ : state) {
    benchmark::DoNotOptimize(ampc::SolveDare(A, B, Q, R));
  }
}
BENCHMARK(BM_SolveDareRandom20);

}  // namespace
