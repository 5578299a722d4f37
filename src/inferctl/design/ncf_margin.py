"""Normalized coprime factor (Vinnicombe) stability margin ``b(P, K)`` of a feedback loop.

For a plant ``P`` (``m`` inputs, ``p`` outputs) in *negative* feedback with a controller ``K``
(``u = -K y`` plus external signals), the four-block transfer function from the disturbances
``(w1, w2)`` at the plant output and input to the signals ``(e, K e)`` is

    T(P, K) = [I; K] (I + P K)^{-1} [I, P],

and the margin is ``b(P, K) = 1 / ||T(P, K)||_inf`` if the loop is internally stable, else ``0``
(Vinnicombe 2001, Sec. 3.1; McFarlane & Glover 1990; thesis Sec. 3.2.3 and eq. (3.5): the
four-block criterion of the thesis is ``||T||_inf`` with ``K`` in this sign).  ``K`` stabilizes
every plant within gap ``b(P, K)`` of ``P`` (normalized coprime factor or nu-gap uncertainty).
``0 <= b <= 1``; ``b = 1 / gamma_opt`` for the optimal loop-shaping controller of thesis eq. (3.6).

The *positive* feedback convention of Vinnicombe's book (``u = K y``) is ``sign="positive"``:
``b = 1 / ||[I; K] (I - P K)^{-1} [I, P]||_inf``, i.e. the margin of ``-K`` in negative feedback.
Controllers from this package's loop-shaping and four-block designs are for negative feedback on
the plant (``K = -K_SP``, :mod:`inferctl.design.loopshaping`), like MATLAB's and
RobustAndOptimalControl.jl's ``ncfmargin``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError, ShapeError
from inferctl.lti.norms import hinf_norm
from inferctl.lti.ssops import as_statespace, make_ss, require_same_timebase, ss_data

__all__ = ["NcfMargin", "four_block_loop", "ncf_margin"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class NcfMargin:
    """Result of :func:`ncf_margin`.

    Attributes
    ----------
    margin : float
        ``b(P, K)`` in ``[0, 1]`` (dimensionless); ``0`` if the loop is not internally stable.
    closed_loop_norm : float
        ``||[I; K] (I + P K)^{-1} [I, P]||_inf`` (``inf`` if unstable), ``= 1 / margin``.
    peak_omega_rad_s : float
        Frequency in rad/s where the margin is attained (``nan`` if unstable).
    peak_hz : float
        The same in Hz.
    stable : bool
        True if the feedback loop is internally stable.
    """

    margin: float
    closed_loop_norm: float
    peak_omega_rad_s: float
    peak_hz: float
    stable: bool


def four_block_loop(P: object, K: object, *, sign: Literal["negative", "positive"] = "negative"
                    ) -> control.StateSpace:
    """State-space realization of ``[I; K] (I + P K)^{-1} [I, P]`` (``sign="negative"``).

    Parameters
    ----------
    P : control.StateSpace or control.TransferFunction
        Plant, ``p x m``.
    K : control.StateSpace or control.TransferFunction
        Controller, ``m x p``, same time base as ``P`` (a static gain may have none).
    sign : {"negative", "positive"}
        Feedback convention of ``K`` (``"positive"``: ``(I - P K)^{-1}``).

    Returns
    -------
    control.StateSpace
        Inputs ``[w1 (p); w2 (m)]`` (disturbances at the plant output and input), outputs
        ``[e (p); K e (m)]``, states ``[x_P; x_K]``; its ``A`` is the closed-loop state matrix.

    Raises
    ------
    ShapeError
        If the sizes of ``P`` and ``K`` do not match.
    DataError
        If the time bases differ or the loop is ill-posed (``I + D_P D_K`` singular).
    """
    Pss, Kss = as_statespace(P, "P"), as_statespace(K, "K")
    Ap, Bp, Cp, Dp = ss_data(Pss)
    Ak, Bk, Ck, Dk = ss_data(Kss)
    p, m = Dp.shape
    if Dk.shape != (m, p):
        raise ShapeError(f"K must be {m}x{p} (inputs of P x outputs of P) for P {p}x{m}, got "
                         f"{Dk.shape[0]}x{Dk.shape[1]}")
    tb = Pss if Kss.nstates == 0 else Kss
    timebase = require_same_timebase(Pss, tb, "ncf_margin(P, K)")
    if sign == "positive":
        Ck, Dk = -Ck, -Dk
    elif sign != "negative":
        raise DataError(f"sign must be 'negative' or 'positive', got {sign!r}")
    M = np.eye(p) + Dp @ Dk
    if np.linalg.cond(M) > 1e12:
        raise DataError("feedback loop is ill-posed: I + D_P D_K is singular; make P or K "
                        "strictly proper")
    F = np.linalg.inv(M)
    np_, nk = Ap.shape[0], Ak.shape[0]
    # e = F (w1 + Cp xp - Dp Ck xk + Dp w2);  v = w2 - Ck xk - Dk e  (plant input)
    Ex = np.hstack([F @ Cp, -F @ Dp @ Ck])
    Ew = np.hstack([F, F @ Dp])
    Vx = np.hstack([np.zeros((m, np_)), -Ck]) - Dk @ Ex
    Vw = np.hstack([np.zeros((m, p)), np.eye(m)]) - Dk @ Ew
    A = np.block([[Ap, np.zeros((np_, nk))], [np.zeros((nk, np_)), Ak]]) + np.vstack([Bp @ Vx, Bk @ Ex])
    B = np.vstack([Bp @ Vw, Bk @ Ew])
    C = np.vstack([Ex, np.hstack([np.zeros((m, np_)), Ck]) + Dk @ Ex])
    D = np.vstack([Ew, Dk @ Ew])
    return make_ss(A, B, C, D, timebase)


def ncf_margin(P: object, K: object, *, sign: Literal["negative", "positive"] = "negative",
               rtol: float = 1e-10) -> NcfMargin:
    """Return the normalized coprime factor stability margin ``b(P, K)`` (Vinnicombe).

    Parameters
    ----------
    P : control.StateSpace or control.TransferFunction
        Plant, ``p x m``.
    K : control.StateSpace or control.TransferFunction
        Controller, ``m x p``, same time base (discrete: sampling time in s).
    sign : {"negative", "positive"}
        Feedback convention: ``"negative"`` (default) for ``(I + P K)^{-1}`` as in MATLAB and
        RobustAndOptimalControl.jl's ``ncfmargin``; ``"positive"`` for Vinnicombe's ``(I - P K)^{-1}``.
    rtol : float
        Relative tolerance of the H-infinity norm.

    Returns
    -------
    NcfMargin
        ``margin = 1 / ||[I; K] (I + P K)^{-1} [I, P]||_inf`` (0 if unstable), the norm, the
        frequency in rad/s and Hz where it is attained, and the stability flag.

    Raises
    ------
    ShapeError
        If the sizes of ``P`` and ``K`` do not match.
    DataError
        If the time bases differ or the loop is ill-posed.

    Examples
    --------
    >>> import control
    >>> r = ncf_margin(control.tf([4], [1, -1e-3]), control.tf([1], [1]))  # unstable plant, K = 1
    >>> round(r.margin, 4), r.stable      # (4 - 1e-3) / sqrt(2 (16 + 1e-6)) at omega = 0
    (0.7069, True)
    """
    T = four_block_loop(P, K, sign=sign)
    res = hinf_norm(T, rtol=rtol)
    if not res.stable:
        return NcfMargin(0.0, math.inf, math.nan, math.nan, False)
    return NcfMargin(1.0 / res.value, res.value, res.peak_omega_rad_s, res.peak_hz, True)
