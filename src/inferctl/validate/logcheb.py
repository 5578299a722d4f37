r"""Log-Chebyshev fit of a squared magnitude ``R / Q`` over a bound (thesis Sec. 6.3, 8.2).

The problem of :mod:`inferctl.validate.overbound` at one order ``n``: with ``R, Q`` polynomials of
degree ``n`` in ``x = cos(omega ts)`` (Chebyshev basis ``T_k(x) = cos(k omega ts)``, so
``|W(e^{j omega ts})|^2 = R / Q`` for a ``W`` of order ``n``)

.. math::

    t^*(n) = \min\ t \quad\text{s.t.}\quad g_i^2 Q_i \le R_i \le t\, g_i^2 Q_i,\quad
    R \ge r_{\min},\ Q \ge q_{\min} \text{ on a dense grid},\quad \bar Q = 1,

a quasi-convex problem: for fixed ``t`` the constraints are linear (an LP feasibility problem),
and feasibility is monotone in ``t``, so bisection on ``log t`` finds the unique optimal value
(:func:`minimax_ratio`).  The optimal *point* need not be unique (the LP returns a vertex that
rounding may move), so the fit used downstream is the unique minimizer of a strictly convex
function on the slightly relaxed set ``t = (1 + delta) t^*`` (:func:`central_fit`): the point of
the barrier (central) path of the linearized mean log-ratio, a smooth function of the data.

The parametrizations nest: degree ``n`` polynomials are degree ``n + 1`` ones with a zero top
coefficient, the dense grid and the normalization do not depend on ``n``, so a feasible point of
order ``n`` is one of order ``n + 1`` and ``t^*(n + 1) <= t^*(n)`` (the bisection of order
``n + 1`` starts from the bracket ``[1, t^*(n)]``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.polynomial import chebyshev as cheb
from numpy.typing import NDArray

from inferctl.errors import ConvergenceError

__all__ = ["FitProblem", "OrderFit", "central_fit", "minimax_ratio", "ratio_squared"]

FArray = NDArray[np.float64]

#: HiGHS primal feasibility tolerance (rows are scaled to unit norm, values O(1)).
LP_FEAS_TOL = 1e-9

#: Suggested ``FitProblem.slack_margin`` (default 0): the smallest relative slack that counts
#: as feasible in the bisection (:func:`_feasible`).  At
#: orders 10-15 of the default ``W_z`` fit the largest slack ``sigma(t)`` is of order 1e-9 to
#: 1e-8 over a wide range of ``t`` (the extra orders improve the fit along nearly degenerate
#: directions), and its sign is rounding: the verdicts, and with them ``t^*`` and the fit,
#: flipped between two BLAS kernels on the same records.  With a margin of a thousand LP
#: tolerances the verdict is decided where ``sigma(t)`` crosses the margin, away from the
#: degenerate edge; ``t^*`` becomes the smallest cap with a relative slack of 1e-6 everywhere
#: (measured on those data: 1e-7 and 1e-6 both made the two kernels' fits agree to 1e-7 with
#: the warp 0.5 of :mod:`inferctl.validate.overbound`; 1e-6 is the value the opt-in seed sweep
#: docs/sweeps/seeds_ksub.toml ran with; docs/overbound.md).
SLACK_MARGIN = 1e-6


@dataclass(frozen=True)
class FitProblem:
    """Data of the fit: points ``x_i = cos(omega_i ts)`` and squared bounds ``g_i^2`` (normalized).

    Attributes
    ----------
    x : ndarray
        ``cos(omega_i ts)`` at the constrained points (one per distinct frequency).
    g2 : ndarray
        ``gamma_i^2`` there, normalized to a maximum of 1 and floored (``> 0``).
    x_dense : ndarray
        ``cos`` of a dense grid on ``[0, pi]`` where ``R >= r_min`` and ``Q >= q_min``.
    r_min, q_min : float
        Positivity floors (relative to the mean of ``Q``, which is 1).
    cover_margin : float
        Relative margin of the cover constraint: ``R_i >= (1 + cover_margin) g_i^2 Q_i``.
    slack_margin : float
        A cap counts as feasible in the bisection when the largest smallest relative slack
        exceeds this (0: when it is positive; see :data:`SLACK_MARGIN`).
    """

    x: FArray
    g2: FArray
    x_dense: FArray
    r_min: float = 1e-12
    q_min: float = 1e-8
    cover_margin: float = 1e-6
    slack_margin: float = 0.0

    def rows(self, n: int, t: float) -> tuple[FArray, FArray, FArray]:
        """Inequalities ``G y <= h`` in ``y = [r_0..r_n, q_1..q_n]`` (``q_0 = 1``), rows unit-norm.

        Parameters
        ----------
        n : int
            Order (degree of ``R`` and ``Q``).
        t : float
            Cap of ``R_i / (g_i^2 Q_i)``.

        Returns
        -------
        (ndarray, ndarray, ndarray)
            ``G``, ``h`` and a natural size of each row's slack (``g_i^2`` for the cover and
            cap rows, ``min g^2`` for ``R``, 1 for ``Q``, over the row norm), which makes the
            slacks relative.
        """
        V = np.asarray(cheb.chebvander(self.x, n), dtype=float)
        Vg = np.asarray(cheb.chebvander(self.x_dense, n), dtype=float)
        g2 = self.g2[:, None]
        c = 1.0 + self.cover_margin
        zero = np.zeros_like(Vg)
        # full rows in [r; q] (q_0 included), then q_0 = 1 moved to the right-hand side
        full = np.vstack([
            np.hstack([-V, c * g2 * V]),  # (1 + m) g^2 Q - R <= 0   (cover)
            np.hstack([V, -t * g2 * V]),  # R - t g^2 Q <= 0         (cap)
            np.hstack([-Vg, zero]),  # -R <= -r_min
            np.hstack([zero, -Vg]),  # -Q <= -q_min
        ])
        rhs = np.concatenate([np.zeros(2 * self.x.size), -self.r_min * np.ones(self.x_dense.size),
                              -self.q_min * np.ones(self.x_dense.size)])
        G = np.delete(full, n + 1, axis=1)
        h = rhs - full[:, n + 1]
        s = np.linalg.norm(full, axis=1)
        size = np.concatenate([self.g2, self.g2, np.full(self.x_dense.size, float(np.min(self.g2))),
                               np.ones(self.x_dense.size)])
        return G / s[:, None], h / s, size / s


def split(y: FArray, n: int) -> tuple[FArray, FArray]:
    """Chebyshev coefficients ``(r, q)`` from ``y = [r_0..r_n, q_1..q_n]`` (``q_0 = 1``)."""
    return y[: n + 1].copy(), np.concatenate([[1.0], y[n + 1:]])


def embed(y: FArray, n: int) -> FArray:
    """Return the order-``n`` point ``y`` as an order-``n + 1`` point (zero top coefficients)."""
    r, q = split(y, n)
    return np.concatenate([r, [0.0], q[1:], [0.0]])


def ratio_squared(p: FitProblem, y: FArray, n: int) -> FArray:
    """``R_i / (g_i^2 Q_i)`` at the constrained points (``inf`` where ``Q_i <= 0``)."""
    r, q = split(y, n)
    R, Q = cheb.chebval(p.x, r), cheb.chebval(p.x, q)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(np.where(Q > 0, R / (p.g2 * Q), np.inf), dtype=float)


def _max_slack(p: FitProblem, n: int, t: float) -> tuple[float, FArray | None]:
    """Largest smallest relative slack ``sigma`` at cap ``t`` (an always-feasible LP) and its point.

    ``max sigma`` s.t. ``(h - G y) / size >= sigma``, ``sigma <= 1``, with the rows of
    :meth:`FitProblem.rows` divided by their natural size, so the LP's absolute tolerance acts
    on relative slacks.  The cap is strictly feasible iff ``sigma > 0``.  Unlike a pure
    feasibility LP, this one is never infeasible (HiGHS takes minutes to prove infeasibility of
    the nearly degenerate high-order problems, and seconds for this one).
    """
    G, h, size = p.rows(n, t)
    m = G.shape[1]
    res = scipy.optimize.linprog(np.concatenate([np.zeros(m), [-1.0]]),
                                 A_ub=np.hstack([G / size[:, None], np.ones((G.shape[0], 1))]),
                                 b_ub=h / size, bounds=[(None, None)] * m + [(None, 1.0)],
                                 method="highs",
                                 options={"primal_feasibility_tolerance": LP_FEAS_TOL})
    if res.status != 0:
        return -np.inf, None
    return float(res.x[-1]), np.asarray(res.x[:m])


def _feasible(p: FitProblem, n: int, t: float) -> FArray | None:
    """Return a point feasible at cap ``t`` (``sigma > slack_margin``; None otherwise).

    The sign of ``sigma`` is exact up to the LP tolerance on the relative slacks
    (:data:`LP_FEAS_TOL`), so ``t^*`` is found to the bisection width plus that tolerance; the
    fit itself (:func:`central_fit`) lives on a relaxed cap with a true interior and its cover
    is certified afterwards in floating point.
    """
    sigma, y = _max_slack(p, n, t)
    return y if sigma > p.slack_margin else None


@dataclass(frozen=True)
class OrderFit:
    """Optimal log-Chebyshev value of one order.

    Attributes
    ----------
    order : int
        ``n``.
    t_opt : float
        ``t^*(n)``: upper end of the final bisection bracket (a feasible cap), so the optimum
        lies in ``[t_opt / (1 + rtol), t_opt]``.
    y_vertex : ndarray
        The LP point found at ``t_opt`` (a vertex; not used downstream).
    n_lp : int
        LPs solved.
    """

    order: int
    t_opt: float
    y_vertex: FArray
    n_lp: int


def minimax_ratio(p: FitProblem, n: int, *, t_hi: float | None = None, y_hi: FArray | None = None,
                  rtol: float = 2e-3, max_iter: int = 60) -> OrderFit:
    """Bisection on ``log t`` for ``t^*(n)`` (the quasi-convex log-Chebyshev problem).

    The verdicts are only as good as the LP's slack is above its tolerance.  On the default
    ``W_z`` data the slack near ``t^*`` is about ``1e-8`` from order 10 on (``Q`` at its floor
    at the resonances): the value is then an upper bound that a change of the data at the
    1e-7 level moves by up to 3 % (docs/overbound.md, "Conditioning of the high orders").

    Parameters
    ----------
    p : FitProblem
        Data.
    n : int
        Order.
    t_hi, y_hi : float and ndarray, optional
        A feasible cap and its point of order ``n`` (the order below, embedded): the warm
        start that makes ``t^*(n) <= t^*(n - 1)``.  Default: found by doubling from 10.
    rtol : float
        Relative width of the final bracket in ``t``.
    max_iter : int
        Bound on the LPs.

    Returns
    -------
    OrderFit

    Raises
    ------
    ConvergenceError
        No feasible cap within ``max_iter`` LPs.
    """
    n_lp = 0
    if t_hi is None or y_hi is None:
        t_hi, y_hi = 10.0, None
        while y_hi is None:
            y_hi = _feasible(p, n, t_hi)
            n_lp += 1
            if y_hi is None:
                if n_lp >= max_iter:
                    raise ConvergenceError(f"overbound of order {n}: no feasible cap up to {t_hi:.3g}")
                t_hi *= 10.0
    # a feasible point's own largest ratio is a feasible cap too (Dinkelbach-type tightening)
    t_hi = float(min(t_hi, max(1.0, float(np.max(ratio_squared(p, y_hi, n))))))
    t_lo = 1.0 + p.cover_margin
    while t_hi > t_lo * (1.0 + rtol) and n_lp < max_iter:
        t_mid = float(np.sqrt(t_lo * t_hi))
        y = _feasible(p, n, t_mid)
        n_lp += 1
        if y is None:
            t_lo = t_mid
        else:
            y_hi = y
            t_hi = float(min(t_mid, max(t_lo, float(np.max(ratio_squared(p, y, n))))))
    return OrderFit(n, t_hi, y_hi, n_lp)


def _newton_step(A: FArray, grad: FArray) -> FArray:
    """Newton step ``-(A^T A)^{-1} grad`` from a QR factorization of ``A`` (never ``A^T A``).

    ``A`` is the barrier's scaled row matrix ``sqrt(w_k) G_k / s_k``.  Its columns are scaled
    to unit norm and ``A D = Q R`` (Householder, LAPACK ``geqrf``), so the step is
    ``-D R^{-1} R^{-T} D grad``: the error of the triangular solves grows with
    ``cond(R) = sqrt(cond(A^T A))``.  Forming the normal equations squares it: at order 15 the
    barrier Hessian of the ``W_z`` fit has a Jacobi-scaled condition number of ``1e16`` (a
    nearly cancelling pole-zero pair of ``R / Q`` is an almost flat direction), its Cholesky
    step was rounding noise, Newton stopped far from the minimizer, and the fit moved by 2-7 %
    between OpenBLAS kernels and thread counts (issue 16).  With QR the error is ``eps 1e8``.
    """
    d = 1.0 / np.maximum(np.linalg.norm(A, axis=0), np.finfo(float).tiny)
    R = scipy.linalg.qr(A * d[None, :], mode="r", check_finite=False)[0][: A.shape[1]]
    z = scipy.linalg.solve_triangular(R, d * grad, trans="T", check_finite=False)
    z = scipy.linalg.solve_triangular(R, z, check_finite=False)
    return np.asarray(-d * z, dtype=float)


def _newton_barrier(G: FArray, h: FArray, c: FArray, y: FArray, w: FArray | None = None, *,
                    max_iter: int = 80, tol: float = 1e-9) -> FArray:
    """Minimize ``c^T y - sum_k w_k log(h_k - G_k y)`` from a strictly feasible ``y`` (damped Newton).

    Strictly convex when ``G`` has full column rank (the dense positivity rows give it) and
    ``w > 0``, so the minimizer is unique; every step keeps the slacks positive
    (fraction-to-boundary 0.99) and satisfies the Armijo condition; at most ``max_iter`` steps,
    each with at most 30 halvings; it stops when half the squared Newton decrement (the
    predicted decrease) is below ``tol`` or below the rounding of ``phi``.
    """
    wt = np.ones(G.shape[0]) if w is None else w

    def phi(v: FArray) -> float:
        s = h - G @ v
        return float(c @ v - wt @ np.log(s)) if np.all(s > 0) else np.inf

    f = phi(y)
    for _ in range(max_iter):
        s = h - G @ y
        Gs = G / s[:, None]
        grad = c + wt @ Gs
        step = _newton_step(np.sqrt(wt)[:, None] * Gs, grad)  # Hessian Gs^T diag(w) Gs
        dec2 = float(-grad @ step)  # Newton decrement squared
        # affine-invariant stop (Newton decrement), floored at the rounding of phi itself
        if dec2 / 2 <= max(tol, 1e-13 * abs(f)):
            break
        Gd = G @ step
        neg = Gd > 0
        a = min(1.0, 0.99 * float(np.min(s[neg] / Gd[neg]))) if np.any(neg) else 1.0
        f_new = f
        for _ in range(30):
            f_new = phi(y + a * step)
            if f_new <= f - 0.25 * a * dec2:
                break
            a *= 0.5
        else:
            break  # no decrease at machine precision: converged
        y, f = y + a * step, f_new
    return y


def _strict_start(G: FArray, h: FArray, scale: FArray) -> FArray | None:
    """Return a strictly feasible point of ``G y <= h`` (phase I by the barrier method).

    Maximizes the smallest relative slack ``sigma`` (``h - G y >= sigma scale``, ``sigma <= 1``)
    from the LP's (HiGHS) point of the same problem, which may violate rows by the LP
    tolerance: the barrier iterates stay strictly feasible for the augmented problem, and it
    stops as soon as ``sigma > 0`` with every slack positive in floating point.  ``scale``
    makes the slacks comparable (e.g. ``g_i^2`` for the cover and cap rows).
    """
    m = G.shape[1]
    Gs, hs = G / scale[:, None], h / scale
    res = scipy.optimize.linprog(np.concatenate([np.zeros(m), [-1.0]]),
                                 A_ub=np.hstack([Gs, np.ones((G.shape[0], 1))]), b_ub=hs,
                                 bounds=[(None, None)] * m + [(None, 1.0)], method="highs",
                                 options={"primal_feasibility_tolerance": LP_FEAS_TOL})
    if res.status != 0 or res.x[-1] <= 0.0:
        return None
    y = np.asarray(res.x[:m])
    if np.all(h - G @ y > 0):
        return y
    # augmented rows in (y, sigma): G y + sigma scale <= h, sigma <= 1
    Ga = np.vstack([np.hstack([Gs, np.ones((G.shape[0], 1))]), np.eye(1, m + 1, m)])
    ha = np.concatenate([hs, [1.0]])
    v = np.concatenate([y, [float(np.min(hs - Gs @ y)) - 1e-3]])
    for tb in np.geomspace(1.0, 1e12, 13):
        v = _newton_barrier(Ga, ha, -tb * np.eye(1, m + 1, m)[0], v)
        if v[-1] > 0 and np.all(h - G @ v[:m] > 0):
            return np.asarray(v[:m])
    return None


def central_fit(p: FitProblem, n: int, t_cap: float, *, max_passes: int = 3,
                pass_tol: float = 1e-5, mu_final: float = 1e-4,
                weights: FArray | None = None) -> FArray | None:
    """Return the fit of order ``n`` on ``{cover, R/(g^2 Q) <= t_cap, positivity}``.

    First the analytic centre of the polytope (strictly convex barrier, unique).  Then a
    majorize-minimize (MM) iteration on the weighted mean log-ratio
    ``L(y) = sum_i w_i (log R_i - log Q_i) / sum_i w_i``: each pass minimizes the convex
    majorizer of ``L`` at the current point (``log R_i`` linearized, which bounds the concave
    term from above; ``-log Q_i`` kept) plus ``mu`` times the barrier, ``mu`` decreased
    geometrically from 1 to ``mu_final`` in every pass (a point of the central path).  ``L`` does not
    increase from pass to pass (up to the barrier term); the iteration stops when a pass
    lowers it by less than ``pass_tol`` (a relative change of the geometric-mean ratio
    ``exp(L / 2)`` of ``pass_tol / 2``) or after ``max_passes``.

    The default is three passes, not convergence.  Converged (40 passes), the order-15 ``W_z``
    of the default records has a median ``|W| / gamma`` of 1.25 instead of 1.69, but the fit
    then follows every notch of ``gamma``: over five seeds the truth left ``W_z`` between two
    lines at the 134 Hz mode (2.8x, seed 2011) and ``W_u`` at 431 Hz, and K9_RP's worst case
    moved to 27 Hz in two seeds (J_WC(K9_RP) 6.21-6.86, max/min 1.106, against 1.005), issue 16.
    A smaller mean ratio is not a better model set; what it costs the robust design and the
    coverage between the lines is what counts (docs/overbound.md).

    Parameters
    ----------
    p : FitProblem
        Data.
    n : int
        Order.
    t_cap : float
        Cap, e.g. ``(1 + delta) t^*(n)`` (must leave an interior).
    max_passes : int
        Bound on the MM passes.
    pass_tol : float
        Stop when a pass lowers ``L`` (natural log of the squared ratio) by less than this.
    mu_final : float
        Final barrier weight relative to the linear objective (per constraint row the duality
        gap of the central point is ``mu_final`` of the mean linearized log-ratio).
    weights : ndarray, optional
        Positive weights of the points in the mean log-ratio (default: equal).

    Returns
    -------
    ndarray or None
        ``y`` (see :meth:`FitProblem.rows`), or None when the set has no interior.
    """
    G, h, size = p.rows(n, t_cap)
    y0 = _strict_start(G, h, size)
    if y0 is None:
        return None
    y = _newton_barrier(G, h, np.zeros(G.shape[1]), y0)
    V = np.asarray(cheb.chebvander(p.x, n), dtype=float)
    n_pts, m_rows = p.x.size, G.shape[0]
    wp = np.ones(n_pts) if weights is None else np.asarray(weights, dtype=float) / np.mean(weights)
    # -log Q_i at the points as weighted log rows: Q_i = V_i0 + V_i[1:] q_rest > 0
    Gq = np.hstack([np.zeros((n_pts, n + 1)), -V[:, 1:]])
    G2, h2 = np.vstack([G, Gq]), np.concatenate([h, V[:, 0]])

    def mean_log_ratio(v: FArray) -> float:
        r, q = split(v, n)
        return float(np.mean(wp * (np.log(V @ r) - np.log(V @ q))))

    loss = mean_log_ratio(y)
    for k in range(int(max_passes)):
        r, _q = split(y, n)
        Rc = V @ r
        # convex majorizer of mean(w (log R - log Q)): log R linearized (concave), -log Q kept
        c = np.concatenate([(wp[:, None] * V / Rc[:, None]).mean(axis=0), np.zeros(n)])
        for mu in np.geomspace(1.0, mu_final, 5):
            tb = m_rows / mu
            w = np.concatenate([np.ones(m_rows), wp * (tb / n_pts)])
            y = _newton_barrier(G2, h2, tb * c, y, w)
        loss_new = mean_log_ratio(y)
        if k > 0 and loss - loss_new < pass_tol:
            break
        loss = loss_new
    return y

