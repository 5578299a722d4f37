"""Small state-space helpers: grid evaluation, stability, minimal realization, Gramians.

Everything here is plain numpy/scipy linear algebra on ``(A, B, C, D)``; python-control
objects are accepted at the boundary and the time base is read once with
:func:`inferctl.lti.timebase.timebase_of`.

Frequency-grid evaluation ``G(p_k) = C (p_k I - A)^{-1} B + D`` at
``p_k = j*omega_k`` (continuous) or ``p_k = exp(j*omega_k*ts_s)`` (discrete) is done with
one batched LU solve over the whole grid (no Python loop over frequencies).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import AssumptionError, DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import Continuous, Discrete, TimeBase, same_timebase, timebase_of

Matrices = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]

#: Largest number of complex entries of ``p I - A`` formed at once during grid evaluation.
_CHUNK_ENTRIES = 4_000_000


def as_statespace(sys: object, name: str = "sys") -> control.StateSpace:
    """Return ``sys`` as a ``control.StateSpace`` (TransferFunction/arrays converted).

    Raises
    ------
    ShapeError
        If ``sys`` cannot be converted to state space.
    """
    if isinstance(sys, control.StateSpace):
        timebase_of(sys)  # rejects dt=True
        return sys
    try:
        out = control.ss(sys)
    except (TypeError, ValueError) as exc:
        raise ShapeError(
            f"{name} must be a state-space system or convertible to one, got {type(sys)}"
        ) from exc
    timebase_of(out)
    return out


def ss_data(sys: control.StateSpace) -> Matrices:
    """Return ``(A, B, C, D)`` of a state-space system as float arrays (2-D, possibly empty)."""
    A = np.asarray(sys.A, dtype=float).reshape(sys.nstates, sys.nstates)
    B = np.asarray(sys.B, dtype=float).reshape(sys.nstates, sys.ninputs)
    C = np.asarray(sys.C, dtype=float).reshape(sys.noutputs, sys.nstates)
    D = np.asarray(sys.D, dtype=float).reshape(sys.noutputs, sys.ninputs)
    return A, B, C, D


def make_ss(
    A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike, timebase: TimeBase
) -> control.StateSpace:
    """Build a ``control.StateSpace`` from matrices and a time base (handles zero states)."""
    D = np.atleast_2d(np.asarray(D, dtype=float))
    p, m = D.shape
    A = np.asarray(A, dtype=float)
    A = np.zeros((0, 0)) if A.size == 0 else np.atleast_2d(A)
    n = A.shape[0]
    B = np.asarray(B, dtype=float).reshape(n, m)
    C = np.asarray(C, dtype=float).reshape(p, n)
    return control.StateSpace(A, B, C, D, timebase.to_control_dt())


def require_same_timebase(a: object, b: object, what: str) -> TimeBase:
    """Return the common time base of two systems or raise :class:`DataError`."""
    ta = a.timebase if isinstance(a, FrequencyResponse) else timebase_of(a)
    tb = b.timebase if isinstance(b, FrequencyResponse) else timebase_of(b)
    if not same_timebase(ta, tb):
        raise DataError(
            f"{what}: time bases differ ({ta} vs {tb}); discretize or convert one of them first"
        )
    return ta


# ---------------------------------------------------------------------------- grid evaluation
def eval_points(timebase: TimeBase, omega_rad_s: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Return the Laplace/z points ``j*omega`` or ``exp(j*omega*ts_s)`` for a grid in rad/s."""
    if isinstance(timebase, Discrete):
        return np.exp(1j * omega_rad_s * timebase.ts_s)
    return np.asarray(1j * omega_rad_s, dtype=complex)


def freqresp_matrices(
    A: NDArray[np.float64],
    B: NDArray[np.float64],
    C: NDArray[np.float64],
    D: NDArray[np.float64],
    points: NDArray[np.complex128],
) -> NDArray[np.complex128]:
    """Evaluate ``C (p I - A)^{-1} B + D`` at every point ``p``; returns ``(n_pts, n_out, n_in)``.

    One batched LU solve over the grid (chunked only to bound memory).

    Raises
    ------
    DataError
        If a point coincides with an eigenvalue of ``A`` (a pole on the grid, e.g. an
        integrator evaluated at 0 rad/s).
    """
    pts = np.asarray(points, dtype=complex).reshape(-1)
    n = A.shape[0]
    out = np.broadcast_to(D.astype(complex), (pts.size, *D.shape)).copy()
    if n == 0 or pts.size == 0 or B.shape[1] == 0 or C.shape[0] == 0:
        return out
    step = max(1, _CHUNK_ENTRIES // max(1, n * n))
    eye = np.eye(n)
    for k0 in range(0, pts.size, step):  # chunks of the grid, not frequencies
        p = pts[k0 : k0 + step]
        lhs = p[:, None, None] * eye - A
        try:
            x = np.linalg.solve(lhs, np.broadcast_to(B, (p.size, *B.shape)))
        except np.linalg.LinAlgError as exc:
            raise DataError(
                "a frequency of the grid coincides with a pole of the system (p I - A singular); "
                "remove that frequency (e.g. 0 rad/s for an integrator) from the grid"
            ) from exc
        out[k0 : k0 + step] += C @ x
    if not np.all(np.isfinite(out)):
        raise DataError(
            "grid evaluation produced inf/NaN: a grid point lies on a pole of the system"
        )
    return out


def evaluate(
    sys: object,
    omega_rad_s: ArrayLike,
    *,
    outputs: tuple[str, ...] = (),
    inputs: tuple[str, ...] = (),
) -> FrequencyResponse:
    """Evaluate a state-space (or convertible) system on a frequency grid in rad/s.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        System, continuous or discrete.
    omega_rad_s : array_like, shape (n_freq,)
        Strictly increasing, non-negative frequencies in rad/s (below Nyquist in discrete time).
    outputs, inputs : tuple of str
        Optional signal names (default: the system's labels).

    Returns
    -------
    FrequencyResponse
        ``G(j omega)`` or ``G(exp(j omega ts_s))``, frequency first.
    """
    ss = as_statespace(sys)
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    tb = timebase_of(ss)
    data = freqresp_matrices(*ss_data(ss), eval_points(tb, w))
    outs = tuple(outputs) or tuple(getattr(ss, "output_labels", ()) or ())
    ins = tuple(inputs) or tuple(getattr(ss, "input_labels", ()) or ())
    return FrequencyResponse(w, data, outs, ins, tb)


# ---------------------------------------------------------------------------- stability
@dataclass(frozen=True)
class StabilityResult:
    """Eigenvalue test of a state matrix (thesis Def. 3.1, Prop. 3.1).

    Attributes
    ----------
    poles : ndarray of complex
        Eigenvalues of the state matrix.
    max_real_part : float
        Largest real part of the poles (continuous time; ``-inf`` without states).
    spectral_radius : float
        Largest modulus of the poles (discrete time; 0 without states).
    stable : bool
        All poles strictly inside the stability region by at least ``margin``.
    timebase : Continuous or Discrete
        Time base the test refers to.
    margin : float
        Margin used: ``max_real_part < -margin`` or ``spectral_radius < 1 - margin``.
    """

    poles: NDArray[np.complex128]
    max_real_part: float
    spectral_radius: float
    stable: bool
    timebase: TimeBase
    margin: float

    def __bool__(self) -> bool:
        return self.stable


def stability_of_matrix(
    A: NDArray[np.float64], timebase: TimeBase, *, margin: float = 1e-9
) -> StabilityResult:
    """Stability of a state matrix in the given time base (see :class:`StabilityResult`)."""
    A = np.asarray(A, dtype=float)
    poles = np.linalg.eigvals(A) if A.size else np.zeros(0, dtype=complex)
    mr = float(np.max(poles.real)) if poles.size else -np.inf
    rho = float(np.max(np.abs(poles))) if poles.size else 0.0
    stable = rho < 1.0 - margin if isinstance(timebase, Discrete) else mr < -margin
    return StabilityResult(poles.astype(complex), mr, rho, bool(stable), timebase, float(margin))


def stability(sys: object, *, margin: float = 1e-9) -> StabilityResult:
    """Pole-based stability test of a state-space system (continuous or discrete)."""
    ss = as_statespace(sys)
    return stability_of_matrix(ss_data(ss)[0], timebase_of(ss), margin=margin)


def is_stable(sys: object, *, margin: float = 1e-9) -> bool:
    """Return True if all poles lie in the open left half-plane / open unit disc (by ``margin``)."""
    return stability(sys, margin=margin).stable


# ---------------------------------------------------------------------------- minimal realization
def _orth_krylov(A: NDArray[np.float64], B: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Orthonormal basis of the controllable subspace ``span[B, AB, A^2 B, ...]`` (SVD ranks)."""
    n = A.shape[0]
    scale = max(
        1.0, float(np.linalg.norm(A, 2)) if n else 1.0, float(np.linalg.norm(B)) if B.size else 1.0
    )
    if B.size == 0 or n == 0:
        return np.zeros((n, 0))
    u, s, _ = np.linalg.svd(B, full_matrices=False)
    V = u[:, s > tol * scale]
    for _ in range(n):
        if V.shape[1] in (0, n):
            break
        cand = np.hstack([V, A @ V])
        u, s, _ = np.linalg.svd(cand, full_matrices=False)
        W = u[:, s > tol * scale]
        if W.shape[1] == V.shape[1]:
            break
        V = W
    return V


def minimal_realization(sys: object, *, tol: float = 1e-10) -> control.StateSpace:
    """Remove uncontrollable and unobservable states by orthogonal projections.

    The controllable subspace ``V_c`` (orthonormal Krylov basis of ``(A, B)``) is kept
    (``A <- V_c^T A V_c``), then the observable subspace of the result, computed
    the same way on ``(A^T, C^T)``; both subspaces are ``A``-invariant complements of
    invariant subspaces, so the projection is exact (Kalman decomposition, Zhou-Doyle-Glover
    Sec. 3.3).  Uses no SLICOT.

    Parameters
    ----------
    sys : control.StateSpace
        System (continuous or discrete).
    tol : float
        Relative singular-value threshold for the rank decisions.

    Returns
    -------
    control.StateSpace
        A minimal realization with the same transfer function and time base.
    """
    ss = as_statespace(sys)
    A, B, C, D = ss_data(ss)
    tb = timebase_of(ss)
    Vc = _orth_krylov(A, B, tol)
    A, B, C = Vc.T @ A @ Vc, Vc.T @ B, C @ Vc
    Vo = _orth_krylov(A.T, C.T, tol)
    A, B, C = Vo.T @ A @ Vo, Vo.T @ B, C @ Vo
    out = make_ss(A, B, C, D, tb)
    out.input_labels = list(ss.input_labels)
    out.output_labels = list(ss.output_labels)
    return out


# ---------------------------------------------------------------------------- Gramians
def gramians(sys: object) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the controllability and observability Gramians ``(P, Q)`` of a stable system.

    Continuous: ``A P + P A^T + B B^T = 0``, ``A^T Q + Q A + C^T C = 0``; discrete:
    ``A P A^T - P + B B^T = 0``, ``A^T Q A - Q + C^T C = 0``.

    Raises
    ------
    AssumptionError
        ``"stable"`` if the system is not stable (the Gramians do not exist).
    """
    ss = as_statespace(sys)
    st = stability(ss)
    if not st.stable:
        raise AssumptionError(
            "stable",
            f"Gramians need a stable system; max real part {st.max_real_part:.3g}, "
            f"spectral radius {st.spectral_radius:.3g} ({st.timebase})",
        )
    A, B, C, _ = ss_data(ss)
    if isinstance(st.timebase, Continuous):
        P = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
        Q = scipy.linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
    else:
        P = scipy.linalg.solve_discrete_lyapunov(A, B @ B.T)
        Q = scipy.linalg.solve_discrete_lyapunov(A.T, C.T @ C)
    return 0.5 * (P + P.T), 0.5 * (Q + Q.T)


def hankel_singular_values(sys: object) -> NDArray[np.float64]:
    """Hankel singular values ``sqrt(lambda_i(P Q))`` of a stable system, in decreasing order.

    The largest is the Hankel norm ``||G||_H`` used in thesis eq. (3.6).
    """
    P, Q = gramians(sys)
    if P.size == 0:
        return np.zeros(0)
    lam = np.linalg.eigvals(P @ Q).real
    return np.sort(np.sqrt(np.maximum(lam, 0.0)))[::-1]


def sym_sqrt(X: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(X^{1/2}, X^{-1/2})`` of a symmetric positive definite matrix via ``eigh``.

    Raises
    ------
    AssumptionError
        ``"positive definite"`` if ``X`` has a non-positive eigenvalue.
    """
    lam, U = np.linalg.eigh(0.5 * (X + X.T))
    if lam.size and lam[0] <= 1e-14 * max(1.0, lam[-1]):
        raise AssumptionError(
            "positive definite", f"matrix is not positive definite (eigenvalues {lam})"
        )
    return (U * np.sqrt(lam)) @ U.T, (U / np.sqrt(lam)) @ U.T
