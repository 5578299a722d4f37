r"""Dual-Youla parametrization for vector ``u``, ``y``, ``z`` (thesis eq. 6.1-6.27, issue 20 item 5).

``m`` inputs, ``p`` measured outputs, ``q`` performance outputs; the experimental controller
``K`` (``m x p``) in negative feedback, ``u = -K y + r_u``.  Everything is in the *physical*
coordinates of the MIMO identification (:mod:`inferctl.identify.mimo_crfactors`), on a grid.

Controller factors.

* Left (Sec. 4.3): the co-inner LCF of the row ``H = [K1 V3, K V2, V1]``,
  ``H = De^{-1} [Ne3, Ne2, Ne1]``, gives ``K = De^{-1} Nt`` with ``Nt = Ne2 V2^{-1}`` (``m x m``
  and ``m x p``).  The model factors of eq. (4.8) are
  ``[Nz; Ny; D] = [G; I] (De + Nt Gy)^{-1}``, so the left Bezout identity
  ``De D + Nt Ny = I`` (6.8 with ``Z`` of 6.11 absorbed) holds by construction.
* Right: ``K = Nk Dk^{-1}`` (``Nk`` ``m x p``, ``Dk`` ``p x p``) is the normalized RCF of
  ``lambda K`` (:func:`~inferctl.lti.coprime.normalized_rcf`), ``Nk = N / lambda``, ``Dk = M``.
  With ``lambda = 1`` the column ``[Dk; -Nk]`` is inner: ``||[Dk; -Nk] Delta_u v|| = ||Delta_u v||``,
  so the size of ``Delta_u`` is the size of the closed-loop perturbation it causes.  For
  ``m = p = 1`` and ``lambda = sqrt(1 + beta1^2)`` it has the modulus of the SISO choice
  ``Dk = De`` (:mod:`inferctl.validate.youla`; both solve ``|Dk|^2 (1 + lambda^2 |K|^2) = 1``),
  so ``|Delta|`` is the SISO one.  ``Nt Dk = De Nk`` (both are ``De K Dk``) is checked.

Model set (6.25) for matrices::

    [Gz; Gy](Delta_z, Delta_u) = [Nz + Delta_z; Ny + Dk Delta_u] (D - Nk Delta_u)^{-1},

``Delta_z`` ``q x m``, ``Delta_u`` ``p x m`` (full, non-square).  The Bezout identity stays
``De (D - Nk Delta_u) + Nt (Ny + Dk Delta_u) = I`` for every ``Delta_u`` because
``Nt Dk = De Nk`` (6.12, 6.13); no factor needs to commute.  Closed loop (6.40-6.45):
``(D - Nk Delta_u)^{-1} (I + K Gy)^{-1} = (D + K Ny)^{-1} = De``, so ``r_u -> [z; y; u]`` is
``[Nz + Delta_z; Ny + Dk Delta_u; D - Nk Delta_u] De``: the ``z`` rows depend on ``Delta_z``
only, the ``(y, u)`` rows on ``Delta_u`` only.

Inverse map (6.14, 6.15) without inverting ``Dk`` (singular at DC for an integrating ``K``):
for a plant ``G0`` stabilized by ``K``, ``D0 = (De + Nt G0y)^{-1}``, ``N0 = G0 D0`` (same Bezout
normalization, 6.11); ``[N0y; D0] - [Ny; D] = [Dk; -Nk] Delta_u``, and
``L = [0, I_p] [[Ny, Dk], [D, -Nk]]^{-1}`` (the ``[Dt, -Ntm]`` of the double Bezout identity,
6.23, per frequency) has ``L [Ny; D] = 0``, ``L [Dk; -Nk] = I``, so ``Delta_u = L [N0y; D0]``
and ``Delta_z = N0z - Nz``.  For ``m = p = 1``: ``Delta_u = D N0y - Ny D0`` as in SISO.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import AssumptionError, ShapeError
from inferctl.identify.mimo_crfactors import mimo_controller_row
from inferctl.lti.coprime import coinner_lcf, normalized_rcf
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.ssops import as_statespace

__all__ = ["MimoDeltas", "MimoYoulaGrid", "mimo_closed_loop_column", "mimo_delta_from_plant",
           "mimo_plant_from_delta", "mimo_youla_grid"]

CArray = NDArray[np.complex128]
FArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class MimoYoulaGrid:
    """Factors of the MIMO parametrization on a grid (rad/s), frequency first.

    Attributes
    ----------
    omega_rad_s : ndarray, shape (F,)
        Grid in rad/s.
    Nz, Ny, D : ndarray, shapes (F, q, m), (F, p, m), (F, m, m)
        Model factors (eq. 4.8).
    De, Nt : ndarray, shapes (F, m, m), (F, m, p)
        Left controller factors, ``K = De^{-1} Nt``.
    Nk, Dk : ndarray, shapes (F, m, p), (F, p, p)
        Right controller factors, ``K = Nk Dk^{-1}``.
    L : ndarray, shape (F, p, p + m)
        Left inverse of ``[Dk; -Nk]`` annihilating ``[Ny; D]`` (module docstring).
    bezout_max : float
        ``max ||De D + Nt Ny - I||_2`` over the grid (eq. 6.8).
    coprime_max : float
        ``max ||Nt Dk - De Nk||_2`` relative to ``||De Nk||`` (left and right factors of one ``K``).
    """

    omega_rad_s: FArray
    Nz: CArray
    Ny: CArray
    D: CArray
    De: CArray
    Nt: CArray
    Nk: CArray
    Dk: CArray
    L: CArray
    bezout_max: float
    coprime_max: float

    @property
    def sizes(self) -> tuple[int, int, int]:
        """``(q, p, m)``."""
        return self.Nz.shape[1], self.Ny.shape[1], self.D.shape[1]

    @property
    def freqs_hz(self) -> FArray:
        """Grid in Hz."""
        return self.omega_rad_s / (2 * np.pi)


def _resp(sys: control.StateSpace, w: FArray) -> CArray:
    return np.asarray(FrequencyResponse.from_system(sys, w).data, dtype=complex)


def _plant_data(plant: object, w: FArray) -> CArray:
    if isinstance(plant, FrequencyResponse):
        if plant.omega_rad_s.shape != w.shape or not np.allclose(plant.omega_rad_s, w, rtol=1e-9,
                                                                  atol=0):
            raise ShapeError("the plant's FRF is on another grid than omega_rad_s")
        return np.asarray(plant.data, dtype=complex)
    return _resp(as_statespace(plant, "plant"), w)


def _norm2(X: CArray) -> FArray:
    return np.asarray(np.linalg.norm(X, ord=2, axis=(1, 2)))


def mimo_youla_grid(plant: object, controller: object, n_z: int, omega_rad_s: ArrayLike, *,
                    K1: control.LTI | None = None, V1: ArrayLike | None = None,
                    V2: ArrayLike | None = None, V3: ArrayLike | None = None,
                    rcf_weight: float = 1.0, bezout_tol: float = 1e-8) -> MimoYoulaGrid:
    """Evaluate the MIMO dual-Youla parametrization of a model stabilized by ``K`` (Thm 6.1).

    Parameters
    ----------
    plant : control.StateSpace or FrequencyResponse
        Nominal model ``u -> [z; y]`` (``q + p`` by ``m``), physical; an FRF must be on the grid.
    controller : control.LTI
        ``m x p`` experimental controller, ``u = -K y + r_u``.
    n_z : int
        ``q``.
    omega_rad_s : array_like
        Grid in rad/s (positive, below Nyquist).
    K1, V1, V2, V3 : optional
        The controller row of the identification (:func:`~inferctl.identify.mimo_crfactors.
        mimo_controller_row`; defaults: ``K1 = 0``, identities).
    rcf_weight : float
        ``lambda`` of the right factors (module docstring).
    bezout_tol : float
        Largest admissible Bezout and coprimeness residuals.

    Returns
    -------
    MimoYoulaGrid

    Raises
    ------
    ShapeError
        Sizes that do not fit.
    AssumptionError
        ``"Bezout"``: ``De + Nt Gy`` singular or a residual above ``bezout_tol`` (the model is
        not stabilized by ``K`` there, or the factors are inconsistent).
    """
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    K = as_statespace(controller, "controller")
    q = int(n_z)
    G = _plant_data(plant, w)
    m, p = K.noutputs, K.ninputs
    if G.shape[1:] != (q + p, m):
        raise ShapeError(f"plant must be (q + p) x m = {q + p}x{m} for a {m}x{p} controller and "
                         f"q = {q}, got {G.shape[1:]}")
    if not rcf_weight > 0:
        raise ShapeError(f"rcf_weight must be positive, got {rcf_weight!r}")
    H = mimo_controller_row(K, q, V1=V1, V2=V2, K1=K1, V3=V3)
    lcf = coinner_lcf(H, minimal=K1 is not None)
    De = _resp(lcf.M, w)
    Ne = _resp(lcf.N, w)
    V2a = np.eye(p) if V2 is None else np.atleast_2d(np.asarray(V2, dtype=float))
    if V2a.shape == (1, 1):
        V2a = float(V2a[0, 0]) * np.eye(p)
    elif V2a.shape == (1, p):
        V2a = np.diag(V2a[0])
    Nt = Ne[:, :, q:q + p] @ np.linalg.inv(V2a)
    Dinv = De + Nt @ G[:, q:, :]
    cond = np.linalg.cond(Dinv)
    if not np.all(cond < 1e12):
        k = int(np.argmax(~(cond < 1e12)))
        raise AssumptionError("Bezout", f"De + Nt Gy is singular at {w[k] / (2 * np.pi):.6g} Hz: "
                              "K does not stabilize the model there (pole on the unit circle)")
    D = np.asarray(np.linalg.inv(Dinv), dtype=complex)
    N = G @ D
    rcf = normalized_rcf(float(rcf_weight) * K)
    Nk = _resp(rcf.N, w) / float(rcf_weight)
    Dk = _resp(rcf.M, w)
    Im = np.eye(m)
    bez = float(np.max(_norm2(De @ D + Nt @ N[:, q:, :] - Im[None]), initial=0.0))
    DeNk = De @ Nk
    cop = float(np.max(_norm2(Nt @ Dk - DeNk) / np.maximum(_norm2(DeNk), 1e-300), initial=0.0))
    if not (bez <= bezout_tol and cop <= bezout_tol):
        raise AssumptionError("Bezout", f"De D + Nt Ny - I = {bez:.3g}, Nt Dk - De Nk = {cop:.3g} "
                              f"(relative; tolerance {bezout_tol:g}): the factors are inconsistent")
    S = np.concatenate([np.concatenate([N[:, q:, :], Dk], axis=2),
                        np.concatenate([D, -Nk], axis=2)], axis=1)  # (F, p + m, m + p)
    L = np.asarray(np.linalg.inv(S)[:, m:, :], dtype=complex)
    return MimoYoulaGrid(w, N[:, :q, :], N[:, q:, :], D, De, Nt, Nk, Dk, L, bez, cop)


@dataclass(frozen=True)
class MimoDeltas:
    """Perturbations on a grid (eq. 6.15 for matrices).

    Attributes
    ----------
    delta_z : ndarray, shape (F, q, m)
    delta_u : ndarray, shape (F, p, m)
    """

    delta_z: CArray
    delta_u: CArray

    def norms(self) -> tuple[FArray, FArray]:
        """Spectral norms ``(||Delta_z||_2, ||Delta_u||_2)`` per frequency."""
        return _norm2(self.delta_z), _norm2(self.delta_u)


def _deltas(grid: MimoYoulaGrid, delta_z: ArrayLike, delta_u: ArrayLike) -> tuple[CArray, CArray]:
    q, p, m = grid.sizes
    F = grid.omega_rad_s.size
    dz = np.broadcast_to(np.asarray(delta_z, dtype=complex), (F, q, m))
    du = np.broadcast_to(np.asarray(delta_u, dtype=complex), (F, p, m))
    return dz, du


def mimo_plant_from_delta(grid: MimoYoulaGrid, delta_z: ArrayLike, delta_u: ArrayLike) -> CArray:
    """Plant of the model set (6.25) for given perturbations, ``(F, q + p, m)``.

    Parameters
    ----------
    grid : MimoYoulaGrid
        The parametrization.
    delta_z, delta_u : array_like, shapes (F, q, m), (F, p, m) (or broadcastable)
        Perturbations.

    Returns
    -------
    ndarray
        ``[Nz + Delta_z; Ny + Dk Delta_u] (D - Nk Delta_u)^{-1}``.
    """
    dz, du = _deltas(grid, delta_z, delta_u)
    num = np.concatenate([grid.Nz + dz, grid.Ny + grid.Dk @ du], axis=1)
    return np.asarray(num @ np.linalg.inv(grid.D - grid.Nk @ du))


def mimo_closed_loop_column(grid: MimoYoulaGrid, delta_z: ArrayLike, delta_u: ArrayLike) -> CArray:
    """Return the closed loop ``r_u -> [z; y; u]`` of a plant in the set (eq. 6.45), ``(F, q+p+m, m)``.

    Parameters
    ----------
    grid : MimoYoulaGrid
        The parametrization.
    delta_z, delta_u : array_like
        Perturbations.

    Returns
    -------
    ndarray
        ``[Nz + Delta_z; Ny + Dk Delta_u; D - Nk Delta_u] De``.
    """
    dz, du = _deltas(grid, delta_z, delta_u)
    col = np.concatenate([grid.Nz + dz, grid.Ny + grid.Dk @ du, grid.D - grid.Nk @ du], axis=1)
    return np.asarray(col @ grid.De)


def mimo_delta_from_plant(grid: MimoYoulaGrid, plant: FrequencyResponse | ArrayLike) -> MimoDeltas:
    """Perturbations of a plant stabilized by ``K`` (inverse map, eq. 6.14, 6.15 for matrices).

    Parameters
    ----------
    grid : MimoYoulaGrid
        The parametrization on the plant's grid.
    plant : FrequencyResponse or array_like, shape (F, q + p, m)
        ``[Gz; Gy]`` (physical), e.g. the twin's exact FRF.

    Returns
    -------
    MimoDeltas
        ``Delta_z = N0z - Nz``, ``Delta_u = L [N0y; D0]``, ``D0 = (De + Nt G0y)^{-1}``.

    Raises
    ------
    ShapeError
        Wrong shape or grid.
    """
    q, p, m = grid.sizes
    G0 = _plant_data(plant, grid.omega_rad_s) if isinstance(plant, FrequencyResponse) else \
        np.asarray(plant, dtype=complex)
    if G0.shape != (grid.omega_rad_s.size, q + p, m):
        raise ShapeError(f"plant must have shape (F, q + p, m) = "
                         f"{(grid.omega_rad_s.size, q + p, m)}, got {G0.shape}")
    D0 = np.linalg.inv(grid.De + grid.Nt @ G0[:, q:, :])
    N0 = G0 @ D0
    du = grid.L @ np.concatenate([N0[:, q:, :], D0], axis=1)
    return MimoDeltas(N0[:, :q, :] - grid.Nz, np.asarray(du))
