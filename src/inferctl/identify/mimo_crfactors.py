"""MIMO control-relevant coprime factors from the MIMO closed-loop FRF (eq. (4.4)-(4.8), issue 20).

For ``m`` inputs, ``p`` measured outputs ``y`` and ``q`` performance outputs ``z`` with the
experimental controller ``K`` (``m x p``, ``u = -K y + r_u``; the experiment's ``u = K (r_y -
y) + r_u``), an optional ``K1`` (``m x q``, default 0) and constant weights ``V3`` (``q x q``),
``V2`` (``p x p``), ``V1`` (``m x m``), the row of Sec. 4.3 is

    H = [K1 V3, K V2, V1]                (m x (q + p + m)),

with the co-inner LCF ``H = De^{-1} [Ne3, Ne2, Ne1]`` (Def. 4.3, :func:`~inferctl.lti.coprime.
coinner_lcf`, which is MIMO).  ``Ne2 = De K V2`` gives ``De + Ne2 V2^{-1} Gy = De (I + K Gy)``
and eq. (4.8) with matrices::

    [Nz; Ny; D] = [Gz; Gy; I] (De + Ne2 V2^{-1} Gy)^{-1} = T De^{-1},
    T = [Gz; Gy; I] (I + K Gy)^{-1}       (the MIMO closed loop r_u -> [z; y; u]),

so the factors follow from :class:`~inferctl.experiment.mimo_frf.MimoClosedLoopFRF` and ``De``
alone, with the exact (linear) covariance ``Cov(vec F) = (I kron De^{-T}) Cov(vec T) (I kron
De^{-T})^H`` of :func:`~inferctl.identify.crfactors.control_relevant_factors` (reused: its
shapes were MIMO-ready).  Because ``[Ne3, Ne2, Ne1]`` is co-inner, the criterion (4.5) equals
(4.7), i.e. ``||W (F0 - F_hat)||_inf`` (4.9) for any ``m``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import ShapeError
from inferctl.identify.crfactors import CRFactors, control_relevant_factors
from inferctl.lti.coprime import LeftCoprime, coinner_lcf
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.ssops import ss_data

__all__ = ["MimoCRSetup", "mimo_control_relevant_factors", "mimo_controller_row"]


def _square(V: ArrayLike | None, n: int, name: str) -> NDArray[np.float64]:
    if V is None:
        return np.eye(n)
    Va = np.atleast_2d(as_array(V, name))
    if Va.shape == (1, 1):
        return float(Va[0, 0]) * np.eye(n)
    if Va.ndim == 2 and Va.shape[0] == 1 and Va.shape[1] == n:
        return np.diag(Va[0])
    if Va.shape != (n, n):
        raise ShapeError(f"{name} must be a scalar, a diagonal of length {n} or {n}x{n}, got "
                         f"{Va.shape}")
    return Va


def mimo_controller_row(K: control.LTI, n_z: int, *, V1: ArrayLike | None = None,
                        V2: ArrayLike | None = None, K1: control.LTI | None = None,
                        V3: ArrayLike | None = None) -> control.StateSpace:
    """Return ``H = [K1 V3, K V2, V1]`` (Sec. 4.3) for a MIMO controller, inputs ``[r_z, r_y, r_u]``.

    Parameters
    ----------
    K : control.LTI
        ``m x p`` controller on the measured outputs.
    n_z : int
        Number of performance outputs ``q`` (``>= 0``).
    V1, V2, V3 : array_like, optional
        Constant weights (scalar, diagonal or matrix; ``m x m``, ``p x p``, ``q x q``; identity).
    K1 : control.LTI, optional
        ``m x q`` controller on ``r_z`` (default 0: the loop feeds back ``y`` only).

    Returns
    -------
    control.StateSpace
        ``m`` outputs, ``q + p + m`` inputs; states of ``K`` (then ``K1``).

    Raises
    ------
    ShapeError
        For weights or a ``K1`` whose shapes do not fit ``K``.
    """
    Ak, Bk, Ck, Dk = ss_data(control.ss(K))
    m, p = Dk.shape
    q = int(n_z)
    V1a, V2a, V3a = _square(V1, m, "V1"), _square(V2, p, "V2"), _square(V3, q, "V3")
    nk = Ak.shape[0]
    if K1 is None:
        A1, B1, C1, D1 = np.zeros((0, 0)), np.zeros((0, q)), np.zeros((m, 0)), np.zeros((m, q))
    else:
        A1, B1, C1, D1 = ss_data(control.ss(K1))
        if D1.shape != (m, q):
            raise ShapeError(f"K1 must be {m}x{q} (u from r_z), got {D1.shape}")
    n1 = A1.shape[0]
    A = np.zeros((nk + n1, nk + n1))
    A[:nk, :nk], A[nk:, nk:] = Ak, A1
    B = np.zeros((nk + n1, q + p + m))
    B[nk:, :q] = B1 @ V3a
    B[:nk, q : q + p] = Bk @ V2a
    C = np.hstack([Ck, C1])
    D = np.hstack([D1 @ V3a, Dk @ V2a, V1a])
    names = [f"r_z{i}" for i in range(q)] + [f"r_y{i}" for i in range(p)] + [f"r_u{i}" for i in range(m)]
    return control.ss(A, B, C, D, K.dt, inputs=names, outputs=[f"h{i}" for i in range(m)])


@dataclass(frozen=True, eq=False)
class MimoCRSetup:
    """The coordinates of the MIMO control-relevant fit: factors, ``De``, ``Ne2``, weights.

    Attributes
    ----------
    factors : CRFactors
        ``[Nz; Ny; D] = T De^{-1}`` (``(q + p + m) x m``) with covariance and the weight ``W``.
    De : FrequencyResponse
        ``m x m`` denominator of the co-inner LCF on the grid.
    Ne2 : FrequencyResponse
        ``m x p`` block of the numerator on the grid.
    V2 : ndarray, shape (p, p)
        The weight on ``r_y``.
    lcf : LeftCoprime
        The factorization in state space.
    K : control.StateSpace
        The experimental controller.
    n_z, n_y, n_u : int
        ``q``, ``p``, ``m``.
    """

    factors: CRFactors
    De: FrequencyResponse
    Ne2: FrequencyResponse
    V2: NDArray[np.float64]
    lcf: LeftCoprime
    K: control.StateSpace
    n_z: int
    n_y: int
    n_u: int


def mimo_control_relevant_factors(
    closed_loop: FrequencyResponse, K: control.LTI, n_z: int, *, V1: ArrayLike | None = None,
    V2: ArrayLike | None = None, K1: control.LTI | None = None, V3: ArrayLike | None = None,
    W: ArrayLike | None = None,
) -> MimoCRSetup:
    """Control-relevant coprime factors of MIMO closed-loop data (eq. (4.8)) with covariance.

    Parameters
    ----------
    closed_loop : FrequencyResponse
        ``r_u -> [z; y; u]``, shape ``(F, q + p + m, m)`` (e.g.
        ``MimoClosedLoopFRF.closed_loop``), covariance propagated if present.
    K : control.LTI
        ``m x p`` experimental controller (same time base).
    n_z : int
        ``q``: the leading rows of ``closed_loop`` that are performance outputs.
    V1, V2, K1, V3 : optional
        As :func:`mimo_controller_row`.
    W : array_like, optional
        Output weight of eq. (4.9), ``(q + p + m)`` square or its diagonal (identity).

    Returns
    -------
    MimoCRSetup

    Raises
    ------
    ShapeError
        If ``K`` does not map the ``p`` measured rows to the ``m`` inputs.
    """
    Kss = control.ss(K)
    n_rows, m = closed_loop.shape
    q = int(n_z)
    p = n_rows - m - q
    if Kss.noutputs != m or Kss.ninputs != p or p < 1:
        raise ShapeError(f"K must be {m}x{p} (u from y) for a closed loop of shape {closed_loop.shape} "
                         f"with {q} performance output(s); got {Kss.noutputs}x{Kss.ninputs}")
    H = mimo_controller_row(Kss, q, V1=V1, V2=V2, K1=K1, V3=V3)
    lcf = coinner_lcf(H, minimal=K1 is not None)
    resp = lcf.response(closed_loop.omega_rad_s)
    De = resp.M
    Ne2 = resp.N.sel(slice(None), list(range(q, q + p)))
    factors = control_relevant_factors(closed_loop, De, W=W, input_name=closed_loop.inputs[0])
    return MimoCRSetup(factors, De, Ne2, _square(V2, p, "V2"), lcf, Kss, q, p, m)
