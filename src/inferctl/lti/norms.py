"""System norms: H-infinity (thesis Thm 3.1), L-infinity, H2 and Hankel; continuous and discrete.

The H-infinity norm is the L-infinity norm of a stable system; both are computed by the
level-set method of :mod:`inferctl.lti.linf` (Boyd, Balakrishnan & Kabamba 1989; Bruinsma &
Steinbuch 1990): ``gamma`` is a singular value of ``G(j omega)`` iff ``j omega`` is an
eigenvalue of the Hamiltonian (3.3).  A lower bound polished at the poles' resonance
frequencies (lightly damped modes, damping ``1e-4``, are not missed) is certified by one
Hamiltonian at ``(1 + 2 rtol)`` times it, solved by Van Loan's square-reduced method
(:mod:`inferctl.lti.hamiltonian`); see ``docs/norms.md``.  Discrete-time systems are mapped to
continuous time by the norm-preserving bilinear map (:mod:`inferctl.lti.bilinear`), and the
peak frequency is mapped back.
"""

from __future__ import annotations

import math
from typing import Literal

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import AssumptionError
from inferctl.lti.linf import NormResult, linf_norm, norm_of_matrices
from inferctl.lti.smith import hankel_singular_values
from inferctl.lti.ssops import as_statespace, gramians, ss_data
from inferctl.lti.timebase import Continuous, Discrete, TimeBase, timebase_of

__all__ = [
    "NormResult",
    "h2_norm",
    "hankel_norm",
    "hinf_norm",
    "is_stable",
    "linf_norm",
]

_STAB_RTOL = 1e-12


def is_stable(A: NDArray, timebase: TimeBase | None = None) -> bool:
    """Return True if all eigenvalues of ``A`` are strictly stable.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix.
    timebase : TimeBase, optional
        ``Discrete``: open unit disc (margin ``1e-12``); otherwise the open left half plane
        (margin ``1e-12 max(1, |lambda|)`` in rad/s).

    Returns
    -------
    bool
        True for an empty ``A``.
    """
    if A.shape[0] == 0:
        return True
    ev = np.linalg.eigvals(A)
    if isinstance(timebase, Discrete):
        return bool(np.all(np.abs(ev) < 1.0 - _STAB_RTOL))
    return bool(np.all(ev.real < -_STAB_RTOL * np.maximum(1.0, np.abs(ev))))


def hinf_norm(
    sys: control.StateSpace,
    *,
    rtol: float = 1e-10,
    max_iter: int = 50,
    unstable: Literal["inf", "raise"] = "inf",
) -> NormResult:
    """H-infinity norm of a continuous or discrete state-space system (thesis Thm 3.1).

    Parameters
    ----------
    sys : control.StateSpace
        System (or anything :func:`control.ss` accepts); discrete time needs an explicit
        sampling time in s.
    rtol : float
        Relative tolerance of the level-set iteration (the value is within ``rtol`` of the
        supremum of ``sigma_max``).
    max_iter : int
        Bound on the Hamiltonian level tests (1-2 are typical).
    unstable : {"inf", "raise"}
        For an unstable ``A``: return ``value = inf`` with ``stable = False``, or raise.
        (:func:`linf_norm` gives the finite L-infinity norm of an unstable system.)

    Returns
    -------
    NormResult
        Norm (dimensionless gain, in the units of ``y`` per unit of ``u``), peak frequency in
        rad/s and Hz (``inf`` if attained at infinite frequency in continuous time, the Nyquist
        frequency ``pi / ts_s`` in discrete time), stability flag, Hamiltonian tests used.

    Raises
    ------
    AssumptionError
        ``condition="stable"``, if ``unstable="raise"`` and ``A`` is not stable.
    ConvergenceError
        If the iteration did not converge in ``max_iter`` steps (never seen in practice).

    Examples
    --------
    >>> import control
    >>> G = control.tf([1], [1, 0.2, 1])        # zeta = 0.1: peak 1/(2 zeta sqrt(1 - zeta^2))
    >>> r = hinf_norm(G)
    >>> round(r.value, 10), round(r.peak_omega_rad_s, 6)   # at sqrt(1 - 2 zeta^2) rad/s
    (5.0251890763, 0.989949)
    """
    ss = as_statespace(sys)
    A, B, C, D = ss_data(ss)
    tb = timebase_of(ss)
    res = norm_of_matrices(A, B, C, D, tb, rtol=rtol, max_iter=max_iter, require_stable=True)
    if not res.stable and unstable == "raise":
        ev = np.linalg.eigvals(A)
        worst = ev[np.argmax(np.abs(ev) if isinstance(tb, Discrete) else ev.real)]
        raise AssumptionError(
            "stable", f"system is not stable (pole {worst:.6g}); its H-infinity norm is infinite"
        )
    return res


def h2_norm(sys: control.StateSpace) -> float:
    """H2 norm from the controllability Gramian: ``sqrt(trace(C Wc C^T (+ D D^T)))``.

    Parameters
    ----------
    sys : control.StateSpace
        System (or anything :func:`control.ss` accepts), continuous or discrete.

    Returns
    -------
    float
        ``||G||_2``: in continuous time the root of the integral of ``||G(j omega)||_F^2``
        over omega in rad/s divided by ``2 pi``; in discrete time the root of the sum of the
        squared Markov parameters (``D`` included).  ``inf`` for an unstable system or a
        continuous one with ``D != 0``.

    Examples
    --------
    >>> import control
    >>> round(h2_norm(control.tf([1], [1, 3])), 12)    # 1/(s + a): sqrt(1 / (2 a))
    0.408248290464
    """
    sys = as_statespace(sys)
    A, _, C, D = ss_data(sys)
    tb = timebase_of(sys)
    if not is_stable(A, tb):
        return math.inf
    if isinstance(tb, Continuous) and np.any(D != 0):
        return math.inf
    if A.shape[0] == 0:
        return float(np.linalg.norm(D)) if isinstance(tb, Discrete) else 0.0
    Wc, _ = gramians(sys)
    val = np.trace(C @ Wc @ C.T)
    if isinstance(tb, Discrete):
        val += np.sum(D * D)
    return float(np.sqrt(max(val, 0.0)))


def hankel_norm(sys: control.StateSpace) -> float:
    """Hankel norm (largest Hankel singular value) of a stable system.

    Parameters
    ----------
    sys : control.StateSpace
        Stable system, continuous or discrete.

    Returns
    -------
    float
        ``||G||_H`` (0 for a static gain).

    Raises
    ------
    AssumptionError
        ``"stable"`` if the system is not stable.
    """
    hsv = hankel_singular_values(sys)
    return float(hsv[0]) if hsv.size else 0.0
