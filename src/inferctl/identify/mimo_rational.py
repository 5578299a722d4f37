"""The MIMO right-matrix-fraction fit ``F ~ P (L P)^{-1}`` and its least-squares kernels (Sec. 4.4).

Generalization of :mod:`inferctl.identify.rational` (one input, scalar denominator) to
``m`` inputs (``docs/mimo.md``, Sec. "MIMO control-relevant identification").  On grid points
``xi_k`` with data ``F_k`` (``R x m``: the control-relevant factors ``[Nz; Ny; D]`` of eq.
(4.8)) and known denominator rows ``L_k`` (``m x R``: ``[0, Ne2_k V2^{-1}, De_k]``), a real
polynomial matrix ``P(xi) = [C; B; A](xi)`` (``R x m``) is fitted so that the model factors
``M_k = P_k X_k^{-1}``, ``X_k = L_k P_k = De_k A_k + Ne2_k V2^{-1} B_k`` (the canonical RMFD of
Sec. 4.4 with matrix denominators), match ``F_k`` in the weighted error

    E_k = S_k o (W_k (F_k - P_k X_k^{-1})),        sigma_k = sigma_max(E_k),

with ``W_k`` (``R x R``) the output weight of eq. (4.9) and ``S_k`` (``R x m``, entrywise,
``o`` the Hadamard product) an optional entrywise weight (e.g. the inverse std of the factor
estimate).  Criteria: ``max_k sigma_k`` (4.9) and ``J_w = sum_k w_k ||E_k||_F^2`` (4.10).

Parametrization (common column degree ``nu``, McMillan degree ``n = m nu``)::

    P(xi) = sum_{j=0}^{nu} Theta_j phi_j(xi),   Theta_j real R x m,
    A-block of Theta_nu = I_m  (monic in the basis),   numerator rows of degree nu - rd.

``A`` is column reduced with leading column coefficient matrix ``c I`` (``c`` the leading
monomial coefficient of ``phi_nu``), so ``deg det A = m nu``; the only unimodular ``U`` with
``P U`` of the same form is ``U = I``: the parametrization is identifiable (for data of a
plant whose controllability indices are all ``nu``, the generic case for ``n = m nu``).

SK linearization: ``E_k X_k = S o (W (F_k L_k - I) P_k)`` is linear in ``Theta``; with the
previous denominator ``Y_k = X_k^{prev -1}`` the SK problem is ``min sum_k w_k ||S o (G_k P_k
Y_k)||_F^2``, ``G_k = W_k (F_k L_k - I)``.  The Jacobian of ``E`` is
``dE = -S o (W (I - M_k L_k) dP Y_k)``: the same column structure with ``G_k = -W (I - M L)``
and the current ``Y_k`` (for ``m = 1``, ``Y = 1 / d``: the SISO kernels).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError, ShapeError
from inferctl.identify.basis import OrthonormalBasis

__all__ = [
    "MimoIterate",
    "MimoRationalProblem",
    "evaluate_mimo",
    "mimo_columns",
    "sigma_max",
]


@dataclass(frozen=True, eq=False)
class MimoRationalProblem:
    """Data of the MIMO RMFD fit ``F ~ P (L P)^{-1}`` on a grid (module docstring).

    Attributes
    ----------
    points : ndarray, shape (N,)
        Grid points ``xi_k``.
    F : ndarray, shape (N, R, m)
        Data factors.
    L : ndarray, shape (N, m, R)
        Denominator rows: ``X_k = L_k P_k``.
    W : ndarray, shape (N, R, R)
        Output weight (a constant ``(R, R)`` is broadcast).
    S : ndarray, shape (N, R, m)
        Entrywise weight (default ones).
    nu : int
        Common column degree of ``A`` (McMillan degree ``m nu``).
    n_num : int
        Rows of the numerator ``[C; B]`` (the first rows of ``P``); ``R = n_num + m``.
    relative_degree : int
        ``nu - deg [C; B]``.
    """

    points: NDArray[np.complex128]
    F: NDArray[np.complex128]
    L: NDArray[np.complex128]
    W: NDArray[np.complex128]
    S: NDArray[np.float64]
    nu: int
    n_num: int
    relative_degree: int = 0

    def __post_init__(self) -> None:
        F = np.asarray(self.F)
        if F.ndim != 3:
            raise ShapeError(f"F must have shape (N, R, m), got {F.shape}")
        N, R, m = F.shape
        if self.n_num + m != R:
            raise ShapeError(f"F has {R} rows but n_num + m = {self.n_num} + {m}")
        if np.shape(self.L) != (N, m, R):
            raise ShapeError(f"L must have shape ({N}, {m}, {R}), got {np.shape(self.L)}")
        if np.shape(self.points) != (N,):
            raise ShapeError(f"points must have shape ({N},), got {np.shape(self.points)}")
        W = np.asarray(self.W, dtype=complex)
        if W.shape == (R, R):
            W = np.broadcast_to(W, (N, R, R))
        if W.shape != (N, R, R):
            raise ShapeError(f"W must have shape ({R}, {R}) or ({N}, {R}, {R}), got {W.shape}")
        S = np.ones((N, R, m)) if self.S is None else np.asarray(self.S, dtype=float)
        if S.shape != (N, R, m) or not np.all(np.isfinite(S)) or np.any(S < 0):
            raise DataError(f"S must be finite, non-negative, shape ({N}, {R}, {m}); got {S.shape}")
        if int(self.nu) < 1 or not 0 <= int(self.relative_degree) <= int(self.nu):
            raise DataError(f"need nu >= 1 and 0 <= relative_degree <= nu, got {self.nu}, "
                            f"{self.relative_degree}")
        object.__setattr__(self, "W", np.ascontiguousarray(W))
        object.__setattr__(self, "S", np.ascontiguousarray(S))
        object.__setattr__(self, "F", np.asarray(F, dtype=complex))
        object.__setattr__(self, "L", np.asarray(self.L, dtype=complex))

    @property
    def m(self) -> int:
        """Number of inputs (columns)."""
        return int(self.F.shape[2])

    @property
    def R(self) -> int:
        """Rows of ``P``."""
        return int(self.F.shape[1])

    @property
    def order(self) -> int:
        """McMillan degree ``m nu`` of the model."""
        return self.m * int(self.nu)

    @property
    def free(self) -> NDArray[np.bool_]:
        """Mask ``(nu + 1, R, m)`` of the free coefficients of ``Theta``."""
        nu, R, m = int(self.nu), self.R, self.m
        mask = np.zeros((nu + 1, R, m), dtype=bool)
        mask[: nu - int(self.relative_degree) + 1, : self.n_num, :] = True
        mask[:nu, self.n_num :, :] = True
        return mask

    @property
    def n_par(self) -> int:
        """Number of free real parameters: ``n_num m (nu - rd + 1) + m^2 nu``."""
        return int(np.sum(self.free))

    def theta_matrix(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        """Coefficient array ``Theta`` ``(nu + 1, R, m)`` from the free parameters.

        Parameters
        ----------
        theta : ndarray, shape (n_par,)
            Free parameters.

        Returns
        -------
        ndarray, shape (nu + 1, R, m)
            With the fixed ``A``-block of ``Theta_nu`` equal to ``I``.
        """
        T = np.zeros((int(self.nu) + 1, self.R, self.m))
        T[self.free] = theta
        T[int(self.nu), self.n_num :, :] = np.eye(self.m)
        return T


@dataclass(frozen=True, eq=False)
class MimoIterate:
    """One candidate evaluated on the grid.

    Attributes
    ----------
    basis : OrthonormalBasis
        Basis of the coefficients.
    theta : ndarray, shape (nu + 1, R, m)
        Coefficients ``Theta_j``.
    P : ndarray, shape (N, R, m)
        ``P(xi_k)``.
    Y : ndarray, shape (N, m, m)
        ``X_k^{-1}``.
    model : ndarray, shape (N, R, m)
        Model factors ``P_k X_k^{-1}``.
    E : ndarray, shape (N, R, m)
        Weighted errors.
    sigma : ndarray, shape (N,)
        ``sigma_max(E_k)``.
    hinf : float
        ``max_k sigma_k`` (``inf`` if not finite).
    """

    basis: OrthonormalBasis
    theta: NDArray[np.float64]
    P: NDArray[np.complex128]
    Y: NDArray[np.complex128]
    model: NDArray[np.complex128]
    E: NDArray[np.complex128]
    sigma: NDArray[np.float64]
    hinf: float


def sigma_max(E: NDArray) -> NDArray[np.float64]:
    """Largest singular value of each ``E_k`` (``inf`` where not finite).

    Parameters
    ----------
    E : ndarray, shape (N, R, m)
        Errors.

    Returns
    -------
    ndarray, shape (N,)
    """
    ok = np.all(np.isfinite(E), axis=(1, 2))
    out = np.full(E.shape[0], np.inf)
    if np.any(ok):
        out[ok] = np.linalg.svd(E[ok], compute_uv=False)[:, 0]
    return out


def evaluate_mimo(prob: MimoRationalProblem, basis: OrthonormalBasis,
                  theta: NDArray[np.float64]) -> MimoIterate:
    """Evaluate coefficients on the grid: values, denominators, model, errors, max error.

    Parameters
    ----------
    prob : MimoRationalProblem
        The problem.
    basis : OrthonormalBasis
        Basis of ``theta`` (degree ``nu``).
    theta : ndarray, shape (nu + 1, R, m)
        Coefficients.

    Returns
    -------
    MimoIterate
    """
    P = np.einsum("kj,jrc->krc", basis.values, theta)
    X = prob.L @ P
    with np.errstate(all="ignore"):
        try:
            Y = np.linalg.inv(X)
        except np.linalg.LinAlgError:
            Y = np.full_like(X, np.nan)
        model = P @ Y
        E = prob.S * (prob.W @ (prob.F - model))
    sig = sigma_max(E)
    h = float(np.max(sig))
    return MimoIterate(basis, theta, P, Y, model, E, sig, h if np.isfinite(h) else np.inf)


def mimo_columns(prob: MimoRationalProblem, Phi: NDArray, G: NDArray, Y: NDArray,
                 sqrt_w: NDArray) -> tuple[NDArray, NDArray]:
    """Real regression columns ``sqrt(w) S o (G[:, r] phi_j Y[c, :])`` and the fixed part.

    Parameters
    ----------
    prob : MimoRationalProblem
        The problem.
    Phi : ndarray, shape (N, nu + 1)
        Basis values.
    G : ndarray, shape (N, R, R)
        Left factor (SK: ``W (F L - I)``; Jacobian: ``-W (I - M L)``).
    Y : ndarray, shape (N, m, m)
        Right factor (``X^{-1}``).
    sqrt_w : ndarray, shape (N,)
        Square roots of the Lawson weights.

    Returns
    -------
    cols : ndarray, shape (2 N R m, n_par)
        Real-stacked columns of the free parameters.
    fixed : ndarray, shape (2 N R m,)
        Real-stacked contribution of the fixed ``A``-block ``Theta_nu = I``.
    """
    N, R, m = prob.F.shape
    nu = int(prob.nu)
    Gs = sqrt_w[:, None, None] * G
    # T[k, a, b, j, r, c] = S[k, a, b] G[k, a, r] Phi[k, j] Y[k, c, b]
    T = np.einsum("kab,kar,kj,kcb->kabjrc", prob.S, Gs, Phi, Y, optimize=True)
    T = T.reshape(N * R * m, nu + 1, R, m)
    cols = T[:, prob.free]
    fixed = np.einsum("xrr->x", T[:, nu, prob.n_num :, :])
    return (np.concatenate([cols.real, cols.imag], axis=0),
            np.concatenate([np.real(fixed), np.imag(fixed)]))
