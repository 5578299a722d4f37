r"""Consistent perturbation sets for full MIMO blocks (thesis Sec. 6.2, eq. 6.28-6.51; issue 20 item 5).

A MIMO validation data set is the closed loop ``T = r_u -> [z; y; u]`` (``(q + p + m) x m``, one
column per orthogonal experiment direction) with the full covariance of ``vec T`` (row-major,
:class:`~inferctl.experiment.mimo_frf.MimoClosedLoopFRF`).  By eq. (6.45) for matrices
(:mod:`inferctl.validate.mimo_youla`) the rows of one block are affine in its perturbation::

    Delta_z:  C = T_z - Nz De          = Delta_z De + V_z                 (q x m)
    Delta_u:  C = [T_y; T_u] - [Ny; D] De = [Dk; -Nk] Delta_u De + V_u    ((p + m) x m)

i.e. ``vec C = Phi vec Delta + vec V`` with ``Phi = A kron De^T`` (row-major ``vec(A X B) =
(A kron B^T) vec X``), ``A = I_q`` or ``[Dk; -Nk]``.  ``Phi`` has full column rank ``k`` (``q m``
or ``p m``) off DC; the noise-free closed-loop combination ``K y + u = r_u`` is also ``Delta``-free
(``[K, I] [Dk; -Nk] = 0``), so ``range(Phi) = range(Cov)`` and the estimate
``vec Delta_hat = Phi^+ vec C`` is the best linear unbiased one, with covariance
``S = Phi^+ Cov Phi^{+H}`` (``k x k``).

**Disturbance model** (replaces the per-component discs of eq. 6.29-6.32, which for full blocks
no longer decouple): the ellipsoid ``(d - d_hat)^H S^{-1} (d - d_hat) <= r^2`` with the full
covariance.  For circular complex normal noise ``2 e^H S^{-1} e`` is chi-square with ``2 k``
degrees of freedom: ``quantile="chi2"`` takes ``r^2 = chi2_{2k}(p) / 2`` (covariance known; for
``k = 1`` the SISO radius ``sqrt(chi2_2(p)/2)``).  With ``S`` estimated from ``nu`` complex
samples, ``quantile="hotelling"``: ``(nu - k + 1) / (k nu) e^H S^{-1} e`` is ``F(2k, 2(nu - k + 1))``
(complex Hotelling ``T^2``), ``r^2 = k nu / (nu - k + 1) F_{2k, 2(nu-k+1)}(p)``.  Either way the
whole vector lies in the ellipsoid with probability ``p`` (simultaneous over its ``k`` entries).
One data set of an orthogonal design determines ``Delta`` exactly up to the noise, so the
data cannot invalidate the set (no inflation ``kappa``).

**Consistent bound** ``gamma(w) = max ||Delta||_2`` over the ellipsoid (the SISO "consistent"
bound, docs/validation.md; the exact disc geometry of :mod:`inferctl.validate.discs` does not
apply to matrices).  Computed as a generalized SSV with two full complex blocks:

* upper bound: the ellipsoid is contained in ``{Delta_hat + P Xi Q : ||vec Xi||_2 <= 1}`` with
  ``r^2 S <= t (S1 kron S2)`` (``S1 kron S2`` the nearest Kronecker product, Van Loan and
  Pitsianis 1993; ``t = lambda_max((S1 kron S2)^{-1} S)``; ``P = r sqrt(t) S1^{1/2}``,
  ``Q = (S2^{1/2})^T``).  The largest ``||Delta_hat + P Xi Q||_2`` is attained by a rank-one
  ``Xi`` (for unit ``x, y``: ``max_Xi |x^H (Delta_hat + P Xi Q) y| = |x^H Delta_hat y| +
  ||P^H x|| ||Q y||`` at ``Xi = P^H x (Q y)^H / (..)``, whose Frobenius and spectral norms agree),
  so it is the skewed mu (Def. 7.1) of ``M = [[Delta_hat, P], [Q, 0]]`` with the structure
  ``[Delta_P full (rows x cols of Delta), free; Xi full, fixed]``: two full blocks, for which the
  D-scaled bound (:func:`~inferctl.robust.skewed.skewed_mu`) is exact (Packard and Doyle 1993).
  It is computed in :func:`inferctl.robust.mimo_gamma.mimo_consistent_gamma` (the SSV lives in
  the robust layer); this module provides the containment (:meth:`MimoEllipsoid.
  kronecker_containment`).
  ``t = 1`` (no loss) when the covariance is a Kronecker product (equal noise in the
  experiments of an orthogonal design) and whenever ``Delta`` is a row or a column (``q = 1``).
* lower bound: an alternating ascent on the true ellipsoid (top singular pair ``(x, y)`` of
  ``Delta``; then the ellipsoid point maximizing ``|x^H Delta y|``, in closed form); every
  iterate is a consistent ``Delta``, so its norm is a certified lower bound.

``upper`` is the bound to overbound (it is never below the true maximum); the gap
``upper / lower - 1`` is reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from inferctl.errors import DataError, ShapeError
from inferctl.experiment.mimo_frf import MimoClosedLoopFRF
from inferctl.validate.mimo_youla import MimoYoulaGrid

__all__ = ["MimoBlockProblem", "MimoEllipsoid", "MimoValidationData", "column_scaling",
           "ellipsoid_radius",
           "mimo_block_problem", "mimo_ellipsoid", "mimo_validation_data"]

CArray = NDArray[np.complex128]
FArray = NDArray[np.float64]
Quantile = Literal["chi2", "hotelling"]


@dataclass(frozen=True, eq=False)
class MimoValidationData:
    """One MIMO validation data set: closed loop ``r_u -> [z; y; u]`` and the covariance of ``vec``.

    Attributes
    ----------
    name : str
        Data set name.
    omega_rad_s : ndarray, shape (F,)
        Lines in rad/s.
    column : ndarray, shape (F, q + p + m, m)
        ``T_hat``.
    covariance : ndarray, shape (F, (q + p + m) m, (q + p + m) m)
        Covariance of ``T_hat[k].reshape(-1)`` (row-major).
    noise_dof : int
        Complex samples behind the covariance estimate (0: treat it as known).
    """

    name: str
    omega_rad_s: FArray
    column: CArray
    covariance: CArray
    noise_dof: int = 0


def mimo_validation_data(frf: MimoClosedLoopFRF, name: str) -> MimoValidationData:
    """Build a validation data set from a MIMO closed-loop estimate (excitation ``r_u``).

    Parameters
    ----------
    frf : MimoClosedLoopFRF
        From :func:`~inferctl.experiment.mimo_frf.mimo_closed_loop_frf`.
    name : str
        Data set name.

    Returns
    -------
    MimoValidationData

    Raises
    ------
    DataError
        Without covariance, or NaN/inf.
    """
    cl = frf.closed_loop
    if cl.covariance is None:
        raise DataError(f"data set {name!r} has no covariance (needs >= 2 periods)")
    col, cov = np.asarray(cl.data), np.asarray(cl.covariance)
    if not (np.all(np.isfinite(col)) and np.all(np.isfinite(cov))):
        raise DataError(f"data set {name!r} has NaN/inf")
    return MimoValidationData(name, np.asarray(cl.omega_rad_s, float), col, cov, frf.noise_dof)


@dataclass(frozen=True, eq=False)
class MimoBlockProblem:
    """``vec C = Phi vec Delta + vec V`` of one block on one data set (module docstring).

    Attributes
    ----------
    block : {"u", "z"}
    dataset : str
    omega_rad_s : ndarray, shape (F,)
    shape : tuple of int
        ``(rows, cols)`` of ``Delta`` (``(q, m)`` or ``(p, m)``).
    c : ndarray, shape (F, n m)
        ``vec C``.
    phi : ndarray, shape (F, n m, k)
        ``Phi``.
    covariance : ndarray, shape (F, n m, n m)
        Covariance of ``vec V``.
    noise_dof : int
        As :class:`MimoValidationData`.
    """

    block: str
    dataset: str
    omega_rad_s: FArray
    shape: tuple[int, int]
    c: CArray
    phi: CArray
    covariance: CArray
    noise_dof: int


def mimo_block_problem(grid: MimoYoulaGrid, data: MimoValidationData,
                       block: Literal["u", "z"]) -> MimoBlockProblem:
    """Assemble the validation equation of ``Delta_u`` or ``Delta_z`` (eq. 6.46, 6.47 for matrices).

    Parameters
    ----------
    grid : MimoYoulaGrid
        The parametrization on the data set's grid.
    data : MimoValidationData
        The data set (physical coordinates, as the parametrization).
    block : {"u", "z"}
        Which perturbation.

    Returns
    -------
    MimoBlockProblem

    Raises
    ------
    ShapeError
        Unknown block, other grid or sizes.
    """
    if block not in ("u", "z"):
        raise ShapeError(f"block must be 'u' or 'z', got {block!r}")
    w = data.omega_rad_s
    if w.shape != grid.omega_rad_s.shape or not np.allclose(w, grid.omega_rad_s, rtol=1e-9, atol=0):
        raise ShapeError(f"data set {data.name!r} and the parametrization are on different grids")
    q, p, m = grid.sizes
    n = q + p + m
    if data.column.shape[1:] != (n, m):
        raise ShapeError(f"data set {data.name!r} has shape {data.column.shape[1:]}, the "
                         f"parametrization needs (q + p + m, m) = {(n, m)}")
    if block == "z":
        rows = np.arange(q)
        A = np.broadcast_to(np.eye(q, dtype=complex), (w.size, q, q))
        C = data.column[:, :q] - grid.Nz @ grid.De
        shape = (q, m)
    else:
        rows = np.arange(q, n)
        A = np.concatenate([grid.Dk, -grid.Nk], axis=1)
        C = data.column[:, q:] - np.concatenate([grid.Ny, grid.D], axis=1) @ grid.De
        shape = (p, m)
    idx = (rows[:, None] * m + np.arange(m)[None, :]).ravel()
    cov = data.covariance[:, idx][:, :, idx]
    De_T = np.swapaxes(grid.De, 1, 2)
    phi = np.einsum("fab,fcd->facbd", A, De_T).reshape(w.size, rows.size * m, shape[0] * m)
    return MimoBlockProblem(block, data.name, w, shape, C.reshape(w.size, -1), phi, cov,
                            int(data.noise_dof))


def ellipsoid_radius(probability: float, k: int, *, quantile: Quantile = "chi2",
                     dof: int = 0) -> float:
    """Radius ``r`` of the ``p``-ellipsoid ``e^H S^{-1} e <= r^2`` of a ``k``-dim complex estimate.

    Parameters
    ----------
    probability : float
        ``p`` in (0, 1).
    k : int
        Complex dimension.
    quantile : {"chi2", "hotelling"}
        Known covariance, or estimated from ``dof`` complex samples (module docstring).
    dof : int
        ``nu`` for ``"hotelling"`` (``>= k``).

    Returns
    -------
    float

    Raises
    ------
    DataError
        ``p`` outside (0, 1), unknown quantile, or ``dof < k`` for Hotelling.
    """
    p = float(probability)
    if not 0.0 < p < 1.0:
        raise DataError(f"probability must lie in (0, 1), got {probability!r}")
    if quantile == "chi2":
        return float(np.sqrt(stats.chi2.ppf(p, 2 * k) / 2.0))
    if quantile != "hotelling":
        raise DataError(f"quantile must be 'chi2' or 'hotelling', got {quantile!r}")
    nu = int(dof)
    if nu < k:
        raise DataError(f"Hotelling's quantile needs at least k = {k} complex samples behind the "
                        f"covariance, got {nu}; use quantile='chi2' or more periods")
    f = stats.f.ppf(p, 2 * k, 2 * (nu - k + 1))
    return float(np.sqrt(k * nu / (nu - k + 1) * f))


def _sqrtm_psd(S: CArray) -> CArray:
    lam, U = np.linalg.eigh(0.5 * (S + np.conj(np.swapaxes(S, 1, 2))))
    lam = np.maximum(lam, 0.0)
    return np.asarray((U * np.sqrt(lam)[:, None, :]) @ np.conj(np.swapaxes(U, 1, 2)))


def _nearest_kron(S: CArray, r: int, c: int) -> tuple[CArray, CArray, FArray]:
    """Hermitian PD ``S1`` (r x r), ``S2`` (c x c) and ``t`` with ``S <= t S1 kron S2``."""
    F = S.shape[0]
    R = S.reshape(F, r, c, r, c).transpose(0, 1, 3, 2, 4).reshape(F, r * r, c * c)
    U, s, Vh = np.linalg.svd(R)
    S1 = U[:, :, 0].reshape(F, r, r)
    S2 = (s[:, 0, None] * Vh[:, 0, :]).reshape(F, c, c)
    ph = np.trace(S1, axis1=1, axis2=2)
    ph = ph / np.maximum(np.abs(ph), 1e-300)
    S1 = S1 / ph[:, None, None]
    S2 = S2 * ph[:, None, None]
    out = []
    for X0 in (S1, S2):
        X = 0.5 * (X0 + np.conj(np.swapaxes(X0, 1, 2)))
        lam, V = np.linalg.eigh(X)
        top = np.max(np.abs(lam), axis=1, keepdims=True)
        lam = np.maximum(np.abs(lam), 1e-9 * top)  # |.|: the rearrangement fixes only the sign
        out.append((V * lam[:, None, :]) @ np.conj(np.swapaxes(V, 1, 2)))
    K = np.einsum("fab,fcd->facbd", out[0], out[1]).reshape(F, r * c, r * c)
    Lk = np.linalg.cholesky(K)
    X = np.linalg.solve(Lk, np.conj(np.swapaxes(np.linalg.solve(Lk, S), 1, 2)))
    t = np.linalg.eigvalsh(0.5 * (X + np.conj(np.swapaxes(X, 1, 2))))[:, -1]
    return out[0], out[1], np.asarray(np.maximum(t, 0.0))


def _ascent(center: CArray, G: CArray, n_iter: int, seed: int) -> FArray:
    """Alternating ascent of ``||mat(d_hat + G xi)||_2`` over ``||xi|| <= 1`` (lower bound)."""
    F, r, c = center.shape
    d0 = center.reshape(F, -1)
    rng = np.random.default_rng(seed)
    starts = [np.zeros((F, r * c), complex)]
    _, _, Vh = np.linalg.svd(G)
    starts.append(np.conj(Vh[:, 0, :]))
    starts.extend(rng.standard_normal((F, r * c)) + 1j * rng.standard_normal((F, r * c))
                  for _ in range(2))
    best = np.zeros(F)
    GT = np.swapaxes(G, 1, 2)
    for xi0 in starts:
        xi = xi0 / np.maximum(np.linalg.norm(xi0, axis=1, keepdims=True), 1e-300)
        d = d0 + np.einsum("fij,fj->fi", G, xi)
        for _ in range(n_iter):
            U, s, Vh = np.linalg.svd(d.reshape(F, r, c))
            best = np.maximum(best, s[:, 0])
            x, y = U[:, :, 0], np.conj(Vh[:, 0, :])
            g = (np.conj(x)[:, :, None] * y[:, None, :]).reshape(F, -1)  # x^H Delta y = g^T d
            ell = np.einsum("fij,fj->fi", GT, g)
            a0 = np.einsum("fi,fi->f", g, d0)
            ph = np.where(np.abs(a0) > 0, a0 / np.maximum(np.abs(a0), 1e-300), 1.0)
            xi = np.conj(ell) / np.maximum(np.linalg.norm(ell, axis=1, keepdims=True), 1e-300)
            d = d0 + np.einsum("fij,fj->fi", G, xi * ph[:, None])
        best = np.maximum(best, np.linalg.svd(d.reshape(F, r, c), compute_uv=False)[:, 0])
    return best



@dataclass(frozen=True, eq=False)
class MimoEllipsoid:
    """The consistent set of one full block on one data set: ``(d - d_hat)^H S^{-1} (d - d_hat) <= r^2``.

    Attributes
    ----------
    block, dataset : str
    omega_rad_s : ndarray, shape (F,)
    center : ndarray, shape (F, rows, cols)
        ``Delta_hat``.
    shape_matrix : ndarray, shape (F, k, k)
        ``S``, the covariance of ``vec Delta_hat`` (row-major).
    radius : float
        ``r``.
    lower : ndarray, shape (F,)
        ``||Delta||_2`` of the largest consistent ``Delta`` found by the ascent (a lower bound
        of the consistent gamma).
    residual : ndarray, shape (F,)
        ``||C - Phi Delta_hat|| / ||C||`` (the ``Delta``-free part of the data, ~0).
    probability : float
    quantile : str
    """

    block: str
    dataset: str
    omega_rad_s: FArray
    center: CArray
    shape_matrix: CArray
    radius: float
    lower: FArray
    residual: FArray
    probability: float
    quantile: str

    @property
    def freqs_hz(self) -> FArray:
        """Grid in Hz."""
        return self.omega_rad_s / (2 * np.pi)

    def contains(self, delta: CArray) -> NDArray[np.bool_]:
        """Whether ``delta`` (``(F, rows, cols)``) lies in the ellipsoid, per frequency."""
        F = self.omega_rad_s.size
        e = (np.asarray(delta, dtype=complex) - self.center).reshape(F, -1)
        x = np.linalg.solve(self.shape_matrix, e[:, :, None])[:, :, 0]
        q = np.real(np.einsum("fi,fi->f", np.conj(e), x))
        return np.asarray(q <= self.radius ** 2 * (1 + 1e-12))

    def column_scaled(self, scale: ArrayLike) -> MimoEllipsoid:
        """Return the set in the coordinates ``Delta' = Delta diag(scale)^{-1}`` (static input scaling).

        With ``Delta = Delta' diag(s)`` a bound ``||Delta'||_2 <= |W|`` weighs the columns (the
        ``m`` input directions of ``v``) by ``s``: in physical units the columns of a MIMO
        ``Delta`` can differ by orders of magnitude (measured: ``1e-3`` against ``30`` for the
        uncontrolled centre actuator), and one scalar bound on the unscaled block would admit
        perturbations of the small columns far beyond what the data allow.

        Parameters
        ----------
        scale : array_like, shape (cols,)
            Positive static scaling ``s`` (e.g. :func:`column_scaling`).

        Returns
        -------
        MimoEllipsoid
            Centre ``Delta_hat diag(s)^{-1}``, ``S' = J S J^H`` with ``J = I kron diag(1/s)``
            (row-major ``vec``), the same radius; ``lower`` recomputed.
        """
        _, r, c = self.center.shape
        sc = np.asarray(scale, dtype=float)
        if sc.shape != (c,) or not np.all(sc > 0):
            raise DataError(f"scale must be {c} positive numbers, got {scale!r}")
        J = np.kron(np.eye(r), np.diag(1.0 / sc))
        S = J[None] @ self.shape_matrix @ J.T[None]
        center = self.center / sc[None, None, :]
        lower = _ascent(center, self.radius * _sqrtm_psd(S), 30, 0)
        return MimoEllipsoid(self.block, self.dataset, self.omega_rad_s, center, S, self.radius,
                             lower, self.residual, self.probability, self.quantile)

    def kronecker_containment(self) -> tuple[CArray, CArray, FArray]:
        """``(P, Q, sqrt(t))`` with the ellipsoid inside ``{Delta_hat + P Xi Q : ||vec Xi|| <= 1}``.

        Returns
        -------
        P : ndarray, shape (F, rows, rows)
        Q : ndarray, shape (F, cols, cols)
        loss : ndarray, shape (F,)
            ``sqrt(t)`` (1: the covariance is a Kronecker product, no loss).
        """
        _, r, c = self.center.shape
        S1, S2, t = _nearest_kron(self.shape_matrix, r, c)
        P = self.radius * np.sqrt(t)[:, None, None] * _sqrtm_psd(S1)
        Q = np.swapaxes(_sqrtm_psd(S2), 1, 2)
        return np.asarray(P), np.asarray(Q), np.sqrt(t)


def column_scaling(ellipsoid: MimoEllipsoid) -> FArray:
    """Return the static column scaling ``s_j``: the median over the lines of each column's extent.

    ``s_j = median_k (||Delta_hat[:, j]|| + r sqrt(sum_i S_(ij),(ij)))``, the norm of column ``j``
    of the centre plus the radius times its standard deviation, normalized to ``max_j s_j = 1``.

    Parameters
    ----------
    ellipsoid : MimoEllipsoid

    Returns
    -------
    ndarray, shape (cols,)
    """
    F, r, c = ellipsoid.center.shape
    var = np.real(np.diagonal(ellipsoid.shape_matrix, axis1=1, axis2=2)).reshape(F, r, c)
    ext = np.linalg.norm(ellipsoid.center, axis=1) + ellipsoid.radius * np.sqrt(var.sum(axis=1))
    s = np.median(ext, axis=0)
    s = np.maximum(s, 1e-12 * np.max(s))
    return np.asarray(s / np.max(s))


def mimo_ellipsoid(problem: MimoBlockProblem, *, probability: float = 0.99,
                   quantile: Quantile = "chi2", n_iter: int = 30, seed: int = 0) -> MimoEllipsoid:
    """Consistent set (ellipsoid) of a full block and a lower bound of ``max ||Delta||_2`` on it.

    Parameters
    ----------
    problem : MimoBlockProblem
        The validation equation.
    probability : float
        ``p`` of the disturbance model (thesis: 0.99).
    quantile : {"chi2", "hotelling"}
        Radius for a known covariance, or estimated from ``problem.noise_dof`` samples.
    n_iter : int
        Sweeps per start of the lower-bound ascent.
    seed : int
        Seed of its random starts.

    Returns
    -------
    MimoEllipsoid

    Raises
    ------
    DataError
        If ``Phi`` is rank deficient at some line (the data do not determine ``Delta``, e.g. at
        DC where ``De`` vanishes) or the covariance of ``Delta_hat`` is singular there.
    """
    F = problem.omega_rad_s.size
    r, c = problem.shape
    sv = np.linalg.svd(problem.phi, compute_uv=False)
    bad = sv[:, -1] <= 1e-10 * sv[:, 0]
    if np.any(bad):
        j = int(np.argmax(bad))
        raise DataError(f"data set {problem.dataset!r}: Delta_{problem.block} is not determined by "
                        f"the data at {problem.omega_rad_s[j] / (2 * np.pi):.6g} Hz (Phi rank "
                        "deficient)")
    pinv = np.linalg.pinv(problem.phi)
    d_hat = np.einsum("fij,fj->fi", pinv, problem.c)
    res = problem.c - np.einsum("fij,fj->fi", problem.phi, d_hat)
    rel = np.linalg.norm(res, axis=1) / np.maximum(np.linalg.norm(problem.c, axis=1), 1e-300)
    S = pinv @ problem.covariance @ np.conj(np.swapaxes(pinv, 1, 2))
    S = 0.5 * (S + np.conj(np.swapaxes(S, 1, 2)))
    lam = np.linalg.eigvalsh(S)
    sing = lam[:, 0] <= 1e-14 * np.maximum(lam[:, -1], 1e-300)
    if np.any(sing):
        j = int(np.argmax(sing))
        raise DataError(f"data set {problem.dataset!r}: the covariance of Delta_{problem.block} "
                        f"is singular at {problem.omega_rad_s[j] / (2 * np.pi):.6g} Hz")
    rad = ellipsoid_radius(probability, r * c, quantile=quantile, dof=problem.noise_dof)
    center = d_hat.reshape(F, r, c)
    lower = _ascent(center, rad * _sqrtm_psd(S), n_iter, seed)
    return MimoEllipsoid(problem.block, problem.dataset, problem.omega_rad_s, center, S, rad,
                         lower, np.asarray(rel), float(probability), quantile)
