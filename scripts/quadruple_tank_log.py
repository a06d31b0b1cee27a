#!/usr/bin/python3
"""Writes a log of the quadruple-tank process for `ampc identify --plant quadruple_tank`.

The nonlinear tank equations of Johansson (2000), "The quadruple-tank process: a
multivariable laboratory process with an adjustable zero", IEEE Trans. Control Syst.
Technol. 8(3) (Tables 1 and 2, the same equations and values as the plant table's
quadruple_tank row, written here independently in numpy), start at the equilibrium of the
chosen setting and are driven by a random binary signal of +-AMPLITUDE V on each pump (a
new sign every HOLD seconds), integrated by RK4 (0.1 s steps) with the voltage held over
each sample. The log has the columns t, v1, v2, h1, h2 (levels with Gaussian noise of
NOISE cm) and gamma1 (constant). It also prints the linearization's poles -1/T_i,
T_i = (A_i/a_i) sqrt(2 h_i/g), at the equilibrium.

Usage: scripts/quadruple_tank_log.py [--phase minimum|nonminimum] [--duration S]
       [--ts S] [--amplitude V] [--hold S] [--noise CM] [--seed N] --out FILE
"""

import argparse

import numpy as np

A = np.array([28.0, 32.0, 28.0, 32.0])  # cm^2
a = np.array([0.071, 0.057, 0.071, 0.057])  # cm^2
G = 981.0  # cm/s^2
SETTINGS = {  # k1, k2 (cm^3/(V s)), gamma1, gamma2, v (V): Table 2, P- and P+
    "minimum": (3.33, 3.35, 0.70, 0.60, 3.00),
    "nonminimum": (3.14, 3.29, 0.43, 0.34, 3.15),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phase", choices=SETTINGS, default="minimum")
    ap.add_argument("--duration", type=float, default=6000.0)
    ap.add_argument("--ts", type=float, default=1.0)
    ap.add_argument("--amplitude", type=float, default=0.15)
    ap.add_argument("--hold", type=float, default=15.0)
    ap.add_argument("--noise", type=float, default=0.01)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    k1, k2, g1, g2, v0 = SETTINGS[args.phase]

    def f(h, v):
        q = a * np.sqrt(2 * G * np.maximum(h, 0.0))
        return np.array([(q[2] - q[0] + g1 * k1 * v[0]) / A[0],
                         (q[3] - q[1] + g2 * k2 * v[1]) / A[1],
                         ((1 - g2) * k2 * v[1] - q[2]) / A[2],
                         ((1 - g1) * k1 * v[0] - q[3]) / A[3]])

    inflow = np.array([g1 * k1 * v0 + (1 - g2) * k2 * v0, g2 * k2 * v0 + (1 - g1) * k1 * v0,
                       (1 - g2) * k2 * v0, (1 - g1) * k1 * v0])
    h0 = (inflow / a) ** 2 / (2 * G)
    T = A / a * np.sqrt(2 * h0 / G)
    rng = np.random.default_rng(args.seed)
    n = int(round(args.duration / args.ts))
    hold = max(1, int(round(args.hold / args.ts)))
    steps = max(1, int(np.ceil(args.ts / 0.1)))
    dt = args.ts / steps
    h, v = h0.copy(), np.full(2, v0)
    with open(args.out, "w") as out:
        out.write("t,v1,v2,h1,h2,gamma1\n")
        for k in range(n):
            if k % hold == 0:
                v = v0 + args.amplitude * rng.choice([-1.0, 1.0], size=2)
            y = h[:2] + args.noise * rng.standard_normal(2)
            out.write(f"{k * args.ts:g},{v[0]:.9g},{v[1]:.9g},{y[0]:.9g},{y[1]:.9g},{g1:g}\n")
            for _ in range(steps):
                s1 = f(h, v)
                s2 = f(h + dt / 2 * s1, v)
                s3 = f(h + dt / 2 * s2, v)
                s4 = f(h + dt * s3, v)
                h = h + dt / 6 * (s1 + 2 * s2 + 2 * s3 + s4)
    print("equilibrium h =", np.round(h0, 3), "cm; T =", np.round(T, 1), "s")
    print("linearization poles -1/T =", np.round(-1 / T, 5), "1/s")


if __name__ == "__main__":
    main()
