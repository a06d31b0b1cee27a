#include "ampc/models/serial_chain.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace ampc {
namespace {

using ChainVec = ChainVector<double>;
using Mat = ChainMatrix<double>;

// An independent reference: the Lagrangian from the point kinematics of docs/plant.md,
// written out without the a/b constants. Each rod is integrated by Gauss–Legendre
// quadrature of its mass distribution (exact for the quadratic integrand).
struct Reference {
  PlantParameters p;

  double Kinetic(const ChainVec& q, const ChainVec& qd) const {
    const int n = p.num_links();
    double t = 0.5 * p.effective_base_mass() * qd(0) * qd(0);
    double phi = 0.0, phid = 0.0, jvx = qd(0), jvz = 0.0;  // Joint velocity.
    const double gl[2] = {0.5 - 0.5 / std::sqrt(3.0), 0.5 + 0.5 / std::sqrt(3.0)};
    for (int i = 0; i < n; ++i) {
      phi += q(1 + i);
      phid += qd(1 + i);
      const double l = p.link_lengths[i];
      for (double s : gl) {  // Two-point rule on d = s·l, weights ½ each.
        const double vx = jvx + s * l * std::cos(phi) * phid;
        const double vz = jvz - s * l * std::sin(phi) * phid;
        t += 0.5 * (0.5 * p.link_masses[i]) * (vx * vx + vz * vz);
      }
      jvx += l * std::cos(phi) * phid;
      jvz -= l * std::sin(phi) * phid;
    }
    return t + 0.5 * p.payload * (jvx * jvx + jvz * jvz);
  }

  double Potential(const ChainVec& q) const {
    double v = 0.0, phi = 0.0, z = p.wheel_radius;
    for (int i = 0; i < p.num_links(); ++i) {
      phi += q(1 + i);
      v += p.link_masses[i] * p.gravity * (z + 0.5 * p.link_lengths[i] * std::cos(phi));
      z += p.link_lengths[i] * std::cos(phi);
    }
    return v + p.payload * p.gravity * z;
  }

  // M_ij by polarization of the quadratic form T(q, ·).
  Mat Mass(const ChainVec& q) const {
    const int nq = p.num_coordinates();
    Mat m(nq, nq);
    for (int i = 0; i < nq; ++i) {
      for (int j = 0; j < nq; ++j) {
        ChainVec ei = ChainVec::Zero(nq), ej = ChainVec::Zero(nq);
        ei(i) = 1.0;
        ej(j) = 1.0;
        m(i, j) = Kinetic(q, ei + ej) - Kinetic(q, ei) - Kinetic(q, ej);
      }
    }
    return m;
  }

  // h_i = Σ_jk ∂M_ij/∂q_k q̇_k q̇_j − ½ q̇ᵀ ∂M/∂q_i q̇ + ∂V/∂q_i, derivatives by central
  // differences.
  ChainVec Bias(const ChainVec& q, const ChainVec& qd) const {
    const int nq = p.num_coordinates();
    const double e = 1e-6;
    ChainVec h = ChainVec::Zero(nq);
    for (int k = 0; k < nq; ++k) {
      ChainVec qp = q, qm = q;
      qp(k) += e;
      qm(k) -= e;
      const Mat dM = (Mass(qp) - Mass(qm)) / (2 * e);
      h += dM * qd * qd(k);
      h(k) += -0.5 * qd.dot(dM * qd) + (Potential(qp) - Potential(qm)) / (2 * e);
    }
    return h;
  }
};

class SerialChainTest : public ::testing::TestWithParam<double> {};

TEST_P(SerialChainTest, MassMatrixAndBiasMatchTheLagrangian) {
  Reference ref;
  ref.p.payload = GetParam();
  const ChainConstants c = MakeChainConstants(ref.p);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ang(-1.5, 1.5), rate(-3.0, 3.0);
  for (int trial = 0; trial < 5; ++trial) {
    ChainVec q(5), qd(5);
    for (int i = 0; i < 5; ++i) {
      q(i) = ang(rng);
      qd(i) = rate(rng);
    }
    Mat M;
    ChainVec h;
    ComputeChainDynamics<double>(c, q, qd, &M, &h);
    EXPECT_LT((M - ref.Mass(q)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff(),
              0.0);
    EXPECT_LT((h - ref.Bias(q, qd)).cwiseAbs().maxCoeff(), 1e-6) << h.transpose();
    // Energy: ½ q̇ᵀ M q̇ + V − (the constant of V at the axle height).
    const double v0 =
        ref.Potential(q) - (2.8 + ref.p.payload) * ref.p.gravity * ref.p.wheel_radius;
    EXPECT_NEAR(ChainEnergy<double>(c, q, qd), ref.Kinetic(q, qd) + v0, 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(Payloads, SerialChainTest, ::testing::Values(0.0, 0.2));

TEST(SerialChainSolveTest, SolvesSymmetricPositiveDefiniteSystems) {
  // Manufactured: pick y, compute b = M y, solve back.
  Mat A = Mat::Random(6, 6);
  const Mat M = A * A.transpose() + Mat::Identity(6, 6);
  const ChainVec y = ChainVec::Random(6);
  const ChainVec b = M * y;
  EXPECT_LT((SolveSymmetricPositiveDefinite<double>(M, b) - y).cwiseAbs().maxCoeff(),
            1e-12);
}

}  // namespace
}  // namespace ampc
