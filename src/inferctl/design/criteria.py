"""The control criteria ``J4`` and ``J9`` (thesis eq. 3.5, 3.14) and the closed-loop responses.

``J4`` and ``J9`` are the H-infinity norms of the closed loops of the four- and nine-block
plants of :mod:`inferctl.design.problems`, evaluated either in state space (exact norm,
:func:`inferctl.lti.norms.hinf_norm`) or per frequency on FRF data (eq. 3.13 evaluated
pointwise, ``K_s = K / W1`` pointwise).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.problems import (
    as_controller_12,
    as_ss,
    four_block_plant,
    inferential_loop,
    nine_block_plant,
    shaped_controller,
)
from inferctl.design.weights import Weights
from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import hinf_norm
from inferctl.lti.ssops import ss_data
from inferctl.lti.stability import stability_of_matrix
from inferctl.lti.timebase import Discrete, TimeBase, timebase_of

__all__ = ["J4", "J9", "Criterion", "closed_loop_rz"]


def _ts(tb: TimeBase) -> float | None:
    return tb.ts_s if isinstance(tb, Discrete) else None


def _closed(P: GeneralizedPlant, Ks: control.StateSpace) -> control.StateSpace:
    cl = lft_lower(P, Ks)
    assert isinstance(cl, control.StateSpace)
    return cl


def _ks_12(K: control.LTI | None, K_s: control.LTI | None, weights: Weights, dt: float) -> control.StateSpace:
    if K_s is None:
        if K is None:
            raise DataError("give K (final controller) or K_s (shaped controller)")
        K_s = shaped_controller(K, weights)
    return as_controller_12(K_s, dt)


# ---------------------------------------------------------------------- closed loops
def closed_loop_rz(
    G: control.LTI | FrequencyResponse, K: control.LTI | FrequencyResponse
) -> control.StateSpace | FrequencyResponse:
    """Closed-loop responses ``r_z -> [z; y]`` = ``[Gz; Gy] S K1`` (Fig. 4.10, 5.2).

    State space for a model ``G``; on ``G``'s grid for FRF data (``K`` as data on the same
    grid or a model evaluated there).  For a SISO ``K``, ``K1 = K2 = K``.

    Parameters
    ----------
    G : control.StateSpace or FrequencyResponse
        ``[Gz; Gy]`` (2x1).
    K : control.LTI or FrequencyResponse
        SISO or 1x2 controller.

    Returns
    -------
    control.StateSpace or FrequencyResponse
        ``r_z -> [z; y]``.
    """
    if isinstance(G, FrequencyResponse):
        gz, gy, k1, k2 = _frd_parts(G, K)
        s = 1.0 / (1.0 + k2 * gy)
        data = np.stack([gz * s * k1, gy * s * k1], axis=1)[:, :, None]
        return G.with_data(data, outputs=("z", "y"), inputs=("r_z",))
    cl = inferential_loop(G, K)
    return cl[[0, 1], 0]


# ---------------------------------------------------------------------- criteria
@dataclass(frozen=True, eq=False)
class Criterion:
    """Value of ``J = ||W F_l(P, K_s) V||_inf`` (eq. 3.5, 3.14).

    Attributes
    ----------
    value : float
        The H-infinity norm (``inf`` if the closed loop is unstable).
    peak_hz : float
        Frequency of the peak (Hz).
    freqs_hz : ndarray
        Grid on which ``sigma_max`` is given.
    sigma_max : ndarray
        Largest singular value of the weighted closed loop per frequency.
    method : str
        ``"frd"`` (per frequency, data), ``"frd-refined"`` (data from a model evaluated again
        on fine grids around the peaks), ``"hinf_norm"`` (state space, inferctl.lti.norms) or
        ``"unstable"``.
    stable : bool
        Internal stability of the closed loop (state-space evaluation only; ``True`` for data).
    """

    value: float
    peak_hz: float
    freqs_hz: NDArray[np.float64]
    sigma_max: NDArray[np.float64]
    method: str
    stable: bool = True


def _sigma(data: NDArray[np.complex128]) -> NDArray[np.float64]:
    return np.asarray(np.linalg.svd(data, compute_uv=False)[:, 0], dtype=float)


def _default_omega(tb: TimeBase) -> NDArray[np.float64]:
    hi = tb.nyquist_rad_s * (1 - 1e-9) if isinstance(tb, Discrete) else 2 * np.pi * 1e4
    return np.geomspace(2 * np.pi * 0.01, hi, 3000)


def _norm_ss(cl: control.StateSpace, omega: NDArray[np.float64]) -> tuple[float, float, str, NDArray]:
    """Exact H-infinity norm (Thm 3.1, :func:`inferctl.lti.norms.hinf_norm`) and sigma_max on a grid."""
    sig = _sigma(np.asarray(FrequencyResponse.from_system(cl, omega).data))
    res = hinf_norm(cl)
    return float(res.value), float(res.peak_hz), "hinf_norm", sig


def _criterion_ss(cl: control.StateSpace, omega: NDArray | None) -> Criterion:
    tb = timebase_of(cl)
    om = _default_omega(tb) if omega is None else np.asarray(omega, dtype=float)
    st = stability_of_matrix(ss_data(cl)[0], tb, margin=1e-9)
    if not st.stable:
        nan_sig = np.full(om.size, np.inf)
        return Criterion(float("inf"), float("nan"), om / (2 * np.pi), nan_sig, "unstable", False)
    val, pk, method, sig = _norm_ss(cl, om)
    return Criterion(val, pk, om / (2 * np.pi), sig, method, True)


def _frd_parts(G: FrequencyResponse, K: control.LTI | FrequencyResponse) -> tuple[NDArray, ...]:
    if G.shape != (2, 1):
        raise ShapeError(f"G must be the 2x1 FRF [Gz; Gy], got shape {G.shape}")
    gz, gy = G.data[:, 0, 0], G.data[:, 1, 0]
    if isinstance(K, FrequencyResponse):
        G.at_grid_of(K)
        kd = K.data
    else:
        kd = np.asarray(FrequencyResponse.from_system(as_ss(K, "K"), G.omega_rad_s).data)
    if kd.shape[1] != 1 or kd.shape[2] not in (1, 2):
        raise ShapeError(f"K must be SISO or 1x2, got {kd.shape[1:]}")
    k1, k2 = (kd[:, 0, 0], kd[:, 0, 0]) if kd.shape[2] == 1 else (kd[:, 0, 0], kd[:, 0, 1])
    return gz, gy, k1, k2


def _frd_setup(G: FrequencyResponse, K: object, weights: Weights) -> tuple[NDArray, ...]:
    keep = G.omega_rad_s > 0
    if not np.all(keep):
        G = G.sel()
        G = FrequencyResponse(G.omega_rad_s[keep], G.data[keep], G.outputs, G.inputs, G.timebase)
        if isinstance(K, FrequencyResponse):
            K = FrequencyResponse(K.omega_rad_s[keep], K.data[keep], K.outputs, K.inputs, K.timebase)
    gz, gy, k1, k2 = _frd_parts(G, K)
    ts = _ts(G.timebase)
    w1 = weights.w1_freqresp(G.omega_rad_s, ts)
    tr = weights.tr_freqresp(G.omega_rad_s, ts)
    return G.omega_rad_s, gz, gy, k1, k2, w1, tr


def _criterion_from_data(om: NDArray, data: NDArray) -> Criterion:
    sig = _sigma(data)
    k = int(np.argmax(sig))
    return Criterion(float(sig[k]), float(om[k] / (2 * np.pi)), om / (2 * np.pi), sig, "frd", True)


def J4(
    G: control.LTI | FrequencyResponse,
    K: control.LTI | FrequencyResponse | None,
    weights: Weights,
    *,
    K_s: control.LTI | None = None,
    omega_rad_s: NDArray[np.float64] | None = None,
) -> Criterion:
    """Four-block criterion ``||F_l(P4, K_s)||_inf`` (eq. 3.2, 3.5) with ``K_s = W1^{-1} K``.

    Parameters
    ----------
    G : control.StateSpace or FrequencyResponse
        ``[Gz; Gy]`` (model: 2x1 or ``Gy`` alone; data: the 2x1 FRF, only ``Gy`` is used).
    K : control.LTI or FrequencyResponse or None
        Final SISO controller ``K = W1 K_s``.
    weights : Weights
        Only ``W1`` enters.
    K_s : control.LTI, optional
        Shaped controller; avoids forming ``W1^{-1} K`` (state-space path only).
    omega_rad_s : ndarray, optional
        Grid for the reported ``sigma_max`` (state-space path).

    Returns
    -------
    Criterion
        On data: the per-frequency maximum singular value of
        ``[Gy W1; 1] S [K/W1  1]``, ``S = 1/(1 + K Gy)`` (frequency 0 excluded).

    Raises
    ------
    DataError
        If neither ``K`` nor ``K_s`` is given (or ``K`` is missing on data).
    ShapeError
        If ``K`` is not SISO.
    """
    if isinstance(G, FrequencyResponse):
        if K is None:
            raise DataError("J4 on data needs the final controller K")
        om, _gz, gy, k1, _k2, w1, _tr = _frd_setup(G, K, weights)
        s = 1.0 / (1.0 + k1 * gy)
        ks = k1 / w1
        data = np.empty((om.size, 2, 2), dtype=complex)
        data[:, 0, 0] = gy * w1 * s * ks
        data[:, 0, 1] = gy * w1 * s
        data[:, 1, 0] = s * ks
        data[:, 1, 1] = s
        return _criterion_from_data(om, data)
    P = four_block_plant(G, weights)
    Ks = as_ss(K_s, "K_s", P.sys.dt) if K_s is not None else shaped_controller(K, weights)
    if Ks.ninputs != 1:
        raise ShapeError("the four-block problem needs a SISO controller")
    return _criterion_ss(_closed(P, Ks), omega_rad_s)


def J9(
    G: control.LTI | FrequencyResponse,
    K: control.LTI | FrequencyResponse | None,
    weights: Weights,
    *,
    K_s: control.LTI | None = None,
    omega_rad_s: NDArray[np.float64] | None = None,
) -> Criterion:
    """Nine-block inferential criterion ``||W F_l(P9, K_s) V||_inf`` (eq. 3.13, 3.14).

    ``K`` (final, ``K = W1 K_s``) may be SISO (``K1 = K2 = K``) or 1x2 ``[K1 K2]`` with inputs
    ``[r_z, e_y]``.  On data (``G`` a 2x1 FRF, ``K`` data on the same grid or a model), the
    per-frequency formula (3.13) on the shaped plant (4.20) is used::

        W ( [alpha Gz W1; Gy W1; 1] S [K1/W1  K2/W1  1] - diag(alpha Tr, 0, 0) ) V,
        S = 1/(1 + K2 Gy).

    Parameters
    ----------
    G : control.StateSpace or FrequencyResponse
        ``[Gz; Gy]`` (2x1 model or FRF).
    K : control.LTI or FrequencyResponse or None
        Final controller ``K = W1 K_s``, SISO or 1x2.
    weights : Weights
        ``W1``, ``alpha``, ``Tr``, ``beta1``, ``beta2``.
    K_s : control.LTI, optional
        Shaped controller (state-space path only).
    omega_rad_s : ndarray, optional
        Grid for the reported ``sigma_max`` (state-space path).

    Returns
    -------
    Criterion
        Value, peak and ``sigma_max`` over the grid.

    Raises
    ------
    DataError
        If neither ``K`` nor ``K_s`` is given (or ``K`` is missing on data).
    """
    if isinstance(G, FrequencyResponse):
        if K is None:
            raise DataError("J9 on data needs the final controller K")
        om, gz, gy, k1, k2, w1, tr = _frd_setup(G, K, weights)
        a = weights.alpha
        s = 1.0 / (1.0 + k2 * gy)
        left = np.stack([a * gz * w1, gy * w1, np.ones_like(gy)], axis=1)  # (n, 3)
        right = np.stack([k1 / w1, k2 / w1, np.ones_like(gy)], axis=1)
        data = left[:, :, None] * (s[:, None, None] * right[:, None, :])
        data[:, 0, 0] -= a * tr
        data = weights.W_matrix()[None] @ data @ weights.V_matrix()[None]
        if weights.tracking is not None:  # tracking criterion (inferctl.design.tracking)
            if weights.tracking.kappa is None:
                raise DataError("J9 on data with the tracking criterion needs weights.tracking.kappa "
                                "(the design model's Gy(0)/Gz(0)); set it with TrackingSpec.with_kappa")
            data[:, 1, 0] -= weights.tracking.kappa * tr * weights.beta1  # y - kappa Tr r_z
            data[:, :, 0] *= weights.wr_freqresp(om, _ts(G.timebase))[:, None]  # r_z through W_r
        return _criterion_from_data(om, data)
    P = nine_block_plant(G, weights)
    Ks = _ks_12(K, K_s, weights, P.sys.dt)
    return _criterion_ss(_closed(P, Ks), omega_rad_s)
