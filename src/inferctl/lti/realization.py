"""Minimal realizations: diagonal balancing, then orthogonal staircase reductions.

The rank decisions that find the uncontrollable and unobservable states are only meaningful if
the realization is well scaled: a state measured in micrometres next to one in metres makes a
Krylov basis ``[B, A B, A^2 B, ...]`` lose the small state below any relative threshold.  So
:func:`minimal_realization` first applies a diagonal (power-of-two, hence exact) state scaling
that balances the system matrix ``[[A, B], [C, 0]]`` (Osborne's iteration run to its fixed
point; ControlSystems.jl's ``minreal`` balances first for the same reason), and then
reduces to the controllable and observable part with the orthogonal controllability staircase
(Van Dooren 1981; Zhou, Doyle & Glover 1996, Sec. 3.3, the Kalman decomposition).  Each rank
decision is made on one block of the staircase against a threshold relative to the norm of the
balanced data, so the result does not depend on the units of the states.  Uses no SLICOT.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.lti.ssops import as_statespace, make_ss, ss_data
from inferctl.lti.timebase import timebase_of

__all__ = ["balance_states", "controllable_subspace", "minimal_realization"]

Array = NDArray[np.float64]


def _osborne(S: Array, max_sweeps: int = 200) -> Array:
    """Power-of-two diagonal ``d`` with equal off-diagonal row and column 2-norms of ``D^-1 S D``.

    Osborne's iteration run to its fixed point (not stopped when the norm sum stops shrinking,
    as LAPACK ``gebal`` does): for an irreducible ``S`` the balanced matrix is unique up to a
    scalar, so it does not depend on how ``S`` was scaled to begin with.  Bounded sweeps.
    """
    S = np.abs(S.copy())
    np.fill_diagonal(S, 0.0)
    d = np.ones(S.shape[0])
    for _ in range(max_sweeps):
        changed = False
        for i in range(S.shape[0]):
            c = float(np.linalg.norm(S[:, i]))
            r = float(np.linalg.norm(S[i, :]))
            if c == 0.0 or r == 0.0:
                continue
            f = float(np.exp2(np.round(0.5 * np.log2(r / c))))
            if f != 1.0:
                S[:, i] *= f
                S[i, :] /= f
                d[i] *= f
                changed = True
        if not changed:
            break
    return d


def balance_states(A: Array, B: Array, C: Array) -> Array:
    """Return a diagonal state scaling ``t`` (powers of two) that balances ``[[A, B], [C, 0]]``.

    With ``T = diag(t)`` the balanced realization is ``(T^{-1} A T, T^{-1} B, C T)``.  The
    (zero-padded, square) system matrix is balanced by Osborne's iteration to its fixed point,
    with the input and output indices balanced along (an input/output scaling changes neither
    controllability nor observability); only the state part is kept.  For an irreducible
    system matrix the result does not depend on a prior diagonal scaling of the states.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix.
    B : ndarray, shape (n, m)
        Input matrix.
    C : ndarray, shape (p, n)
        Output matrix.

    Returns
    -------
    ndarray, shape (n,)
        The state scaling ``t``.
    """
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    if n == 0:
        return np.ones(0)
    k = max(m, p)
    S = np.zeros((n + k, n + k))
    S[:n, :n], S[:n, n : n + m], S[n : n + p, :n] = A, B, C
    return _osborne(S)[:n]


def controllable_subspace(A: Array, B: Array, tol: float) -> Array:
    """Orthonormal basis of the controllable subspace of ``(A, B)`` by the staircase algorithm.

    Step ``k`` makes an SVD rank decision on the coupling block from the states found so far
    to the remaining ones (initially ``B``), rotates the remaining coordinates so that the
    reachable directions come first, and repeats on the new coupling block; at most ``n``
    steps.  Singular values of the first block ``<= tol * ||B||`` and of the later (``A``)
    blocks ``<= tol * ||A||`` count as zero, so the result does not depend on the scaling of
    the inputs.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix (balanced, see :func:`balance_states`).
    B : ndarray, shape (n, m)
        Input matrix.
    tol : float
        Relative rank threshold.

    Returns
    -------
    ndarray, shape (n, n_c)
        Orthonormal columns spanning the controllable subspace.
    """
    n = A.shape[0]
    if n == 0 or B.size == 0:
        return np.zeros((n, 0))
    tiny = np.finfo(float).tiny
    thresh = tol * max(float(np.linalg.norm(B, 2)), tiny)  # first block: B itself
    Q = np.eye(n)
    At = A.copy()
    block = B.copy()
    done = 0
    for _ in range(n):
        u, s, _ = np.linalg.svd(block, full_matrices=True)
        r = int(np.sum(s > thresh))
        if r == 0:
            break
        # rotate the remaining coordinates [done:] by u: reachable directions first
        At[done:, :] = u.T @ At[done:, :]
        At[:, done:] = At[:, done:] @ u
        Q[:, done:] = Q[:, done:] @ u
        new = done + r
        if new == n:
            done = n
            break
        block = At[new:, done:new]
        done = new
        thresh = tol * max(float(np.linalg.norm(A, 2)), tiny)  # later blocks: parts of A
    return Q[:, :done]


def minimal_realization(sys: object, *, tol: float = 1e-9) -> control.StateSpace:
    """Remove uncontrollable and unobservable states (balanced, scale-invariant).

    The realization is balanced by a diagonal state scaling (:func:`balance_states`), reduced
    to its controllable part (:func:`controllable_subspace` on ``(A, B)``) and then to the
    observable part of that (the same on ``(A^T, C^T)``).  Both projections are exact for the
    invariant subspaces found, so the transfer function is unchanged (Kalman decomposition,
    Zhou, Doyle & Glover 1996, Sec. 3.3).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        System (continuous or discrete).
    tol : float
        Relative rank threshold of the staircase steps.

    Returns
    -------
    control.StateSpace
        A minimal realization with the same transfer function, time base and signal labels.

    Examples
    --------
    A minimal system whose states differ in scale by 1e12 keeps its order; a copy of one mode
    that no input reaches is removed:

    >>> import numpy as np, control
    >>> T = np.diag([1e-6, 1.0, 1e6])
    >>> A = np.array([[-1.0, 1, 0], [0, -2, 1], [0, 0, -3]])
    >>> G = control.ss(np.linalg.solve(T, A @ T), np.linalg.solve(T, [[0.0], [0], [1]]),
    ...                [[1.0, 0, 0]] @ T, [[0.0]])
    >>> minimal_realization(G).nstates
    3
    >>> H = control.ss(np.diag([-1.0, -2.0]), [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]])
    >>> minimal_realization(H).nstates
    1
    """
    ss = as_statespace(sys)
    A, B, C, D = ss_data(ss)
    tb = timebase_of(ss)
    t = balance_states(A, B, C)
    A, B, C = A * (1.0 / t)[:, None] * t[None, :], B / t[:, None], C * t[None, :]
    Vc = controllable_subspace(A, B, tol)
    A, B, C = Vc.T @ A @ Vc, Vc.T @ B, C @ Vc
    Vo = controllable_subspace(A.T, C.T, tol)
    A, B, C = Vo.T @ A @ Vo, Vo.T @ B, C @ Vo
    out = make_ss(A, B, C, D, tb)
    out.input_labels = list(ss.input_labels)
    out.output_labels = list(ss.output_labels)
    return out
