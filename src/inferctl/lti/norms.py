"""System norms: H-infinity (thesis Thm 3.1), H2 and Hankel, continuous and discrete time.

The H-infinity norm uses the two-step algorithm of Bruinsma & Steinbuch (1990), which refines the
level-set test of Thm 3.1 (Boyd, Balakrishnan & Kabamba 1989): ``gamma`` is a singular value of
``G(j omega)`` iff ``j omega`` is an eigenvalue of the Hamiltonian (3.3).  Starting from a lower
bound taken at the poles' resonance frequencies (so lightly damped modes, damping ``1e-4``, are not
missed), each step sets ``gamma = (1 + 2 tol) gamma_lb``, reads the imaginary-axis eigenvalues of
the Hamiltonian, and raises ``gamma_lb`` to the largest singular value at the midpoints of the
crossing frequencies; it stops when no imaginary eigenvalue is left (quadratic convergence).
Discrete-time systems are mapped to continuous time by the norm-preserving bilinear map
(:mod:`inferctl.lti.bilinear`), and the peak frequency is mapped back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import AssumptionError, ConvergenceError
from inferctl.lti.bilinear import d2c_matrices, default_scale, omega_d_from_c
from inferctl.lti.ssops import gramians, hankel_singular_values
from inferctl.lti.timebase import Continuous, Discrete, TimeBase, timebase_of

_STAB_RTOL = 1e-12


@dataclass(frozen=True)
class NormResult:
    """H-infinity norm and where it is attained.

    Attributes
    ----------
    value : float
        ``||G||_inf`` (``inf`` for an unstable system).
    peak_omega_rad_s : float
        Frequency in rad/s where the largest singular value is attained (``inf`` for
        continuous time at ``omega -> infinity``; ``nan`` if unstable).
    peak_hz : float
        The same frequency in Hz.
    stable : bool
        False if ``A`` has an eigenvalue in the closed right half plane (outside the open unit
        disc in discrete time); the norm is then reported as infinite.
    iterations : int
        Number of Hamiltonian iterations of the Bruinsma-Steinbuch algorithm.
    """

    value: float
    peak_omega_rad_s: float
    peak_hz: float
    stable: bool
    iterations: int = 0


def _abcd(sys: control.StateSpace) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    if not isinstance(sys, control.StateSpace):
        sys = control.ss(sys)
    return (
        np.asarray(sys.A, dtype=float),
        np.asarray(sys.B, dtype=float),
        np.asarray(sys.C, dtype=float),
        np.asarray(sys.D, dtype=float),
    )


def is_stable(A: NDArray, timebase: TimeBase | None = None) -> bool:
    """Return True if all eigenvalues of ``A`` are in the open left half plane (open unit disc)."""
    if A.shape[0] == 0:
        return True
    ev = np.linalg.eigvals(A)
    if isinstance(timebase, Discrete):
        return bool(np.all(np.abs(ev) < 1.0 - _STAB_RTOL))
    return bool(np.all(ev.real < -_STAB_RTOL * np.maximum(1.0, np.abs(ev))))


class _Evaluator:
    """Frequency response ``C (j w I - A)^{-1} B + D`` for many ``w`` without a loop over ``w``.

    Uses the eigendecomposition when it is well conditioned (vectorized, O(n m p) per frequency),
    else a batched LU solve.
    """

    def __init__(self, A: NDArray, B: NDArray, C: NDArray, D: NDArray) -> None:
        self.A, self.B, self.C, self.D = A, B, C, D
        self.eig: tuple[NDArray, NDArray, NDArray] | None = None
        if A.shape[0]:
            lam, V = np.linalg.eig(A)
            if np.linalg.cond(V) < 1e6:
                self.eig = (lam, C @ V, np.linalg.solve(V, B.astype(complex)))
            self.poles = lam
        else:
            self.poles = np.zeros(0, dtype=complex)

    def __call__(self, omega: NDArray, *, exact: bool = False) -> NDArray[np.complex128]:
        omega = np.asarray(omega, dtype=float)
        n = self.A.shape[0]
        if n == 0:
            return np.broadcast_to(self.D, (omega.size, *self.D.shape)).astype(complex)
        if self.eig is not None and not exact:
            lam, CV, ViB = self.eig
            with np.errstate(divide="ignore", invalid="ignore"):
                r = 1.0 / (1j * omega[:, None] - lam[None, :])
            return np.einsum("pk,fk,km->fpm", CV, r, ViB) + self.D
        M = 1j * omega[:, None, None] * np.eye(n) - self.A
        X = np.linalg.solve(M, np.broadcast_to(self.B.astype(complex), (omega.size, *self.B.shape)))
        return self.C @ X + self.D

    def sigma_max(self, omega: NDArray, *, exact: bool = False) -> NDArray[np.float64]:
        G = self(omega, exact=exact)
        if G.shape[1] == 1 or G.shape[2] == 1:
            return np.sqrt(np.sum(np.abs(G) ** 2, axis=(1, 2)))
        return np.linalg.norm(G, ord=2, axis=(1, 2))


def _hinf_continuous(
    A: NDArray, B: NDArray, C: NDArray, D: NDArray, rtol: float, max_iter: int
) -> tuple[float, float, int]:
    """Bruinsma-Steinbuch two-step algorithm for a stable continuous system; (value, omega, iters)."""
    n = A.shape[0]
    sd = float(np.linalg.norm(D, 2)) if D.size else 0.0
    if n == 0 or not np.any(B) or not np.any(C):
        return sd, math.inf, 0
    ev = _Evaluator(A, B, C, D)
    lam = ev.poles
    # Step 1: candidate frequencies: 0, and each pole's resonance frequency
    # |lam| sqrt(1 - 2 zeta^2) (peak of a second-order section), plus |Im lam| and |lam|
    mag = np.abs(lam)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(mag > 0, -lam.real / np.where(mag > 0, mag, 1.0), 1.0)
    res = mag * np.sqrt(np.clip(1.0 - 2.0 * zeta**2, 0.0, None))
    cand = np.unique(np.concatenate([[0.0], res[res > 0], np.abs(lam.imag), mag]))
    sig = ev.sigma_max(cand)
    k = int(np.argmax(sig))
    gamma_lb, w_peak = float(sig[k]), float(cand[k])
    if sd >= gamma_lb:
        gamma_lb, w_peak = sd, math.inf
    if gamma_lb == 0.0:
        return 0.0, 0.0, 0
    Bt, Ct = B, C
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007 - bounded Hamiltonian iteration
        g = (1.0 + 2.0 * rtol) * gamma_lb
        R = D.T @ D - g * g * np.eye(D.shape[1])
        S = D @ D.T - g * g * np.eye(D.shape[0])
        RiDtC = np.linalg.solve(R, D.T @ C)
        RiBt = np.linalg.solve(R, Bt.T)
        Ah = A - Bt @ RiDtC
        H = np.block([[Ah, -g * Bt @ RiBt], [g * Ct.T @ np.linalg.solve(S, Ct), -Ah.T]])
        eh = np.linalg.eigvals(H)
        scale = max(float(np.linalg.norm(H, 1)), 1.0)
        imag = eh[(np.abs(eh.real) <= 1e-9 * scale) & (eh.imag > 0)].imag
        if imag.size == 0:
            break
        w = np.sort(imag)
        mids = np.sqrt(w[:-1] * w[1:]) if w.size > 1 else w
        mids = np.concatenate([mids, w])
        s_m = ev.sigma_max(mids, exact=True)
        j = int(np.argmax(s_m))
        if s_m[j] <= gamma_lb * (1.0 + rtol):
            break  # spurious (numerically near-imaginary) eigenvalues: gamma_lb is converged
        gamma_lb, w_peak = float(s_m[j]), float(mids[j])
    else:
        raise ConvergenceError(
            f"hinf_norm: Bruinsma-Steinbuch iteration did not converge in {max_iter} iterations "
            f"(lower bound {gamma_lb:.6g} at {w_peak:.6g} rad/s, rtol {rtol:g})"
        )
    if math.isfinite(w_peak):  # re-evaluate the peak accurately (LU, no eigenvectors)
        gamma_lb = max(float(ev.sigma_max(np.array([w_peak]), exact=True)[0]), sd)
    return gamma_lb, w_peak, it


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
        System; discrete time needs an explicit sampling time.
    rtol : float
        Relative tolerance of the Bruinsma-Steinbuch iteration.
    max_iter : int
        Bound on the Hamiltonian iterations (convergence is quadratic; 3-6 are typical).
    unstable : {"inf", "raise"}
        For an unstable ``A``: return ``value = inf`` with ``stable = False``, or raise.

    Returns
    -------
    NormResult
        Norm, peak frequency in rad/s and Hz, stability flag.

    Raises
    ------
    AssumptionError
        ``condition="stable"``, if ``unstable="raise"`` and ``A`` is not stable.
    ConvergenceError
        If the iteration did not converge in ``max_iter`` steps (never seen in practice).
    """
    A, B, C, D = _abcd(sys)
    tb = timebase_of(sys)
    if not is_stable(A, tb):
        if unstable == "raise":
            ev = np.linalg.eigvals(A)
            worst = ev[np.argmax(np.abs(ev) if isinstance(tb, Discrete) else ev.real)]
            raise AssumptionError(
                "stable", f"system is not stable (pole {worst:.6g}); its H-infinity norm is infinite"
            )
        return NormResult(math.inf, math.nan, math.nan, False, 0)
    if isinstance(tb, Discrete):
        a = default_scale(tb.ts_s)
        Ac, Bc, Cc, Dc = d2c_matrices(A, B, C, D, a)
        val, wc, it = _hinf_continuous(Ac, Bc, Cc, Dc, rtol, max_iter)
        w = float(omega_d_from_c(wc, tb.ts_s, a)) if math.isfinite(wc) else tb.nyquist_rad_s
        return NormResult(val, w, w / (2 * math.pi), True, it)
    val, w, it = _hinf_continuous(A, B, C, D, rtol, max_iter)
    return NormResult(val, w, w / (2 * math.pi), True, it)


def h2_norm(sys: control.StateSpace) -> float:
    """H2 norm from the controllability Gramian: ``sqrt(trace(C Wc C^T (+ D D^T)))``.

    Continuous time with ``D != 0`` or any unstable system gives ``inf``.
    """
    A, _, C, D = _abcd(sys)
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
    """Hankel norm (largest Hankel singular value) of a stable system."""
    hsv = hankel_singular_values(sys)
    return float(hsv[0]) if hsv.size else 0.0
