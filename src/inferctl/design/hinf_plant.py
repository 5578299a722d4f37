"""Normalization, assumption checks and gamma bounds for H-infinity synthesis (thesis App. A).

The textbook assumptions of Thm A.1 are *normalized away* first:

1. ``D22 != 0``: loop shifting (Safonov, Limebeer & Chiang 1989): synthesize for ``D22 = 0``,
   then ``K = K0 (I + D22 K0)^{-1}``.
2. ``D12``, ``D21``: rank checked, then an SVD gives orthogonal output/input rotations and
   invertible control/measurement scalings with ``D12 = [0; I]``, ``D21 = [0 I]`` (Assumption 3).
3. ``D11 != 0``: kept; the formulas of Thm A.1 handle it (eq. (A.14), ``gamma > gamma_l``).

Discrete-time plants are mapped to continuous time by the norm-preserving bilinear map
``z = (a + s)/(a - s)``, ``a = 2 / ts_s`` (:mod:`inferctl.lti.bilinear`).  Assumptions 1, 5
and 6 of App. A are checked by scale-invariant PBH tests (:func:`check_assumptions`).

The result of a synthesis must not depend on the realization of the plant: the normalized
plant also carries a copy in LQG-balanced state coordinates
(:func:`inferctl.design.hinf_canonical.canonical_coordinates`), which every realization of
the same plant (any state similarity, any scaling of ``u`` and ``y``, which the
``D12``/``D21`` scaling turns into rotations) maps to, up to round-off.  See
``docs/norms.md``, "Realization-independent H-infinity synthesis".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from inferctl.design.hinf_canonical import canonical_coordinates
from inferctl.errors import AssumptionError, DataError, ShapeError
from inferctl.lti.bilinear import d2c_matrices, default_scale, omega_d_from_c
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.realization import balance_states
from inferctl.lti.timebase import Discrete

__all__ = [
    "NormalizedPlant",
    "check_assumptions",
    "freq_text",
    "gamma_l",
    "gamma_lower_bound",
    "gamma_scale",
    "is_square_problem",
    "normalize",
]

_RANK_RTOL = 1e-10
_AXIS_RTOL = 1e-8
_EIG_PBH_RTOL = 1e-10


@dataclass(frozen=True)
class NormalizedPlant:
    """Plant with ``D12 = [0; I]``, ``D21 = [0 I]``, ``D22 = 0`` and the maps back (App. A).

    Attributes
    ----------
    A, B1, B2, C1, C2, D11 : ndarray
        Blocks of the normalized continuous-time plant, in the plant's own state coordinates
        balanced by an exact power-of-two diagonal similarity.
    Tu : ndarray
        Control scaling, ``u = Tu u~``.
    Ty : ndarray
        Measurement scaling, ``y~ = Ty y``.
    D22 : ndarray
        Original ``D22`` (of the continuous equivalent), undone by the loop shift.
    ts_s : float or None
        Sampling time if the original plant is discrete.
    a : float or None
        Bilinear scaling in rad/s.
    state_scaling : ndarray
        Diagonal state scaling ``t`` in which ``X, Y >= 0`` are judged
        (:func:`inferctl.lti.realization.balance_states`): ones when the states are already
        balanced or canonical.
    canonical : NormalizedPlant or None
        The same plant in the realization-independent coordinates of
        :func:`inferctl.design.hinf_canonical.canonical_coordinates` (``None`` on that copy
        itself); the feasibility verdicts of :mod:`inferctl.design.hinf_gamma` are made on it.
    """

    A: NDArray
    B1: NDArray
    B2: NDArray
    C1: NDArray
    C2: NDArray
    D11: NDArray
    Tu: NDArray  # u = Tu u~
    Ty: NDArray  # y~ = Ty y
    D22: NDArray  # original D22 (continuous equivalent), undone by the loop shift
    ts_s: float | None  # sampling time if the original plant is discrete
    a: float | None  # bilinear scaling (rad/s)
    state_scaling: NDArray = field(default_factory=lambda: np.ones(0))
    canonical: NormalizedPlant | None = None

    @property
    def dims(self) -> tuple[int, int, int, int, int]:
        """``(n, m1, m2, p1, p2)``."""
        return (self.A.shape[0], self.B1.shape[1], self.B2.shape[1], self.C1.shape[0],
                self.C2.shape[0])


def freq_text(w: float, ts_s: float | None, a: float | None) -> str:
    """Describe a frequency of the continuous equivalent for an error message.

    Parameters
    ----------
    w : float
        Frequency of the continuous equivalent in rad/s.
    ts_s, a : float or None
        Sampling time and bilinear scaling (``None`` for a continuous plant).

    Returns
    -------
    str
        The frequency in rad/s and Hz (mapped back to the unit circle for a discrete plant).
    """
    if ts_s is None or a is None:
        return f"omega = {w:.6g} rad/s ({w / (2 * math.pi):.6g} Hz)"
    wd = float(omega_d_from_c(abs(w), ts_s, a))
    return (f"on the unit circle at omega = {wd:.6g} rad/s ({wd / (2 * math.pi):.6g} Hz, "
            f"z = exp(j omega ts_s), ts_s = {ts_s:g} s)")


def normalize(P: GeneralizedPlant) -> NormalizedPlant:
    """Continuous equivalent, loop shift, rank checks and D12/D21 scaling (App. A, Assumption 2-4).

    Parameters
    ----------
    P : GeneralizedPlant
        Plant with ``n_w, n_u, n_z, n_y > 0``.

    Returns
    -------
    NormalizedPlant
        The normalized plant and the maps back.

    Raises
    ------
    ShapeError
        If a channel is empty.
    DataError
        If a matrix contains NaN or inf.
    AssumptionError
        ``"rank D12"`` / ``"rank D21"`` (Assumption 2).
    """
    if min(P.n_w, P.n_u, P.n_z, P.n_y) == 0:
        raise ShapeError(
            f"H-infinity synthesis needs non-empty w, u, z, y channels; got {P!r}"
        )
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (np.asarray(M, dtype=float) for M in P.blocks())
    for name, M in (("A", A), ("B", np.asarray(P.sys.B)), ("C", np.asarray(P.sys.C)),
                    ("D", np.asarray(P.sys.D))):
        if not np.all(np.isfinite(M)):
            raise DataError(f"generalized plant matrix {name} contains NaN or inf")
    tb = P.timebase
    ts_s = a = None
    if isinstance(tb, Discrete):
        ts_s, a = tb.ts_s, default_scale(tb.ts_s)
        B = np.hstack([B1, B2])
        C = np.vstack([C1, C2])
        D = np.block([[D11, D12], [D21, D22]])
        A, B, C, D = d2c_matrices(A, B, C, D, a)
        m1, p1 = B1.shape[1], C1.shape[0]
        B1, B2, C1, C2 = B[:, :m1], B[:, m1:], C[:p1], C[p1:]
        D11, D12, D21, D22 = D[:p1, :m1], D[:p1, m1:], D[p1:, :m1], D[p1:, m1:]
    p1, m2 = D12.shape
    p2, m1 = D21.shape
    disc = " of the bilinear (continuous) equivalent" if ts_s is not None else ""
    # Assumption 2: rank D12 = m2 (full column rank), rank D21 = p2 (full row rank)
    if p1 < m2:
        raise AssumptionError("rank D12", f"D12{disc} is {p1}x{m2}: fewer performance outputs than "
                              "controls, so it cannot have full column rank; add a control weight")
    U, s, Vt = np.linalg.svd(D12)
    if s.size == 0 or s[-1] <= _RANK_RTOL * max(s[0], np.finfo(float).tiny):
        raise AssumptionError("rank D12", f"D12{disc} ({p1}x{m2}) does not have full column rank "
                              f"(singular values {np.array2string(s, precision=3)}); every control "
                              "must be penalized directly in z (add a control weight)")
    Th12 = np.vstack([U[:, m2:].T, U[:, :m2].T])  # z~ = Th12 z: Th12 D12 Tu = [0; I]
    Tu = Vt.T / s[None, :]
    if m1 < p2:
        raise AssumptionError("rank D21", f"D21{disc} is {p2}x{m1}: fewer exogenous inputs than "
                              "measurements, so it cannot have full row rank; add sensor noise")
    U2, s2, Vt2 = np.linalg.svd(D21)
    if s2.size == 0 or s2[-1] <= _RANK_RTOL * max(s2[0], np.finfo(float).tiny):
        raise AssumptionError("rank D21", f"D21{disc} ({p2}x{m1}) does not have full row rank "
                              f"(singular values {np.array2string(s2, precision=3)}); every "
                              "measurement needs direct noise from w (add a sensor-noise input)")
    V = Vt2.T
    Wr = np.hstack([V[:, p2:], V[:, :p2]])  # w = Wr w~: Ty D21 Wr = [0 I]
    Ty = (U2 / s2[None, :]).T
    B1, B2, C1, C2, D11 = B1 @ Wr, B2 @ Tu, Th12 @ C1, Ty @ C2, Th12 @ D11 @ Wr
    m1, p1 = B1.shape[1], C1.shape[0]
    B, C = np.hstack([B1, B2]), np.vstack([C1, C2])
    # the plant's own coordinates, balanced by an exact (power-of-two) diagonal similarity
    d = balance_states(A, B, C)
    A, B, C = A * (1.0 / d)[:, None] * d[None, :], B / d[:, None], C * d[None, :]
    Ac, Bc, Cc, t = canonical_coordinates(A, B, C)
    common = {"D11": D11, "Tu": Tu, "Ty": Ty, "D22": D22, "ts_s": ts_s, "a": a}
    canonical = NormalizedPlant(A=Ac, B1=Bc[:, :m1], B2=Bc[:, m1:], C1=Cc[:p1], C2=Cc[p1:],
                                state_scaling=t, **common)
    return NormalizedPlant(A=A, B1=B[:, :m1], B2=B[:, m1:], C1=C[:p1], C2=C[p1:],
                           state_scaling=np.ones(A.shape[0]), canonical=canonical, **common)


def check_assumptions(N: NormalizedPlant) -> None:
    """Check Assumptions 1, 5, 6 of App. A: stabilizable, detectable, no imaginary-axis zeros.

    Parameters
    ----------
    N : NormalizedPlant
        Normalized plant.

    Raises
    ------
    AssumptionError
        ``"stabilizable"``, ``"detectable"``, ``"imaginary-axis zeros P12"`` or
        ``"imaginary-axis zeros P21"``.
    """
    n, m1, m2, p1, p2 = N.dims
    if n == 0:
        return
    A = N.A
    lam, wl, vr = scipy.linalg.eig(A, left=True, right=True)
    nb2 = max(float(np.linalg.norm(N.B2, 2)), np.finfo(float).tiny)
    nc2 = max(float(np.linalg.norm(N.C2, 2)), np.finfo(float).tiny)

    # Scale-invariant PBH tests by eigenvectors: mode k is unreachable iff w_k^H B2 = 0 and
    # unobservable iff C2 v_k = 0.  Both are measured relative to ||B2||, ||C2|| and the
    # eigenvector norms, so neither the units of u and y (metres against amperes, a weight
    # gain of 1e6) nor a wide spread of the spectrum (kHz modes next to an integrator after
    # the bilinear map) can fool them.
    unst = np.flatnonzero(lam.real >= -_AXIS_RTOL * np.maximum(1.0, np.abs(lam)))
    for k in unst:
        lk = lam[k]
        reach = float(np.linalg.norm(wl[:, k].conj() @ N.B2)) / (float(np.linalg.norm(wl[:, k])) * nb2)
        if reach <= _EIG_PBH_RTOL:
            raise AssumptionError("stabilizable", f"(A, B2) is not stabilizable: mode {lk:.6g} "
                                  "is not reachable from the control input u; make the weight "
                                  "states of the loop controllable or remove them")
        obs = float(np.linalg.norm(N.C2 @ vr[:, k])) / (float(np.linalg.norm(vr[:, k])) * nc2)
        if obs <= _EIG_PBH_RTOL:
            raise AssumptionError("detectable", f"(C2, A) is not detectable: mode {lk:.6g} is "
                                  "not seen by the measurement y; weights on z (e.g. an "
                                  "integrator in W1) must sit inside the loop")
    # Assumption 5: zeros of P12 = unobservable modes of (C1a, A - B2 C1b) when D12 = [0; I]
    C1a, C1b = N.C1[: p1 - m2], N.C1[p1 - m2:]
    At = A - N.B2 @ C1b
    lt, vt = scipy.linalg.eig(At)
    nc1 = max(float(np.linalg.norm(C1a, 2)), np.finfo(float).tiny) if C1a.size else 1.0
    for k in np.flatnonzero(np.abs(lt.real) <= _AXIS_RTOL * np.maximum(1.0, np.abs(lt))):
        obs = (float(np.linalg.norm(C1a @ vt[:, k])) / (float(np.linalg.norm(vt[:, k])) * nc1)
               if C1a.shape[0] else 0.0)
        if obs <= _EIG_PBH_RTOL:
            raise AssumptionError("imaginary-axis zeros P12", "P12 (u -> z) has a zero "
                                  f"{freq_text(float(lt[k].imag), N.ts_s, N.a)}; the H-infinity "
                                  "problem is singular there (e.g. an integrator on u without a "
                                  "matching pole); move the weight's pole off the axis")
    # Assumption 6: zeros of P21 = uncontrollable modes of (A - B1b C2, B1a) when D21 = [0 I]
    B1a, B1b = N.B1[:, : m1 - p2], N.B1[:, m1 - p2:]
    At = A - B1b @ N.C2
    lt, wt, _ = scipy.linalg.eig(At, left=True, right=True)
    nb1 = max(float(np.linalg.norm(B1a, 2)), np.finfo(float).tiny) if B1a.size else 1.0
    for k in np.flatnonzero(np.abs(lt.real) <= _AXIS_RTOL * np.maximum(1.0, np.abs(lt))):
        reach = (float(np.linalg.norm(wt[:, k].conj() @ B1a)) / (float(np.linalg.norm(wt[:, k])) * nb1)
                 if B1a.shape[1] else 0.0)
        if reach <= _EIG_PBH_RTOL:
            raise AssumptionError("imaginary-axis zeros P21", "P21 (w -> y) has a zero "
                                  f"{freq_text(float(lt[k].imag), N.ts_s, N.a)}; the H-infinity "
                                  "problem is singular there; move the noise weight's zero off the axis")


def gamma_l(N: NormalizedPlant) -> float:
    """Return ``gamma_l`` of Thm A.1 (a): ``max(sigma[D1111 D1112], sigma[D1111; D1121])``.

    Parameters
    ----------
    N : NormalizedPlant
        Normalized plant.

    Returns
    -------
    float
        The Parrott bound at infinite frequency; every ``gamma <= gamma_l`` is infeasible.
    """
    _, m1, m2, p1, p2 = N.dims
    top = N.D11[: p1 - m2, :]
    left = N.D11[:, : m1 - p2]
    st = float(np.linalg.norm(top, 2)) if top.size else 0.0
    sl = float(np.linalg.norm(left, 2)) if left.size else 0.0
    return max(st, sl)


def gamma_scale(N: NormalizedPlant) -> float:
    """Scale of ``w -> z`` of the normalized plant: a lower bound on ``||P11||_L-infinity``.

    ``max(||D11||, sigma_max(P11(j w_k)))`` at ``w = 0`` and at the moduli and imaginary parts of
    the eigenvalues of ``A`` (the candidate peaks of Bruinsma & Steinbuch 1990, step 1); points
    where ``j w I - A`` is numerically singular (poles on the axis) are skipped.  It is the level
    ``K = 0`` would give for a stable plant and scales exactly with ``z`` (and with the units of
    ``u``, ``y``, which the normalization has removed), so a floor relative to it is
    unit-independent.

    Parameters
    ----------
    N : NormalizedPlant
        Normalized plant.

    Returns
    -------
    float
        The scale; ``0`` if ``P11 = 0`` at every sampled point.
    """
    s = float(np.linalg.norm(N.D11, 2)) if N.D11.size else 0.0
    for P11, _, _ in _sampled_blocks(N):
        s = max(s, float(np.linalg.norm(P11, 2)))
    return s if math.isfinite(s) else 0.0


def _sample_omegas(A: NDArray[np.float64]) -> NDArray[np.float64]:
    """Candidate frequencies (rad/s): 0, the moduli and imaginary parts of the eigenvalues."""
    lam = np.linalg.eigvals(A)
    return np.unique(np.concatenate([[0.0], np.abs(lam), np.abs(lam.imag)]))


def _sampled_blocks(
    N: NormalizedPlant,
) -> list[tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.complex128]]]:
    """``(P11, P12, P21)`` at the frequencies of :func:`_sample_omegas`, axis poles skipped."""
    n, m1, _, p1, _ = N.dims
    if n == 0:
        return []
    eye = np.eye(n)
    B = np.hstack([N.B1, N.B2])
    D12 = np.vstack([np.zeros((p1 - N.B2.shape[1], N.B2.shape[1])), np.eye(N.B2.shape[1])])
    D21 = np.hstack([np.zeros((N.C2.shape[0], m1 - N.C2.shape[0])), np.eye(N.C2.shape[0])])
    out = []
    for w in _sample_omegas(N.A):
        M = 1j * w * eye - N.A
        if np.linalg.cond(M) > 1e12:  # a pole on (or numerically at) the axis
            continue
        X = np.linalg.solve(M, B)
        P11 = N.C1 @ X[:, :m1] + N.D11
        P12 = N.C1 @ X[:, m1:] + D12
        P21 = N.C2 @ X[:, :m1] + D21
        out.append((P11, P12, P21))
    return out


def gamma_lower_bound(N: NormalizedPlant) -> float:
    """Return a proven lower bound on ``gamma_opt``: the Parrott bound at sampled frequencies.

    Every closed loop is ``F_l = P11 + P12 Q P21`` with ``Q = K (I - P22 K)^{-1}``, so at any
    frequency ``||F_l|| >= max(||U12_perp^H P11||, ||P11 V21_perp||)``, where ``U12_perp``
    spans the orthogonal complement of the range of ``P12(j w)`` and ``V21_perp`` that of the
    row space of ``P21(j w)`` (Parrott's theorem; Zhou, Doyle & Glover 1996, Sec. 2.11 and
    Thm 17.1 (i): at ``w = infinity`` this is ``gamma_l`` of Thm A.1 (a)).  Sampled at the
    frequencies of :func:`gamma_scale` and at infinity.  It is ``gamma_l`` when ``P12`` and
    ``P21`` are square (the complements are empty); every ``gamma`` at or below it is
    infeasible, so it is a valid ``gamma_lower`` in the search of
    :func:`inferctl.design.hinfsyn.hinfsyn`.

    Parameters
    ----------
    N : NormalizedPlant
        Normalized plant.

    Returns
    -------
    float
        ``max(gamma_l, sampled Parrott bound)``.
    """
    _, m1, m2, p1, p2 = N.dims
    lb = gamma_l(N)
    for P11, P12, P21 in _sampled_blocks(N):
        if p1 > m2:
            U = np.linalg.svd(P12, full_matrices=True)[0]
            lb = max(lb, float(np.linalg.norm(U[:, m2:].conj().T @ P11, 2)))
        if m1 > p2:
            Vh = np.linalg.svd(P21, full_matrices=True)[2]
            lb = max(lb, float(np.linalg.norm(P11 @ Vh[p2:].conj().T, 2)))
    return lb if math.isfinite(lb) else gamma_l(N)


def is_square_problem(N: NormalizedPlant) -> bool:
    """Return True if ``P12`` and ``P21`` are square (the "exact solution" case of App. A Remark 1).

    Parameters
    ----------
    N : NormalizedPlant
        Normalized plant.

    Returns
    -------
    bool
        ``n_z == n_u`` and ``n_w == n_y``.
    """
    _, m1, m2, p1, p2 = N.dims
    return p1 == m2 and m1 == p2
