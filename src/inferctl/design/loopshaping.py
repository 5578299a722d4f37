"""Normalized-coprime-factor robust stabilization / four-block loop shaping (thesis eq. (3.6), (A.24)).

For a shaped plant ``Gs = (A, B, C, D)`` the optimal level of the four-block problem (eq. (3.4),
(3.5)) is known in closed form (McFarlane & Glover 1990, Ch. 4; Glover & McFarlane 1989):

    gamma_opt = (1 - ||[N~ M~]||_H^2)^{-1/2} = sqrt(1 + rho(X Z)),          (3.6), (A.24)

where ``[N~ M~]`` is the normalized left coprime factorization of ``Gs`` and ``X``, ``Z`` are the
stabilizing solutions of the control and filter AREs of the normalized factorizations
(Skogestad & Postlethwaite 2005, Sec. 4.1.5 and 9.4.1):

    (A - B S^-1 D^T C)^T X + X (A - B S^-1 D^T C) - X B S^-1 B^T X + C^T R^-1 C = 0,
    (A - B S^-1 D^T C) Z + Z (A - B S^-1 D^T C)^T - Z C^T R^-1 C Z + B S^-1 B^T = 0,

``R = I + D D^T``, ``S = I + D^T D``.  No gamma iteration is needed.  The central controller at
``gamma > gamma_opt`` (Skogestad & Postlethwaite 2005, eq. (9.86)-(9.87) for positive feedback)
is returned with the sign of this package (``u = K y`` with the minus sign inside ``P``, so
``K = -K_SP``).  An integrator in ``Gs`` (in ``W1``) is taken as it is: stabilizability and
detectability are all the AREs need.  Discrete time: via the norm-preserving bilinear map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import AssumptionError, DataError
from inferctl.lti.bilinear import c2d_matrices, d2c_matrices, default_scale
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.norms import hankel_norm
from inferctl.lti.riccati import care_stabilizing
from inferctl.lti.ssops import ss_data
from inferctl.lti.timebase import Discrete, TimeBase, timebase_of

__all__ = ["LoopShapingResult", "loop_shaping_plant", "ncf_gamma_opt", "ncf_synthesis"]


@dataclass(frozen=True)
class LoopShapingResult:
    """Result of :func:`ncf_synthesis`.

    Attributes
    ----------
    controller : control.StateSpace
        Central controller for ``u = K y`` on the four-block plant (3.4), same time base as ``Gs``.
    gamma_opt : float
        Optimal level, eq. (3.6)/(A.24).
    gamma : float
        Level of the controller, ``factor * gamma_opt``.
    hankel_nm : float
        ``||[N~ M~]||_H`` (so ``gamma_opt = (1 - hankel_nm^2)^{-1/2}``).
    timebase : TimeBase
        Time base of ``Gs`` and the controller.
    """

    controller: control.StateSpace
    gamma_opt: float
    gamma: float
    hankel_nm: float
    timebase: TimeBase = field(repr=False)


def loop_shaping_plant(G: control.StateSpace) -> GeneralizedPlant:
    """Build the generic four-block loop-shaping plant ``[[0, G, G], [0, I, I], [I, -G, -G]]``.

    This is eq. (3.4).

    For any (MIMO) shaped plant ``G``, without weights; the thesis's weighted four-block
    problem on ``[Gz; Gy]`` is :func:`inferctl.design.problems.four_block_plant`.

    Parameters
    ----------
    G : control.StateSpace
        Shaped plant (``p`` outputs, ``m`` inputs), continuous or discrete.

    Returns
    -------
    GeneralizedPlant
        Inputs ``[w1 (p), w2 (m), u (m)]``, outputs ``[z1 (p), z2 (m), y (p)]``; a minimal
        realization (the states of ``G`` once), so ``F_l(P, K) = [G; I] (I + K G)^{-1} [K I]``.
    """
    A, B, C, D = ss_data(G)
    n, p, m = A.shape[0], C.shape[0], B.shape[1]
    B1 = np.hstack([np.zeros((n, p)), B])
    C1 = np.vstack([C, np.zeros((m, n))])
    D11 = np.block([[np.zeros((p, p)), D], [np.zeros((m, p)), np.eye(m)]])
    D12 = np.vstack([D, np.eye(m)])
    D21 = np.hstack([np.eye(p), -D])
    return GeneralizedPlant.from_blocks(A, B1, B, C1, -C, D11, D12, D21, -D, dt=G.dt)


def _ncf_continuous(A: NDArray, B: NDArray, C: NDArray, D: NDArray) -> tuple[NDArray, NDArray]:
    p, m = D.shape
    S = np.eye(m) + D.T @ D
    R = np.eye(p) + D @ D.T
    At = A - B @ np.linalg.solve(S, D.T @ C)
    BSB = B @ np.linalg.solve(S, B.T)
    CRC = C.T @ np.linalg.solve(R, C)
    rx = care_stabilizing(At, BSB, CRC)
    if not rx.ok:
        raise AssumptionError("stabilizable", "normalized-coprime-factor control ARE has no "
                              f"stabilizing solution ({rx.reason}): (A, B) of the shaped plant is "
                              "not stabilizable or has hidden modes on the imaginary axis")
    rz = care_stabilizing(At.T, CRC, BSB)
    if not rz.ok:
        raise AssumptionError("detectable", "normalized-coprime-factor filter ARE has no "
                              f"stabilizing solution ({rz.reason}): (C, A) of the shaped plant is "
                              "not detectable or has hidden modes on the imaginary axis")
    assert rx.X is not None and rz.X is not None
    return rx.X, rz.X


def _continuous_equivalent(Gs: control.StateSpace) -> tuple[NDArray, NDArray, NDArray, NDArray, TimeBase,
                                               float | None]:
    if not isinstance(Gs, control.StateSpace):
        raise DataError(f"shaped plant must be a control.StateSpace, got {type(Gs).__name__}")
    A, B, C, D = ss_data(Gs)
    tb = timebase_of(Gs)
    a = None
    if isinstance(tb, Discrete):
        a = default_scale(tb.ts_s)
        A, B, C, D = d2c_matrices(A, B, C, D, a)
    return A, B, C, D, tb, a


def ncf_gamma_opt(Gs: control.StateSpace) -> float:
    """Optimal four-block / NCF robust stabilization level ``sqrt(1 + rho(X Z))`` (eq. (3.6)).

    Parameters
    ----------
    Gs : control.StateSpace
        Shaped plant, continuous or discrete.

    Returns
    -------
    float
        ``gamma_opt``.

    Raises
    ------
    AssumptionError
        If the shaped plant is not stabilizable or detectable.
    """
    A, B, C, D, _, _ = _continuous_equivalent(Gs)
    X, Z = _ncf_continuous(A, B, C, D)
    return math.sqrt(1.0 + float(np.max(np.abs(np.linalg.eigvals(X @ Z)))) if A.size else 1.0)


def ncf_synthesis(Gs: control.StateSpace, *, factor: float = 1.0) -> LoopShapingResult:
    """Exact ``gamma_opt`` and McFarlane-Glover central controller for the shaped plant ``Gs``.

    Parameters
    ----------
    Gs : control.StateSpace
        Shaped plant ``W2 G W1`` (eq. (4.18)), continuous or discrete; integrators allowed.
    factor : float
        ``gamma = factor * gamma_opt``; ``factor = 1`` is taken as ``1 + 1e-6`` because the
        central controller formula is singular at the optimum (``L = (1 - gamma^2) I + X Z``).
        ``1.05-1.2`` gives better conditioned controllers.

    Returns
    -------
    LoopShapingResult
        Controller, ``gamma_opt``, ``gamma`` and ``||[N~ M~]||_H``.

    Raises
    ------
    DataError
        If ``factor < 1``.
    AssumptionError
        If the shaped plant is not stabilizable or detectable.
    """
    if not (math.isfinite(factor) and factor >= 1.0):
        raise DataError(f"factor must be >= 1, got {factor!r}")
    A, B, C, D, tb, a = _continuous_equivalent(Gs)
    n = A.shape[0]
    X, Z = _ncf_continuous(A, B, C, D)
    rho = float(np.max(np.abs(np.linalg.eigvals(X @ Z)))) if n else 0.0
    gamma_opt = math.sqrt(1.0 + rho)
    gamma = gamma_opt * max(factor, 1.0 + 1e-6)
    g2 = gamma * gamma
    m = B.shape[1]
    S = np.eye(m) + D.T @ D
    F = -np.linalg.solve(S, D.T @ C + B.T @ X)
    L = (1.0 - g2) * np.eye(n) + X @ Z
    LtiZC = np.linalg.solve(L.T, Z @ C.T) * g2
    Ak = A + B @ F + LtiZC @ (C + D @ F)
    Bk = LtiZC
    Ck = -(B.T @ X)  # K = -K_SP: S&P's controller is for positive feedback
    Dk = D.T.copy()
    if a is not None:
        assert isinstance(tb, Discrete)
        Ak, Bk, Ck, Dk = c2d_matrices(Ak, Bk, Ck, Dk, a)
    K = control.ss(Ak, Bk, Ck, Dk, tb.to_control_dt())
    # Hankel norm of [N~ M~], eq. (3.6): computed on the continuous equivalent (it is preserved)
    p = C.shape[0]
    R = np.eye(p) + D @ D.T
    H = -np.linalg.solve(R.T, (B @ D.T + Z @ C.T).T).T
    NM = control.ss(A + H @ C, np.hstack([B + H @ D, H]), C, np.hstack([D, np.eye(p)]), 0)
    w, V = np.linalg.eigh(R)
    NM = control.ss(NM.A, NM.B, V @ np.diag(w**-0.5) @ V.T @ np.asarray(NM.C), NM.D, 0)
    h = hankel_norm(NM) if n else 0.0
    return LoopShapingResult(K, gamma_opt, gamma, h, tb)
