"""The joint consistent set of several data sets (``validate.intersection``, issue 16).

References: closed forms of the farthest point of two intersecting discs, the Bonferroni radius
``sqrt(ln(n / (1 - p)))`` of a complex Gaussian component (``|e|^2 / sigma^2`` is exponential:
``P(|e| <= f sigma) = 1 - exp(-f^2)``, so ``f(p) = sqrt(-ln(1 - p))``), and a Monte Carlo of the
union bound.
"""

from __future__ import annotations

import numpy as np
import pytest

from helpers.discs import disc_result as _result
from helpers.discs import gaussian_radius_factor as _f
from inferctl.validate.intersection import joint_consistent


def test_two_discs_closed_form_and_unshared_lines():
    p = 0.99
    s = _f(1 - (1 - p) / 2) / _f(p)          # Bonferroni radius ratio for n = 2
    a = _result("a", [1.0, 2.0], [0.0, 0.3], [1.0, 0.5])
    b = _result("b", [1.0, 3.0], [1.5, 0.0], [1.0, 0.2])
    j = joint_consistent({"a": a, "b": b}, p)
    assert j.freqs_hz.tolist() == [1.0, 2.0, 3.0]
    assert j.n_sets.tolist() == [2, 1, 1]
    # line 1 Hz: discs |x| <= s and |x - 1.5| <= s intersect (1.5 < 2 s); the farthest point of
    # the intersection from the origin is a corner on the first circle: |x| = s
    assert j.gamma[0] == pytest.approx(s, rel=1e-9)
    # lines of one data set: its own consistent gamma (n = 1, no rescaling): |c| + rho
    assert j.gamma[1] == pytest.approx(0.8, rel=1e-12)
    assert j.gamma[2] == pytest.approx(0.2, rel=1e-12)
    assert np.all(j.kappa == 1.0)
    # a contained disc: the farthest point of the small disc decides (0.2 + 0.1 s < s)
    c = _result("c", [1.0], [0.2], [0.1])
    j2 = joint_consistent({"a": _result("a", [1.0], [0.0], [1.0]), "c": c}, p)
    assert j2.gamma[0] == pytest.approx(0.2 + 0.1 * s, rel=1e-12)


def test_contradicting_sets_are_inflated_jointly():
    p = 0.99
    s = _f(1 - (1 - p) / 2) / _f(p)
    j = joint_consistent({"a": _result("a", [5.0], [0.0], [1.0]),
                          "b": _result("b", [5.0], [3.0], [1.0])}, p)
    # the radii s grow by kappa until the discs touch at 1.5: kappa s = 1.5
    assert j.kappa[0] * s == pytest.approx(1.5, rel=1e-9)
    assert j.gamma[0] == pytest.approx(1.5, rel=1e-6)


def test_monte_carlo_union_bound():
    """Three data sets of one complex component: the joint set holds Delta_0 with prob >= p."""
    rng = np.random.default_rng(16)
    p, n_trials, n_sets = 0.9, 4000, 3
    delta0 = 0.4 + 0.3j
    sigma = np.array([0.05, 0.2, 0.5])          # data sets of very different quality
    noise = (rng.standard_normal((n_trials, n_sets)) + 1j * rng.standard_normal((n_trials, n_sets))) \
        * sigma / np.sqrt(2)
    f = _f(p)
    res = {f"d{i}": _result(f"d{i}", np.arange(n_trials, dtype=float) + 1.0,
                            delta0 + noise[:, i], np.full(n_trials, f * sigma[i]))
           for i in range(n_sets)}
    j = joint_consistent(res, p)
    covered = j.gamma >= abs(delta0) - 1e-12
    # Bonferroni: P(truth in all n discs at level 1 - (1-p)/n) >= p; 4 sigma of the MC estimate
    assert covered.mean() >= p - 4 * np.sqrt(p * (1 - p) / n_trials)
    # tighter than the maximum over the data sets (the old envelope) on average
    env = np.max(np.stack([r.consistent for r in res.values()]), axis=0)
    assert np.median(j.gamma / env) < 0.8
