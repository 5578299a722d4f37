"""The barrier (central-path) fit of the overbounds: accurate Newton steps, the same fit for the
same data whatever the order of summation (issue 16).

Provenance of every number:

* the Newton step: the exact solution of ``A^T A d = -g`` for a matrix ``A`` of known
  singular values (``cond(A) = 1e10``, so ``cond(A^T A) = 1e20``: singular in double
  precision), computed in 60-digit arithmetic with mpmath.  The error is measured in the
  Hessian norm ``||A d||``; the first-order term of the QR least-squares bound is
  ``eps cond(A)`` (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed.,
  Sec. 20.2), asserted with a factor 100 (2.2e-4; measured 1.2e-7).  The normal equations
  (the old Cholesky step) give an error of 1.0 here: ``A^T A`` is not positive definite in
  floating point.
* the fit: the same data with the points in another order (a permutation changes every
  reduction's rounding, as another BLAS kernel does) must give the same fit, to the
  sensitivity of a well-posed barrier minimizer, ``~ eps cond(R) = eps 1e8 ~ 1e-8`` per unit
  of relative data change; 1e-7 is asserted.  The old step moved this fit by 9e-6, and the
  default run's order-15 ``W_z`` by 2-7 %.
"""

from __future__ import annotations

import mpmath
import numpy as np

from inferctl.validate import logcheb
from inferctl.validate.logcheb import FitProblem, central_fit, minimax_ratio, ratio_squared

TS = 1e-3


def test_newton_step_matches_60_digit_solution_at_cond_1e10():
    rng = np.random.default_rng(0)
    m, n = 60, 8
    U = np.linalg.qr(rng.standard_normal((m, n)))[0]
    V = np.linalg.qr(rng.standard_normal((n, n)))[0]
    cond = 1e10
    A = (U * np.geomspace(1.0, 1.0 / cond, n)) @ V.T
    grad = A.T @ np.ones(m) + 0.1 * rng.standard_normal(n)  # a barrier gradient plus c
    got = logcheb._newton_step(A, grad)
    mpmath.mp.dps = 60
    Am = mpmath.matrix(A.tolist())
    want = -mpmath.lu_solve(Am.T * Am, mpmath.matrix(grad.tolist()))
    want = np.array([float(v) for v in want])
    # error in the Hessian norm ||A d||, the norm of Newton's convergence theory
    err = np.linalg.norm(A @ (got - want)) / np.linalg.norm(A @ want)
    assert err < 100 * np.finfo(float).eps * cond  # 2.2e-4; the Cholesky step: 1.0
    assert grad @ got < 0  # a descent direction


def _resonant_bound(step_hz: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """A bound like the default run's gamma_z: four light resonances, two notches, scatter."""
    def pair(f_hz: float, r: float) -> list[complex]:
        p = r * np.exp(1j * 2 * np.pi * f_hz * TS)
        return [p, np.conj(p)]
    poles = pair(10, 0.995) + pair(35, 0.99) + pair(182, 0.995) + pair(300, 0.98)
    zeros = pair(25, 0.99) + pair(120, 0.995) + [0.3, -0.5, 0.7, 0.1]
    w = 2 * np.pi * np.arange(1.0, 500.0, step_hz)
    z = np.exp(1j * w * TS)
    g = np.abs(np.polyval(np.real(np.poly(zeros)), z) / np.polyval(np.real(np.poly(poles)), z))
    g = g * np.exp(np.random.default_rng(1).uniform(0.0, 1.5, w.size))
    return w, g


def test_central_fit_does_not_depend_on_the_order_of_the_points():
    w, g = _resonant_bound()
    n = 12
    g2 = np.maximum((g / g.max()) ** 2, 1e-8)
    dense = np.cos(np.linspace(0.0, np.pi, 600))
    p = FitProblem(np.cos(w * TS), g2, dense)
    cap = 1.5 * minimax_ratio(p, n).t_opt
    perm = np.random.default_rng(2).permutation(w.size)
    ya = central_fit(p, n, cap)
    yb = central_fit(FitProblem(p.x[perm], g2[perm], dense[::-1].copy()), n, cap)
    assert ya is not None and yb is not None
    ra, rb = np.sqrt(ratio_squared(p, ya, n)), np.sqrt(ratio_squared(p, yb, n))
    assert float(np.max(np.abs(ra / rb - 1.0))) < 1e-7
    # majorize-minimize does not increase the weighted mean log-ratio from pass to pass, so
    # the converged fit (40 passes) is not worse than the default three
    y40 = central_fit(p, n, cap, max_passes=40)
    assert y40 is not None
    geo3 = float(np.exp(np.mean(np.log(ra))))
    assert float(np.exp(np.mean(np.log(np.sqrt(ratio_squared(p, y40, n)))))) <= geo3 * (1 + 1e-9)

