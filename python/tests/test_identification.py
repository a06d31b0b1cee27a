"""LPV identification from arrays: a simulated second-order system at two ρ values is
found again (poles and fit), and bad arrays are ValueErrors."""

import numpy as np
import pytest

import ampc


def true_poles(rho):
    return np.array([0.9 + 0.2 * rho, 0.6])


def simulate(rho_values, n=400, seed=7):
    rng = np.random.default_rng(seed)
    t, u, y, rho = [], [], [], []
    k0 = 0
    for r in rho_values:
        p = true_poles(r)
        a1, a2 = -(p[0] + p[1]), p[0] * p[1]
        uu = rng.choice([-1.0, 1.0], size=n)
        yy = np.zeros(n)
        for k in range(2, n):
            yy[k] = -a1 * yy[k - 1] - a2 * yy[k - 2] + 0.5 * uu[k - 1] + 0.2 * uu[k - 2]
        t.append(0.01 * (k0 + np.arange(n)))
        u.append(uu)
        y.append(yy + 1e-4 * rng.standard_normal(n))
        rho.append(np.full(n, r))
        k0 += n
    return (np.concatenate(t), np.concatenate(u)[:, None], np.concatenate(y)[:, None],
            np.concatenate(rho))


def test_identifies_the_poles_at_each_rho():
    t, u, y, rho = simulate([0.2, 0.4])
    result = ampc.identify_lpv(t, u, y, rho, order=2, input_names=["u"], output_names=["y"])
    model = result["model"]
    assert model.grid == pytest.approx([0.2, 0.4])
    for r in (0.2, 0.4):
        poles = np.sort(np.linalg.eigvals(model.at(r).A).real)
        np.testing.assert_allclose(poles, np.sort(true_poles(r)), atol=5e-3)
    for point in result["points"]:
        assert point["identified"] and point["fit"]["y"]["fit_percent"] > 99.0
    assert "ampc-lpv-model" in result["file"].to_yaml()


def test_bad_arrays_are_value_errors():
    t, u, y, rho = simulate([0.2], n=100)
    with pytest.raises(ValueError, match="y"):
        ampc.identify_lpv(t, u, y[:-1], rho)
    t2 = t.copy()
    t2[5] = t2[4]
    with pytest.raises(ValueError, match="increasing"):
        ampc.identify_lpv(t2, u, y, rho)
    with pytest.raises(ValueError, match="segment"):
        ampc.identify_lpv(t[:20], u[:20], y[:20], rho[:20])
