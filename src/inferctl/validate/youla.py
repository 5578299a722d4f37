r"""Dual-Youla parametrization of the model set (thesis Sec. 6.1: Def. 6.1, Thm 6.1, eq. 6.9-6.27).

For the SISO-input beam, with ``K = Nk Dk^{-1}`` (controller) and the control-relevant model
factors ``[Nz; Ny; D]`` of eq. (4.8), the inferential model set (6.25) is::

    [Gz; Gy](Delta_z, Delta_u) = [Nz + Delta_z; Ny + Dk Delta_u] (D - Nk Delta_u)^{-1}.

Coordinates and normalization (see ``docs/validation.md``):

* Everything lives in the coordinates of the identification criterion (4.9): the shaped
  plant ``Gs = diag(alpha, 1) [Gz; Gy] W1`` (eq. 4.18, 4.20) and the shaped controller
  ``Ks = W1^{-1} K_exp``, so ``Delta_u`` and ``Delta_z`` are perturbations of the factors the
  fit minimized, and the robust synthesis can use them on the shaped plant.
* The controller factors are those of the co-inner factorization used in the fit: ``Dk = De``
  and ``Nk = Ne2`` with ``De^{-1} [beta1 Ks, Ks, 1] = De^{-1} Ne`` (Sec. 4.3).  Since
  ``D = (De + Ne2 Gy)^{-1}`` by (4.8), the Bezout identity (6.8, 6.13) ``Dk D + Nk Ny = 1``
  holds *exactly* (it is the definition of ``D``), and it is checked on every grid.
* Inverse map (6.14, 6.15) without dividing by ``Dk`` (whose zero at DC is the controller's
  integrator): with ``D0 = (Dk + Nk G0y)^{-1}``, ``N0 = G0 D0`` (the factors of any plant
  ``G0`` stabilized by ``K``, scaled so that its Bezout identity holds too) the identity
  ``Dk D + Nk Ny = 1`` gives ``Delta_u = D N0y - Ny D0`` and ``Delta_z = N0z - Nz``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.design.weights import Weights
from inferctl.errors import AssumptionError, ShapeError
from inferctl.identify.model import closed_loop_check, coprime_factors_ss
from inferctl.lti.coprime import coinner_lcf
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.ssops import as_statespace
from inferctl.lti.timebase import timebase_of

__all__ = [
    "DeltaPair",
    "DualYoula",
    "Shaping",
    "YoulaGrid",
    "closed_loop_column",
    "delta_from_plant",
    "dual_youla",
    "dual_youla_identified",
    "plant_from_delta",
    "youla_grid",
]

CArray = NDArray[np.complex128]


def _ev(sys: object, omega_rad_s: NDArray[np.float64]) -> CArray:
    """Response of a system on a grid as a plain array (n_freq, n_out, n_in)."""
    return np.asarray(FrequencyResponse.from_system(as_statespace(sys), omega_rad_s).data)


@dataclass(frozen=True, eq=False)
class Shaping:
    """Map between physical and shaped coordinates: ``Gs = diag(alpha, 1) G W1`` (eq. 4.18, 4.20).

    Attributes
    ----------
    alpha : float
        Scaling of the ``z`` row.
    w1 : control.StateSpace
        ``W1`` in the time base of the model (Tustin for a discrete model).
    """

    alpha: float
    w1: control.StateSpace

    def diag(self, omega_rad_s: ArrayLike) -> CArray:
        """``[alpha W1, W1, 1]`` on a grid in rad/s, shape (n_freq, 3): rows ``z, y, u``."""
        w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
        w1 = _ev(self.w1, w)[:, 0, 0]
        return np.stack([self.alpha * w1, w1, np.ones_like(w1)], axis=1)

    def to_shaped(self, G: FrequencyResponse) -> FrequencyResponse:
        """Physical plant ``[Gz; Gy]`` -> shaped plant ``diag(alpha, 1) G W1``."""
        s = self.diag(G.omega_rad_s)
        return G.with_data(np.asarray(G.data) * s[:, :2, None], outputs=G.outputs, inputs=G.inputs)

    def to_physical(self, Gs: FrequencyResponse) -> FrequencyResponse:
        """Shaped plant -> physical plant ``diag(1/alpha, 1) Gs W1^{-1}``."""
        s = self.diag(Gs.omega_rad_s)
        return Gs.with_data(np.asarray(Gs.data) / s[:, :2, None], outputs=Gs.outputs,
                            inputs=Gs.inputs)


@dataclass(frozen=True, eq=False)
class DualYoula:
    """The dual-Youla parametrization around a nominal model (Def. 6.1, eq. 6.25).

    Attributes
    ----------
    plant : control.StateSpace
        Nominal model ``u -> [z, y]`` in the coordinates of the parametrization.
    controller : control.StateSpace
        SISO controller (``u = -K y``) in the same coordinates (the shaped ``K_exp``).
    Nk, Dk : control.StateSpace
        Right coprime factors of the controller, ``K = Nk Dk^{-1}``, with ``Dk D + Nk Ny = 1``.
    Ne : control.StateSpace
        Co-inner row ``Dk [beta1 K, K, 1]`` (inputs ``r_z, r_y, r_u``): the signal into both
        perturbations in the closed loop (top rows of eq. 6.26).
    factors : control.StateSpace
        Realization of ``[Nz; Ny; D]`` (eq. 4.8), outputs ``Nz, Ny, D``.
    W : ndarray, shape (3, 3)
        Output weight on ``[z, y, u]`` (identification weight, ``diag(beta2, 1, 1)``).
    beta1 : float
        Input weight on ``r_z``.
    shaping : Shaping or None
        Physical <-> parametrization coordinates (None: the plant is physical).
    """

    plant: control.StateSpace
    controller: control.StateSpace
    Nk: control.StateSpace
    Dk: control.StateSpace
    Ne: control.StateSpace
    factors: control.StateSpace
    W: NDArray[np.float64]
    beta1: float
    shaping: Shaping | None

    @property
    def dt(self) -> float:
        """python-control time base (``ts_s`` for discrete, 0 for continuous)."""
        return float(timebase_of(self.plant).to_control_dt())


def _controller_row(K: control.StateSpace, beta1: float) -> control.StateSpace:
    """``[beta1 K, K, 1]`` with one copy of the controller states (Sec. 4.3)."""
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (K.A, K.B, K.C, K.D))
    return control.ss(A, np.hstack([beta1 * B, B, 0 * B]), C,
                      np.hstack([beta1 * D, D, np.ones_like(D)]), K.dt)


def dual_youla(
    plant: object,
    controller: object,
    *,
    beta1: float = 1.0,
    W: ArrayLike | None = None,
    shaping: Shaping | None = None,
) -> DualYoula:
    """Build the dual-Youla parametrization of a model stabilized by a controller (Thm 6.1).

    Parameters
    ----------
    plant : control.StateSpace or control.TransferFunction
        Nominal model ``u -> [z, y]`` (two outputs, one input); ``z`` first.
    controller : control.StateSpace or control.TransferFunction
        SISO controller in negative feedback ``u = -K y``, same time base.
    beta1 : float
        Weight of ``r_z`` in the controller row ``[beta1 K, K, 1]`` (Sec. 4.5.2).
    W : array_like, optional
        Output weight on ``[z, y, u]`` (3x3 or its diagonal; default identity).
    shaping : Shaping, optional
        Recorded map to physical coordinates, if ``plant`` and ``controller`` are shaped.

    Returns
    -------
    DualYoula

    Raises
    ------
    AssumptionError
        ``"K_exp stabilizes the model"`` (Thm 6.1's premise) if the closed loop of the model's
        ``Gy`` with the controller is unstable; the message gives the closed-loop spectral
        radius (discrete) or largest real part (continuous).
    ShapeError
        If the plant is not 2x1 or the controller not SISO.
    """
    G = as_statespace(plant, "plant")
    K = as_statespace(controller, "controller")
    if (G.noutputs, G.ninputs) != (2, 1):
        raise ShapeError(f"plant must map u to [z, y] (2x1), got {G.noutputs}x{G.ninputs}")
    if (K.noutputs, K.ninputs) != (1, 1):
        raise ShapeError(f"controller must be SISO (u from y), got {K.noutputs}x{K.ninputs}")
    chk = closed_loop_check(G, K)
    if not chk.stable:
        raise AssumptionError(
            "K_exp stabilizes the model",
            f"the controller does not stabilize the model's Gy (closed-loop spectral radius / "
            f"largest real part {chk.margin:.6g}); the dual-Youla parametrization (Thm 6.1) "
            "needs a model stabilized by the experimental controller: identify another order",
        )
    lcf = coinner_lcf(_controller_row(K, float(beta1)))
    Dk = lcf.M
    Ne = lcf.N
    Nk = Ne[0, 1]
    factors = coprime_factors_ss(G, Dk, Nk, 1.0)
    Wm = np.eye(3) if W is None else np.asarray(W, dtype=float)
    if Wm.ndim == 1:
        Wm = np.diag(Wm)
    if Wm.shape != (3, 3):
        raise ShapeError(f"W must be 3x3 or a diagonal of length 3, got shape {Wm.shape}")
    return DualYoula(G, K, Nk, Dk, Ne, factors, Wm, float(beta1), shaping)


def dual_youla_identified(model: object, shaped_controller: object, weights: Weights) -> DualYoula:
    """Parametrization around the identified model in the coordinates of its identification.

    Parameters
    ----------
    model : control.StateSpace
        Identified physical model ``u -> [z, y]`` (``IdentificationStage.model``).
    shaped_controller : control.StateSpace
        ``Ks = W1^{-1} K_exp`` (``IdentificationStage.Ks_exp``).
    weights : Weights
        The identification weights (``W1`` gain already set, ``alpha``, ``beta1``, ``beta2``).

    Returns
    -------
    DualYoula
        With ``shaping`` set and the shaped plant ``diag(alpha, 1) G W1``.
    """
    G = as_statespace(model, "model")
    dt = G.dt
    ts = None if dt in (0, None) else float(dt)
    w1 = weights.w1_ss(ts)
    Gs = control.series(w1, G)
    Gs = control.ss(Gs.A, Gs.B, np.diag([weights.alpha, 1.0]) @ np.asarray(Gs.C),
                    np.diag([weights.alpha, 1.0]) @ np.asarray(Gs.D), Gs.dt)
    return dual_youla(Gs, shaped_controller, beta1=weights.beta1, W=weights.W_matrix(),
                      shaping=Shaping(float(weights.alpha), w1))


# ---------------------------------------------------------------------------- on a grid
@dataclass(frozen=True, eq=False)
class YoulaGrid:
    """Factors of the parametrization on a frequency grid (rad/s), 1-D complex arrays.

    Attributes
    ----------
    omega_rad_s : ndarray
        Grid in rad/s.
    Nz, Ny, D : ndarray
        Model factors (eq. 4.8).
    Nk, Dk : ndarray
        Controller factors.
    Ne : ndarray, shape (n_freq, 3)
        Co-inner row ``Dk [beta1 K, K, 1]``; ``Ne[:, 2] = Dk``.
    bezout_max : float
        ``max |Dk D + Nk Ny - 1|`` over the grid (eq. 6.13).
    shaping : ndarray or None, shape (n_freq, 3)
        ``[alpha W1, W1, 1]`` on the grid, if the parametrization is shaped.
    """

    omega_rad_s: NDArray[np.float64]
    Nz: CArray
    Ny: CArray
    D: CArray
    Nk: CArray
    Dk: CArray
    Ne: CArray
    bezout_max: float
    shaping: CArray | None

    @property
    def freqs_hz(self) -> NDArray[np.float64]:
        """Grid in Hz."""
        return self.omega_rad_s / (2 * np.pi)


def youla_grid(dy: DualYoula, omega_rad_s: ArrayLike, *, bezout_tol: float = 1e-8) -> YoulaGrid:
    """Evaluate the parametrization on a grid and check the Bezout identity (6.8, 6.13).

    Parameters
    ----------
    dy : DualYoula
        The parametrization.
    omega_rad_s : array_like
        Grid in rad/s (strictly increasing, below Nyquist).
    bezout_tol : float
        Largest admissible ``|Dk D + Nk Ny - 1|``.

    Returns
    -------
    YoulaGrid

    Raises
    ------
    AssumptionError
        ``"Bezout"`` if ``max |Dk D + Nk Ny - 1| > bezout_tol`` on the grid.
    """
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    F = _ev(dy.factors, w)[:, :, 0]
    Nk = _ev(dy.Nk, w)[:, 0, 0]
    Dk = _ev(dy.Dk, w)[:, 0, 0]
    Ne = _ev(dy.Ne, w)[:, 0, :]
    res = np.abs(Dk * F[:, 2] + Nk * F[:, 1] - 1.0)
    bez = float(res.max(initial=0.0))
    if not bez <= bezout_tol:
        k = int(np.argmax(res))
        raise AssumptionError(
            "Bezout", f"Dk D + Nk Ny deviates from 1 by {bez:.3g} at {w[k] / (2 * np.pi):.6g} Hz "
            f"(tolerance {bezout_tol:g}); the factors are not normalized")
    sh = None if dy.shaping is None else dy.shaping.diag(w)
    return YoulaGrid(w, F[:, 0], F[:, 1], F[:, 2], Nk, Dk, Ne, bez, sh)


@dataclass(frozen=True)
class DeltaPair:
    """Perturbations ``(Delta_z, Delta_u)`` on a grid (eq. 6.15).

    Attributes
    ----------
    delta_z, delta_u : ndarray, shape (n_freq,)
        Complex perturbations of the ``z`` and ``u`` blocks.
    """

    delta_z: CArray
    delta_u: CArray


def _vec(x: ArrayLike | FrequencyResponse, n: int, name: str) -> CArray:
    if isinstance(x, FrequencyResponse):
        if x.shape != (1, 1):
            raise ShapeError(f"{name} must be 1x1, got {x.shape}")
        x = np.asarray(x.data)[:, 0, 0]
    v = np.broadcast_to(as_array(x, name, dtype=complex), (n,))
    return np.asarray(v, dtype=complex)


def plant_from_delta(grid: YoulaGrid, delta_z: ArrayLike, delta_u: ArrayLike) -> FrequencyResponse:
    """Return the plant of the model set (6.25) for given perturbations (parametrization's coordinates).

    ``[Gz; Gy] = [Nz + Delta_z; Ny + Dk Delta_u] / (D - Nk Delta_u)`` per frequency.

    Parameters
    ----------
    grid : YoulaGrid
        The parametrization on a grid.
    delta_z, delta_u : array_like or FrequencyResponse
        Perturbations on that grid (scalars broadcast).

    Returns
    -------
    FrequencyResponse
        ``[Gz; Gy]`` (2x1).
    """
    n = grid.omega_rad_s.size
    dz, du = _vec(delta_z, n, "delta_z"), _vec(delta_u, n, "delta_u")
    den = grid.D - grid.Nk * du
    g = np.stack([(grid.Nz + dz) / den, (grid.Ny + grid.Dk * du) / den], axis=1)
    return FrequencyResponse(grid.omega_rad_s, g[:, :, None], ("z", "y"), ("u",))


def delta_from_plant(grid: YoulaGrid, plant: FrequencyResponse) -> DeltaPair:
    """Perturbations of a plant stabilized by the controller (inverse map, eq. 6.14, 6.15).

    Parameters
    ----------
    grid : YoulaGrid
        The parametrization on the plant's grid.
    plant : FrequencyResponse
        ``[Gz; Gy]`` (2x1) in the parametrization's coordinates (shaped if it is shaped:
        see :meth:`Shaping.to_shaped`), e.g. the twin's exact FRF.

    Returns
    -------
    DeltaPair
        ``Delta_u = D N0y - Ny D0`` and ``Delta_z = N0z - Nz`` with ``D0 = (Dk + Nk G0y)^{-1}``.
    """
    if plant.shape != (2, 1):
        raise ShapeError(f"plant must be [Gz; Gy] (2x1), got {plant.shape}")
    if plant.omega_rad_s.shape != grid.omega_rad_s.shape or not np.allclose(
            plant.omega_rad_s, grid.omega_rad_s, rtol=1e-9, atol=0):
        raise ShapeError("plant and grid are on different frequency grids")
    g = np.asarray(plant.data)[:, :, 0]
    D0 = 1.0 / (grid.Dk + grid.Nk * g[:, 1])  # eq. (6.11): Z normalizes the factors
    N0z, N0y = g[:, 0] * D0, g[:, 1] * D0
    return DeltaPair(N0z - grid.Nz, grid.D * N0y - grid.Ny * D0)


def closed_loop_column(grid: YoulaGrid, delta_z: ArrayLike, delta_u: ArrayLike) -> CArray:
    """Closed-loop response ``r_u -> [z, y, u]`` of a plant in the set (eq. 6.41-6.45).

    Parameters
    ----------
    grid : YoulaGrid
        The parametrization on a grid.
    delta_z, delta_u : array_like or FrequencyResponse
        Perturbations on that grid.

    Returns
    -------
    ndarray, shape (n_freq, 3)
        ``[Nz + Delta_z; Ny + Dk Delta_u; D - Nk Delta_u] Dk``: the ``z`` row does not depend
        on ``Delta_u``.
    """
    n = grid.omega_rad_s.size
    dz, du = _vec(delta_z, n, "delta_z"), _vec(delta_u, n, "delta_u")
    col = np.stack([grid.Nz + dz, grid.Ny + grid.Dk * du, grid.D - grid.Nk * du], axis=1)
    return col * grid.Ne[:, 2:3]
