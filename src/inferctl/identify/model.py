"""The identified plant as state space and as coprime factors; closed-loop check (thesis Sec. 4.4).

The RMFD ``[C; B; A]`` of Sec. 4.4 gives the plant ``G = [C; B] A^{-1}``; its state-space
realization comes from the orthonormal-basis recurrence (:meth:`OrthonormalBasis.realize`).
The coprime factors of eq. (4.8), ``[G; I] (De + Ne2 V2^{-1} Gy)^{-1}``, are realized without
inverting ``De`` (whose inverse carries the controller's integrator), so that no unstable
pole-zero cancellation is created.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import DataError, ShapeError
from inferctl.identify.basis import OrthonormalBasis
from inferctl.lti.stability import stability_of_matrix
from inferctl.lti.timebase import Continuous, Discrete, TimeBase, timebase_of

__all__ = [
    "ClosedLoopCheck",
    "closed_loop_check",
    "coprime_factors_ss",
    "feedback_stable",
    "feedback_state_matrix",
    "plant_state_space",
    "stabilization_guard",
    "timebase_point",
]


@dataclass(frozen=True, eq=False)
class ClosedLoopCheck:
    """Whether ``K_exp`` stabilizes a model (poles of ``Gy`` in negative feedback with ``K``).

    Attributes
    ----------
    stable : bool
        All closed-loop poles strictly inside the unit circle (discrete) or in the open
        left half-plane (continuous), with margin ``tol``.
    poles : ndarray
        Closed-loop poles.
    margin : float
        Spectral radius (discrete) or largest real part (continuous).
    """

    stable: bool
    poles: NDArray[np.complex128]
    margin: float


def plant_state_space(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    D: ArrayLike,
    timebase: TimeBase,
    *,
    outputs: Sequence[str] = ("z", "y"),
    inputs: Sequence[str] = ("u",),
) -> control.StateSpace:
    """Wrap realization matrices as a python-control system ``u -> [z, y]`` with named signals.

    Parameters
    ----------
    A, B, C, D : array_like
        Realization matrices.
    timebase : TimeBase
        Time base of the system.
    outputs, inputs : sequence of str
        Signal names (outputs default to ``y0, y1, ...`` if the count does not match).

    Returns
    -------
    control.StateSpace
    """
    C_ = as_array(C, "C", ndim=2)
    outs = list(outputs) if len(outputs) == C_.shape[0] else [f"y{i}" for i in range(C_.shape[0])]
    return control.ss(
        as_array(A, "A", ndim=2),
        as_array(B, "B", ndim=2),
        C_,
        as_array(D, "D", ndim=2),
        dt=timebase.to_control_dt(),
        outputs=outs,
        inputs=list(inputs),
    )


def closed_loop_check(
    G: control.StateSpace, K: control.LTI, *, n_y: int = 1, tol: float = 1e-9
) -> ClosedLoopCheck:
    """Check that ``K`` stabilizes the measured part ``Gy`` (last ``n_y`` outputs) of ``G``.

    Negative feedback ``u = -K y + r`` (Sec. 4.5.1); the poles are those of the closed loop
    ``(I + K Gy)^{-1}`` realized in state space.

    Parameters
    ----------
    G : control.StateSpace
        Model ``u -> [z, y]``.
    K : control.LTI
        Controller ``u`` from the measured outputs.
    n_y : int
        Number of measured outputs (the last rows of ``G``).
    tol : float
        Stability margin.

    Returns
    -------
    ClosedLoopCheck

    Raises
    ------
    ShapeError
        If ``K`` does not map ``n_y`` outputs to the inputs of ``G``.
    """
    Gss = control.ss(G)
    Kss = control.ss(K)
    if Kss.ninputs != n_y or Kss.noutputs != Gss.ninputs:
        raise ShapeError(
            f"K must be {Gss.ninputs}x{n_y} (u from y), got {Kss.noutputs}x{Kss.ninputs}"
        )
    Gy = Gss[Gss.noutputs - n_y :, :]
    cl = control.feedback(Gy, Kss)
    tb = timebase_of(Gss)
    st = stability_of_matrix(np.asarray(cl.A, dtype=float), tb, margin=tol)
    m = st.spectral_radius if isinstance(tb, Discrete) else st.max_real_part
    return ClosedLoopCheck(st.stable, st.poles, m)


def coprime_factors_ss(
    G: control.StateSpace,
    De: control.StateSpace,
    Ne2: control.StateSpace,
    V2: ArrayLike = 1.0,
) -> control.StateSpace:
    """State-space realization of ``[G; I] (De + Ne2 V2^{-1} Gy)^{-1}`` (eq. (4.8)).

    With ``v`` the input of the factor and ``u = X^{-1} v``, ``X = De + Ne2 V2^{-1} Gy``:
    ``v = C_d x_d + C_n x_n + M u + Dn V2^{-1} C_y x_g`` with ``M = D_d + D_n V2^{-1} D_y``
    is solved for ``u``; the states of ``G``, ``De``, ``Ne2`` are kept (no inverse of ``De``,
    no cancellation of unstable modes).  Outputs ``[Gz u; Gy u; u]``.

    Parameters
    ----------
    G : control.StateSpace
        Plant ``u -> [z, y]``.
    De, Ne2 : control.StateSpace
        Blocks of the co-inner LCF of the controller row.
    V2 : array_like
        Constant weight ``V2`` (scalar or ``n_y x n_y``).

    Returns
    -------
    control.StateSpace
        The factors ``[Nz; Ny; D]``, outputs named ``N<output>`` and ``D``.
    """
    g, d, nn = control.ss(G), control.ss(De), control.ss(Ne2)
    n_u = g.ninputs
    n_y = nn.ninputs
    n_out = g.noutputs
    V2a = np.atleast_2d(np.asarray(V2, dtype=float))
    if V2a.shape == (1, 1):
        V2a = V2a[0, 0] * np.eye(n_y)
    iV = np.linalg.inv(V2a)
    Ag, Bg, Cg, Dg = (np.asarray(m, dtype=float) for m in (g.A, g.B, g.C, g.D))
    Cy, Dy = Cg[n_out - n_y :], Dg[n_out - n_y :]
    Ad, Bd, Cd, Dd = (np.asarray(m, dtype=float) for m in (d.A, d.B, d.C, d.D))
    An, Bn, Cn, Dn = (np.asarray(m, dtype=float) for m in (nn.A, nn.B, nn.C, nn.D))
    M = Dd + Dn @ iV @ Dy
    Mi = np.linalg.inv(M)
    ng, nd, nnn = Ag.shape[0], Ad.shape[0], An.shape[0]
    # u = Mi (v - Kx x), x = [x_g; x_d; x_n]
    Kx = np.hstack([Dn @ iV @ Cy, Cd, Cn])
    A = np.zeros((ng + nd + nnn,) * 2)
    A[:ng, :ng] = Ag
    A[ng : ng + nd, ng : ng + nd] = Ad
    A[ng + nd :, ng + nd :] = An
    A[ng + nd :, :ng] = Bn @ iV @ Cy
    Bu = np.vstack([Bg, Bd, Bn @ iV @ Dy])
    A = A - Bu @ Mi @ Kx
    B = Bu @ Mi
    Cu = -Mi @ Kx
    C = np.vstack([np.hstack([Cg, np.zeros((n_out, nd + nnn))]) + Dg @ Cu, Cu])
    D = np.vstack([Dg @ Mi, Mi])
    outs = [f"N{o}" for o in g.output_labels] + (["D"] if n_u == 1 else [f"D{i}" for i in range(n_u)])
    return control.ss(A, B, C, D, dt=g.dt, outputs=outs)


def timebase_point(tb: TimeBase, omega_rad_s: NDArray) -> NDArray[np.complex128]:
    """Grid points ``xi_k``: ``exp(j w ts)`` (discrete) or ``j w`` (continuous), vectorized.

    Parameters
    ----------
    tb : TimeBase
        Time base.
    omega_rad_s : ndarray
        Frequencies in rad/s.

    Returns
    -------
    ndarray of complex

    Raises
    ------
    ShapeError
        For an unknown time base.
    """
    w = np.asarray(omega_rad_s, dtype=float)
    if isinstance(tb, Discrete):
        return np.exp(1j * w * tb.ts_s)
    if isinstance(tb, Continuous):
        return 1j * w
    raise ShapeError(f"unknown time base {tb!r}")


def stabilization_guard(
    K: control.LTI, n_out: int, n_y: int, tb: TimeBase
) -> Callable[[OrthonormalBasis, list[NDArray]], bool]:
    """Cheap closed-loop test (numpy only) of ``u = -K y`` on a candidate ``[C; B] / A``.

    Same convention as :func:`closed_loop_check`; used as the admissibility guard of the
    Lawson and minimax iterations (a denominator whose zeros the grid does not see, near
    or outside the stability boundary, makes ``K`` fail to stabilize the candidate).

    Parameters
    ----------
    K : control.LTI
        The experimental controller (``u`` from the measured outputs).
    n_out : int
        Rows of ``[C; B]`` (plant outputs ``z`` then ``y``).
    n_y : int
        Measured outputs (the last ``n_y`` rows).
    tb : TimeBase
        Time base of the grid.

    Returns
    -------
    callable
        ``ok(basis, coefs) -> bool``: the closed loop of the realized candidate with ``K``
        is stable with margin 1e-9.
    """
    Ks = control.ss(K)
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (Ks.A, Ks.B, Ks.C, Ks.D))
    discrete = isinstance(tb, Discrete)

    def ok(basis: OrthonormalBasis, coefs: list[NDArray]) -> bool:
        n = basis.degree
        nums = np.zeros((n_out, n + 1))
        for r in range(n_out):
            nums[r, : coefs[r].size] = coefs[r]
        try:
            A, B, C, D = basis.realize(nums, coefs[-1])
        except DataError:
            return False
        Cy, Dy = C[n_out - n_y :], D[n_out - n_y :]
        return feedback_stable(feedback_state_matrix(A, B, Cy, Dy, Ak, Bk, Ck, Dk), discrete)

    return ok


def feedback_state_matrix(A: NDArray, B: NDArray, Cy: NDArray, Dy: NDArray, Ak: NDArray,
                          Bk: NDArray, Ck: NDArray, Dk: NDArray) -> NDArray | None:
    """State matrix of the loop ``u = -K y`` around the plant ``(A, B, Cy, Dy)``.

    With ``E = (I + D_k D_y)^{-1}`` the closed-loop state ``[x; x_k]`` has
    ``[[A - B E D_k C_y, -B E C_k], [B_k (C_y - D_y E D_k C_y), A_k - B_k D_y E C_k]]``.

    Parameters
    ----------
    A, B, Cy, Dy : ndarray
        The plant from ``u`` to the measured ``y`` (``n`` states).
    Ak, Bk, Ck, Dk : ndarray
        The controller from ``y`` to ``-u`` (``n_k`` states; ``(0, 0)``, ``(0, p)``, ``(m, 0)``
        for a static gain).

    Returns
    -------
    ndarray, shape (n + n_k, n + n_k), or None
        ``None`` if the loop is ill-posed (``I + D_k D_y`` singular) or the matrix is not finite.
    """
    try:
        E = np.linalg.inv(np.eye(Dk.shape[0]) + Dk @ Dy)
    except np.linalg.LinAlgError:
        return None
    n, nk = A.shape[0], Ak.shape[0]
    Acl = np.zeros((n + nk, n + nk))
    Acl[:n, :n] = A - B @ E @ Dk @ Cy
    Acl[:n, n:] = -B @ E @ Ck
    Acl[n:, :n] = Bk @ (Cy - Dy @ E @ Dk @ Cy)
    Acl[n:, n:] = Ak - Bk @ Dy @ E @ Ck
    return Acl if np.all(np.isfinite(Acl)) else None


def feedback_stable(Acl: NDArray | None, discrete: bool) -> bool:
    """Whether a closed-loop state matrix is stable with margin 1e-9 (the guards' test).

    Parameters
    ----------
    Acl : ndarray or None
        From :func:`feedback_state_matrix` (``None``: ill-posed, not stable).
    discrete : bool
        Spectral radius ``< 1 - 1e-9`` (discrete) or largest real part ``< -1e-9`` (continuous).

    Returns
    -------
    bool
    """
    if Acl is None:
        return False
    ev = np.linalg.eigvals(Acl)
    return bool(np.max(np.abs(ev)) < 1 - 1e-9) if discrete else bool(np.max(ev.real) < -1e-9)
