"""The synthetic LPV two-mass spring–damper of tests/support/two_mass.h, for the Python
tests and benchmarks: first mass m1 = ρ (kg), second 0.5 kg, spring 20 N/m, damper
0.5 N·s/m; inputs [u, d] on the first mass, output the second mass's position."""

import numpy as np

import ampc


def two_mass(m1):
    """The continuous state-space model at first mass m1 (kg)."""
    m2, k, c = 0.5, 20.0, 0.5
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2, 0], A[2, 1], A[2, 2] = -2.0 * k / m1, k / m1, -c / m1
    A[3, 0], A[3, 1], A[3, 3] = k / m2, -k / m2, -c / m2
    B = np.zeros((4, 2))
    B[2, 0] = B[2, 1] = 1.0 / m1
    C = np.zeros((1, 4))
    C[0, 1] = 1.0
    return ampc.StateSpace(A, B, C)


def two_mass_lpv(grid=(0.2, 0.3, 0.4)):
    """The LPV model over ρ = m1 on `grid` (kg)."""
    return ampc.LpvModel("rho", [ampc.LpvPoint(r, two_mass(r)) for r in grid])
