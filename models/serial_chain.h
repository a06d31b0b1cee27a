#pragma once

/// @file
/// Lagrangian dynamics of a planar serial chain of uniform rods on a rolling base, in
/// the plant's coordinates q = (x, θ₀, θ₁, …, θ_{n−1}) (relative joint angles), templated
/// on the scalar type.
///
/// Derivation. With absolute angles φ_j = θ₀ + … + θ_j and the axle at (x, R), the point
/// of link j at distance d from its joint sits at
/// (x + Σ_{k<j} l_k sin φ_k + d sin φ_j, R + Σ_{k<j} l_k cos φ_k + d cos φ_j). Summing
/// the rods' kinetic energy (centre of mass at l_j/2, inertia m_j l_j²/12), the payload
/// m_p at the tip of the last link and the base ½ M_e ẋ² (M_e = M + J_w/R²) gives, in
/// the coordinates p = (x, φ),
/// @f[ \tilde M = \begin{bmatrix} M_e + m & a_k\cos\varphi_k \\ a_j\cos\varphi_j &
///     b_{jk}\cos(\varphi_j-\varphi_k) \end{bmatrix},\qquad
///     V = g \sum_j a_j \cos\varphi_j, @f]
/// with D_j = Σ_{i>j} m_i + m_p the mass beyond joint j, a_j = m_j l_j/2 + D_j l_j,
/// b_jj = m_j l_j²/3 + D_j l_j², b_jk = l_{min(j,k)} a_{max(j,k)}. The Lagrange equations
/// in p are exact and closed-form:
/// @f[ \tilde h_x = -\sum_j a_j \sin\varphi_j\,\dot\varphi_j^2,\quad
///     \tilde h_{\varphi_j} = \sum_k b_{jk}\sin(\varphi_j-\varphi_k)\dot\varphi_k^2
///     - g a_j \sin\varphi_j. @f]
/// Since p = S q with the constant S = diag(1, L), L lower-triangular ones, the
/// equations in q are M = Sᵀ M̃ S and h = Sᵀ h̃ (no extra terms for a constant map).
/// Cost O(n²), n sin/cos pairs, no allocation (fixed maximum sizes).

#include <cmath>

#include <Eigen/Dense>

#include "ampc/models/plant_parameters.h"

namespace ampc {

/// Most generalized coordinates of a chain: x and PlantParameters::kMaxLinks angles.
inline constexpr int kMaxChainCoordinates = PlantParameters::kMaxLinks + 1;

/// A vector of at most kMaxChainCoordinates entries, on the stack.
template <typename T>
using ChainVector = Eigen::Matrix<T, Eigen::Dynamic, 1, 0, kMaxChainCoordinates, 1>;

/// A square matrix of at most kMaxChainCoordinates rows, on the stack.
template <typename T>
using ChainMatrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, 0,
                                  kMaxChainCoordinates, kMaxChainCoordinates>;

/// The configuration-independent constants of the chain's Lagrangian (see the file
/// comment): the first moments a_j and the inertia couplings b_jk, in SI units.
struct ChainConstants {
  int n = 0;               ///< Number of links.
  double base_mass = 0.0;  ///< M_e + Σ m_i + m_p, kg: the (x, x) entry of M.
  double gravity = 0.0;    ///< g, m/s².
  double a[PlantParameters::kMaxLinks] = {};  ///< a_j, kg·m.
  double b[PlantParameters::kMaxLinks][PlantParameters::kMaxLinks] =
      {};  ///< b_jk, kg·m².
};

/// Computes the chain constants of `p` (payload included). Does not validate `p`.
inline ChainConstants MakeChainConstants(const PlantParameters& p) {
  ChainConstants c;
  c.n = p.num_links();
  c.gravity = p.gravity;
  double distal = p.payload;  // D_j, accumulated from the tip.
  double total = p.payload;
  for (int j = c.n - 1; j >= 0; --j) {
    const double m = p.link_masses[j];
    const double l = p.link_lengths[j];
    c.a[j] = m * l / 2.0 + distal * l;
    c.b[j][j] = m * l * l / 3.0 + distal * l * l;
    distal += m;
    total += m;
  }
  for (int j = 0; j < c.n; ++j) {
    for (int k = j + 1; k < c.n; ++k) {
      c.b[j][k] = c.b[k][j] = p.link_lengths[j] * c.a[k];
    }
  }
  c.base_mass = p.effective_base_mass() + total;
  return c;
}

/// The mass matrix M(q) (size (1+n)², symmetric positive definite) and the bias
/// h(q, q̇) = Coriolis, centrifugal and gravity terms (size 1+n) of
/// @f[ M(q)\ddot q + h(q,\dot q) = Q. @f]
/// @param c the chain's constants (ComputeChainConstants).
/// @param q (x, θ₀, …, θ_{n−1}), m and rad; @param qd its rate.
/// @param M receives M(q); @param h receives h(q, q̇).
template <typename T>
void ComputeChainDynamics(const ChainConstants& c, const ChainVector<T>& q,
                          const ChainVector<T>& qd, ChainMatrix<T>* M,
                          ChainVector<T>* h) {
  using std::cos;
  using std::sin;
  const int n = c.n;
  const int nq = n + 1;
  T phid[PlantParameters::kMaxLinks];
  T s[PlantParameters::kMaxLinks];
  T co[PlantParameters::kMaxLinks];
  T acc = T(0.0);
  T accd = T(0.0);
  for (int j = 0; j < n; ++j) {
    acc = acc + q(1 + j);
    accd = accd + qd(1 + j);
    phid[j] = accd;
    s[j] = sin(acc);
    co[j] = cos(acc);
  }
  // M̃ and h̃ in p = (x, φ).
  ChainMatrix<T> Mt(nq, nq);
  ChainVector<T> ht(nq);
  Mt(0, 0) = T(c.base_mass);
  ht(0) = T(0.0);
  for (int j = 0; j < n; ++j) {
    Mt(0, 1 + j) = Mt(1 + j, 0) = c.a[j] * co[j];
    ht(0) = ht(0) - c.a[j] * s[j] * phid[j] * phid[j];
    Mt(1 + j, 1 + j) = T(c.b[j][j]);
    ht(1 + j) = -c.gravity * c.a[j] * s[j];
  }
  for (int j = 0; j < n; ++j) {
    for (int k = j + 1; k < n; ++k) {
      // cos(φ_j − φ_k) and sin(φ_j − φ_k) from the sines and cosines already taken.
      const T cjk = co[j] * co[k] + s[j] * s[k];
      const T sjk = s[j] * co[k] - co[j] * s[k];
      Mt(1 + j, 1 + k) = Mt(1 + k, 1 + j) = c.b[j][k] * cjk;
      ht(1 + j) = ht(1 + j) + c.b[j][k] * sjk * phid[k] * phid[k];
      ht(1 + k) = ht(1 + k) - c.b[j][k] * sjk * phid[j] * phid[j];
    }
  }
  // M = Sᵀ M̃ S, h = Sᵀ h̃: S's column 1+k sums the columns 1+k…n of M̃ (suffix sums),
  // Sᵀ does the same on rows.
  for (int r = 0; r < nq; ++r) {
    for (int k = nq - 2; k >= 1; --k) Mt(r, k) = Mt(r, k) + Mt(r, k + 1);
  }
  for (int col = 0; col < nq; ++col) {
    for (int k = nq - 2; k >= 1; --k) Mt(k, col) = Mt(k, col) + Mt(k + 1, col);
  }
  for (int k = nq - 2; k >= 1; --k) ht(k) = ht(k) + ht(k + 1);
  *M = Mt;
  *h = ht;
}

/// Mechanical energy of the chain, @f[ E = \tfrac12 \dot q^T M(q) \dot q +
/// g \sum_j a_j \cos\varphi_j @f] (potential zero at the axle height), J.
template <typename T>
T ChainEnergy(const ChainConstants& c, const ChainVector<T>& q,
              const ChainVector<T>& qd) {
  using std::cos;
  ChainMatrix<T> M;
  ChainVector<T> h;
  ComputeChainDynamics<T>(c, q, qd, &M, &h);
  T kinetic = T(0.5) * qd.dot(M * qd);
  T potential = T(0.0);
  T phi = T(0.0);
  for (int j = 0; j < c.n; ++j) {
    phi = phi + q(1 + j);
    potential = potential + c.gravity * c.a[j] * cos(phi);
  }
  return kinetic + potential;
}

/// Solves M y = b for a symmetric positive definite M by an LDLᵀ factorization without
/// square roots (so it works for any scalar type, AutoDiff included).
template <typename T>
ChainVector<T> SolveSymmetricPositiveDefinite(ChainMatrix<T> M, ChainVector<T> b) {
  const int n = static_cast<int>(M.rows());
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < j; ++k) {
      // M(j,k) holds L(j,k), M(k,k) holds D(k).
      T v = M(j, k);
      for (int i = 0; i < k; ++i) v = v - M(j, i) * M(k, i) * M(i, i);
      M(j, k) = v / M(k, k);
    }
    T d = M(j, j);
    for (int i = 0; i < j; ++i) d = d - M(j, i) * M(j, i) * M(i, i);
    M(j, j) = d;
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < j; ++i) b(j) = b(j) - M(j, i) * b(i);
  }
  for (int j = 0; j < n; ++j) b(j) = b(j) / M(j, j);
  for (int j = n - 1; j >= 0; --j) {
    for (int i = j + 1; i < n; ++i) b(j) = b(j) - M(i, j) * b(i);
  }
  return b;
}

}  // namespace ampc
