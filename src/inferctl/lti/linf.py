"""L-infinity norm of a system without poles on the stability boundary (thesis Thm 3.1).

``||G||_L-inf = sup_omega sigma_max(G(j omega))`` (continuous) or
``sup_theta sigma_max(G(exp(j theta)))`` (discrete) is finite iff ``G`` has no pole on the
imaginary axis (unit circle); for a stable system it is the H-infinity norm.  The computation is
the level-set method of Boyd, Balakrishnan & Kabamba (1989) - ``gamma > sigma_max(D)`` is a
singular value of ``G(j omega)`` iff ``j omega`` is an eigenvalue of the Hamiltonian (3.3), which
holds whenever ``A`` has no imaginary-axis eigenvalue, stable or not - in the two-step form of
Bruinsma & Steinbuch (1990), with two changes that save Hamiltonian eigenvalue problems:

1. the lower bound is polished before the first level test: candidate frequencies from the poles
   and a local zoom of the best ones (:mod:`inferctl.lti._peak`), so that on most systems the
   first Hamiltonian at ``(1 + 2 rtol) gamma_lb`` already has no imaginary eigenvalue and
   certifies the result;
2. each Hamiltonian is solved by Van Loan's square-reduced method
   (:func:`inferctl.lti.hamiltonian.hamiltonian_eigvals`): QR on an ``n x n`` matrix.

Discrete-time systems are mapped to continuous time by the norm-preserving bilinear map
(:mod:`inferctl.lti.bilinear`) and the peak frequency is mapped back.  Details: ``docs/norms.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import ConvergenceError
from inferctl.lti._peak import Model, candidates, prepare, refine, sigma_exact, sigma_modal
from inferctl.lti.bilinear import d2c_matrices, default_scale, omega_d_from_c
from inferctl.lti.hamiltonian import hamiltonian_eigvals
from inferctl.lti.ssops import as_statespace, ss_data
from inferctl.lti.timebase import Discrete, TimeBase, timebase_of

__all__ = ["NormResult", "classify_poles", "linf_norm", "norm_of_matrices", "peak_gain"]

Array = NDArray[np.float64]

#: relative distance of a pole to the stability boundary below which it counts as on it
_BOUNDARY_RTOL = 1e-12
#: |Re lambda| / ||H|| below which a Hamiltonian eigenvalue counts as imaginary
_IMAG_RTOL = 1e-9
#: safety factor on the error estimate eps ||H||^2 / |lambda| of the square-reduced eigenvalues
_SR_SAFETY = 1e4
#: up to this many states the full 2n x 2n eigenvalue problem is used (cheap; no JIT compilation)
_SR_MIN_STATES = 60


@dataclass(frozen=True)
class NormResult:
    """Peak gain of a system and where it is attained.

    Attributes
    ----------
    value : float
        The norm (``inf`` if it does not exist: an unstable system for the H-infinity norm,
        a pole on the imaginary axis / unit circle for the L-infinity norm).
    peak_omega_rad_s : float
        Frequency in rad/s where the largest singular value is attained (``inf`` for
        continuous time at ``omega -> infinity``; ``nan`` if the norm is infinite).
    peak_hz : float
        The same frequency in Hz.
    stable : bool
        False if ``A`` has an eigenvalue in the closed right half plane (outside the open unit
        disc in discrete time).
    iterations : int
        Number of Hamiltonian eigenvalue problems solved.
    """

    value: float
    peak_omega_rad_s: float
    peak_hz: float
    stable: bool
    iterations: int = 0


def _hamiltonian_blocks(mod: Model, g: float) -> tuple[Array, Array, Array]:
    """Blocks ``(Ah, G, Q)`` of the Hamiltonian (3.3) at level ``g > sigma_max(D)``."""
    A, B, C, D = mod.A, mod.B, mod.C, mod.D
    R = D.T @ D - g * g * np.eye(D.shape[1])
    S = D @ D.T - g * g * np.eye(D.shape[0])
    RiDtC = np.linalg.solve(R, D.T @ C)
    RiBt = np.linalg.solve(R, B.T)
    Ah = A - B @ RiDtC
    Gh = -g * (B @ RiBt)
    Qh = g * (C.T @ np.linalg.solve(S, C))
    return Ah, 0.5 * (Gh + Gh.T), 0.5 * (Qh + Qh.T)


def _crossings(mod: Model, g: float) -> Array:
    """Frequencies (rad/s, sorted, >= 0) where ``g`` is a singular value of ``G(j omega)``.

    The square-reduced eigenvalues are accurate to about ``eps ||H||^2 / |lambda|`` (times a
    condition number).  Whenever one of them is within ``_SR_SAFETY`` times that of the imaginary
    axis - a crossing, or a pair that rounding might have pushed off the axis - the eigenvalues
    are recomputed by LAPACK on the full ``2n x 2n`` matrix (accurate to ``eps ||H||``), so a
    crossing is neither lost nor misplaced (docs/norms.md, "square-reduced method").
    """
    Ah, Gh, Qh = _hamiltonian_blocks(mod, g)
    scale = max(float(np.max(np.sum(np.abs(Ah), axis=1) + np.sum(np.abs(Gh), axis=1))), 1.0)
    n = Ah.shape[0]
    lam = hamiltonian_eigvals(Ah, Gh, Qh) if n > _SR_MIN_STATES else np.zeros(0, dtype=complex)
    err = _SR_SAFETY * np.finfo(float).eps * scale * scale / np.maximum(np.abs(lam), 1e-300)
    if n <= _SR_MIN_STATES or np.any(np.abs(lam.real) <= np.maximum(err, _IMAG_RTOL * scale)):
        lam = np.linalg.eigvals(np.block([[Ah, Gh], [Qh, -Ah.T]]))
    on_axis = np.abs(lam.real) <= _IMAG_RTOL * scale
    return np.unique(np.abs(lam[on_axis].imag))


def _midpoints(w: Array) -> Array:
    """Test frequencies between and at consecutive crossings (geometric means, 0 handled)."""
    if w.size < 2:
        return w
    lo, hi = w[:-1], w[1:]
    mids = np.where(lo > 0, np.sqrt(lo * np.maximum(hi, lo)), 0.5 * hi)
    return np.concatenate([mids, w])


def peak_gain(A: Array, B: Array, C: Array, D: Array, *, rtol: float = 1e-10,
              max_iter: int = 50) -> tuple[float, float, int]:
    """Peak of ``sigma_max(C (j omega I - A)^{-1} B + D)`` over ``omega >= 0`` (continuous time).

    Parameters
    ----------
    A, B, C, D : ndarray
        State-space matrices; ``A`` must have no eigenvalue on the imaginary axis (not checked).
    rtol : float
        Relative tolerance: the result is within ``rtol`` of the supremum.
    max_iter : int
        Bound on the Hamiltonian level tests.

    Returns
    -------
    tuple
        ``(value, omega_rad_s, iterations)``; ``omega_rad_s = inf`` if the supremum is
        ``sigma_max(D)`` at infinite frequency.

    Raises
    ------
    ConvergenceError
        If ``max_iter`` level tests do not certify the peak.
    """
    return _peak_of_model(prepare(A, B, C, D), rtol, max_iter)


def _trivial(mod: Model) -> bool:
    return mod.A.shape[0] == 0 or not np.any(mod.B) or not np.any(mod.C)


def _peak_of_model(mod: Model, rtol: float, max_iter: int) -> tuple[float, float, int]:
    D = mod.D
    sd = float(np.linalg.norm(D, 2)) if D.size else 0.0
    if _trivial(mod):
        return sd, math.inf, 0
    w_c, h_c = candidates(mod)
    w_peak, _ = refine(mod, w_c, h_c, sigma_modal(mod, w_c))
    gamma_lb = float(sigma_exact(mod, np.array([w_peak]))[0])
    if sd >= gamma_lb:
        gamma_lb, w_peak = sd, math.inf
    if gamma_lb == 0.0:
        return 0.0, 0.0, 0
    for it in range(1, max_iter + 1):
        w = _crossings(mod, (1.0 + 2.0 * rtol) * gamma_lb)
        if w.size == 0:
            return gamma_lb, w_peak, it
        mids = _midpoints(w)
        s_m = sigma_exact(mod, mids)
        j = int(np.argmax(s_m))
        if s_m[j] <= gamma_lb * (1.0 + rtol):
            return gamma_lb, w_peak, it  # numerically near-imaginary eigenvalues only
        h = np.array([_half_width(w, float(mids[j]))])
        w_r, _ = refine(mod, mids[j : j + 1], h, s_m[j : j + 1])
        s_r = float(sigma_exact(mod, np.array([w_r]))[0])
        gamma_lb, w_peak = (s_r, w_r) if s_r > s_m[j] else (float(s_m[j]), float(mids[j]))
    raise ConvergenceError(
        f"peak_gain: level-set iteration did not converge in {max_iter} Hamiltonian tests "
        f"(lower bound {gamma_lb:.6g} at {w_peak:.6g} rad/s, rtol {rtol:g})"
    )


def _half_width(w: Array, x: float) -> float:
    """Half-width in ``log omega`` of the crossing interval that contains ``x``."""
    k = int(np.searchsorted(w, x))
    lo, hi = w[max(k - 1, 0)], w[min(k, w.size - 1)]
    span = hi / lo if lo > 0 else 2.0
    return min(max(0.5 * math.log(max(span, 1.0 + 1e-12)), 1e-9), 0.7)


def classify_poles(poles: NDArray[np.complex128], timebase: TimeBase) -> tuple[bool, bool]:
    """Return ``(stable, on_boundary)`` for the poles of a system.

    Parameters
    ----------
    poles : ndarray of complex
        Eigenvalues of ``A`` (s-plane in continuous time, z-plane in discrete time).
    timebase : TimeBase
        Continuous or discrete.

    Returns
    -------
    tuple of bool
        ``stable``: all poles strictly inside the stability region (margin ``1e-12`` relative to
        ``max(1, |lambda|)`` in continuous time, ``1e-12`` in discrete time);
        ``on_boundary``: some pole within that margin of the imaginary axis / unit circle.
    """
    if poles.size == 0:
        return True, False
    if isinstance(timebase, Discrete):
        r = np.abs(poles)
        return bool(np.all(r < 1.0 - _BOUNDARY_RTOL)), bool(np.any(np.abs(r - 1.0) <= _BOUNDARY_RTOL))
    tol = _BOUNDARY_RTOL * np.maximum(1.0, np.abs(poles))
    return bool(np.all(poles.real < -tol)), bool(np.any(np.abs(poles.real) <= tol))


def norm_of_matrices(A: Array, B: Array, C: Array, D: Array, tb: TimeBase, *, rtol: float = 1e-10,
                     max_iter: int = 50, require_stable: bool = False) -> NormResult:
    """L-infinity (or, with ``require_stable``, H-infinity) norm of ``(A, B, C, D)`` in ``tb``.

    Parameters
    ----------
    A, B, C, D : ndarray
        State-space matrices.
    tb : TimeBase
        Time base (discrete: sampling time in s).
    rtol : float
        Relative tolerance of the level-set iteration.
    max_iter : int
        Bound on the Hamiltonian level tests.
    require_stable : bool
        Report ``inf`` for an unstable system (the H-infinity norm) instead of its L-infinity norm.

    Returns
    -------
    NormResult
        Value, peak frequency (rad/s, Hz), stability flag, Hamiltonian tests used.
    """
    if isinstance(tb, Discrete):
        poles = np.asarray(np.linalg.eigvals(A), dtype=complex)
        stable, boundary = classify_poles(poles, tb)
        if boundary or (require_stable and not stable):
            return NormResult(math.inf, math.nan, math.nan, stable, 0)
        a = default_scale(tb.ts_s)
        val, wc, it = _peak_of_model(prepare(*d2c_matrices(A, B, C, D, a)), rtol, max_iter)
        w = float(omega_d_from_c(wc, tb.ts_s, a)) if math.isfinite(wc) else tb.nyquist_rad_s
        return NormResult(val, w, w / (2 * math.pi), stable, it)
    mod = prepare(A, B, C, D)
    stable, boundary = classify_poles(mod.poles, tb)
    if boundary or (require_stable and not stable):
        return NormResult(math.inf, math.nan, math.nan, stable, 0)
    val, w, it = _peak_of_model(mod, rtol, max_iter)
    return NormResult(val, w, w / (2 * math.pi), stable, it)


def linf_norm(sys: control.StateSpace, *, rtol: float = 1e-10, max_iter: int = 50) -> NormResult:
    """L-infinity norm of a continuous or discrete system, stable or not.

    Parameters
    ----------
    sys : control.StateSpace
        System (or anything :func:`control.ss` accepts); discrete time needs an explicit
        sampling time in s.
    rtol : float
        Relative tolerance of the level-set iteration.
    max_iter : int
        Bound on the Hamiltonian level tests (1-2 are typical).

    Returns
    -------
    NormResult
        ``value = sup sigma_max`` over the imaginary axis (unit circle), peak frequency in rad/s
        and Hz (rad/s up to Nyquist in discrete time), ``stable`` flag.  ``value = inf`` (peak
        ``nan``) iff a pole lies on the imaginary axis / unit circle (within ``1e-12``).

    Examples
    --------
    >>> import control
    >>> G = control.tf([1], [1, -1])        # unstable 1/(s - 1): |G(j w)| = 1/sqrt(1 + w^2)
    >>> r = linf_norm(G)
    >>> round(r.value, 12), r.peak_omega_rad_s, r.stable
    (1.0, 0.0, False)
    """
    ss = as_statespace(sys)
    return norm_of_matrices(*ss_data(ss), timebase_of(ss), rtol=rtol, max_iter=max_iter)
