r"""Worst-case performance of a MIMO controller on the MIMO model set, per frequency (issue 20 item 5).

The model set (thesis eq. 6.25 for matrices, :mod:`inferctl.validate.mimo_youla`) with scalar
overbounds, ``Delta_z = W_z Delta_bar_z``, ``Delta_u = W_u Delta_bar_u``,
``||Delta_bar||_2 <= 1`` (a scalar weight commutes with a full block), in upper-LFT form per
frequency (the MIMO form of :func:`inferctl.validate.interconnect.uncertain_plant`, no factor
needs to commute): with the plant input ``u`` and ``u' = u + Nk w_u``::

    v = D^{-1} u',   z = w_z + Gz u',   y = Dk w_u + Gy u',    w_z = Delta_z v,  w_u = Delta_u v

(``w_u = Delta_u v`` gives ``v = (D - Nk Delta_u)^{-1} u``, ``y = (Ny + Dk Delta_u) v``,
``z = (Nz + Delta_z) v``).  It takes the place of ``[Gz; Gy]`` in the MIMO nine-block problem
(:func:`inferctl.design.mimo_problems.mimo_nine_block_plant`, eq. 3.12-3.14) and four-block
problem (eq. 3.4): plant input ``W1 (r_u + u_s)``, ``e_z = beta2 alpha (z - Tr beta1 r_z)``,
outputs ``u = r_u + u_s``, measurements ``[beta1 r_z; r_y - y]`` (nine) or ``r_y - y`` (four).
Closing ``u_s = K_s y_m`` gives ``M(omega)`` with rows ``[v_z (m); v_u (m); performance]`` and
columns ``[w_z (q); w_u (p); performance]``, and the structure (eq. 6.27, 7.2)::

    [Delta_bar_z: full q x m, fixed;  Delta_bar_u: full p x m, fixed;  Delta_P: full, free].

``J_WC`` is the peak of the skewed mu (Def. 7.1, eq. 7.5, 7.6) over the grid
(:func:`inferctl.robust.worst_case.worst_case_of_response`): D-scaled upper bound with one scalar
``d`` per full block (times identities of the block's sizes) and the power-iteration lower bound,
so ``J_WC`` lies in ``[lower, upper]``.  Robust stability needs the nominal loop stable (checked on
the model's state space) and mu of the uncertainty channels ``< 1`` (dual-Youla: every stable
``Delta`` with ``(I - M_DD Delta)^{-1}`` stable is stabilized, Thm 6.1).  With ``W_z = W_u = 0``
the performance block is the nominal ``mimo_J9``/``mimo_J4`` closed loop (tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.design.mimo_nominal import mimo_J4, mimo_J9
from inferctl.design.mimo_weights import MimoWeights
from inferctl.errors import ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.ssops import as_statespace
from inferctl.lti.timebase import Discrete, timebase_of
from inferctl.robust.blocks import BlockStructure, full_block
from inferctl.robust.worst_case import WorstCase, worst_case_of_response
from inferctl.validate.mimo_youla import MimoYoulaGrid

__all__ = ["MimoRobustResponse", "balance_blocks", "mimo_robust_response", "mimo_worst_case"]

CArray = NDArray[np.complex128]


@dataclass(frozen=True, eq=False)
class MimoRobustResponse:
    """Closed loop of the model set with a controller on a grid, and its block structure.

    Attributes
    ----------
    omega_rad_s : ndarray, shape (F,)
    M : ndarray, shape (F, n_z, n_w)
        Rows ``[v_z; v_u; performance outputs]``, columns ``[w_z; w_u; performance inputs]``,
        the uncertainty channels pre-scaled by :func:`balance_blocks` (mu unchanged).
    structure : BlockStructure
        ``[Delta_bar_z fixed, Delta_bar_u fixed, Delta_P]`` (four-block: without ``Delta_bar_z``).
    problem : str
        ``"nine"`` or ``"four"``.
    """

    omega_rad_s: NDArray[np.float64]
    M: CArray
    structure: BlockStructure
    problem: str


def _lower_lft(P: CArray, K: CArray, n_meas: int, n_ctrl: int) -> CArray:
    """``P11 + P12 K (I - P22 K)^{-1} P21`` per frequency (``u_s = K y_m``)."""
    P11 = P[:, :-n_meas, :-n_ctrl]
    P12 = P[:, :-n_meas, -n_ctrl:]
    P21 = P[:, -n_meas:, :-n_ctrl]
    P22 = P[:, -n_meas:, -n_ctrl:]
    X = np.linalg.solve(np.eye(n_meas)[None] - P22 @ K, P21)
    return np.asarray(P11 + P12 @ K @ X)


def balance_blocks(M: CArray, structure: BlockStructure, n_sweeps: int = 4) -> CArray:
    """Pre-scale the full blocks of ``M`` (``d_j`` on rows, ``1/d_j`` on columns; mu unchanged).

    Physical units make the uncertainty channels of ``M`` differ by orders of magnitude from the
    performance channels (e.g. ``1e4``); the D-scaling solver starts from Osborne scalings
    clipped to ``d^2`` within ``1e+-6``, so the channels are balanced here first: per frequency
    and block, ``d_j = sqrt(||M[:, C_j]||_F / ||M[R_j, :]||_F)``, a few sweeps, the last block
    kept at 1.  Every block must be full (a repeated scalar block would need matrix scalings).

    Parameters
    ----------
    M : ndarray, shape (F, n_z, n_w)
    structure : BlockStructure
    n_sweeps : int

    Returns
    -------
    ndarray
        ``D_L M D_R^{-1}`` with the same skewed mu and mu.
    """
    if any(b.kind != "full" for b in structure.blocks):
        raise ShapeError("balance_blocks needs full blocks only")
    A = np.array(M, dtype=complex, copy=True)
    rs, cs = structure.row_slices(), structure.col_slices()
    for _ in range(n_sweeps):
        for j in range(structure.n_blocks - 1):
            rn = np.linalg.norm(A[:, rs[j], :], axis=(1, 2))
            cn = np.linalg.norm(A[:, :, cs[j]], axis=(1, 2))
            ok = (rn > 0) & (cn > 0)
            d = np.where(ok, np.sqrt(cn / np.where(ok, rn, 1.0)), 1.0)
            A[:, rs[j], :] *= d[:, None, None]
            A[:, :, cs[j]] /= d[:, None, None]
    return A


def _weight(Wv: ArrayLike, F: int, name: str) -> CArray:
    a = np.asarray(Wv, dtype=complex)
    if a.ndim == 0:
        a = np.full(F, complex(a))
    if a.shape != (F,):
        raise ShapeError(f"{name} must be a scalar or one value per line ({F}), got {a.shape}")
    return a


def mimo_robust_response(grid: MimoYoulaGrid, weights: MimoWeights, K_s: control.LTI,
                         W_z: ArrayLike, W_u: ArrayLike, *, problem: str = "nine",
                         scale_z: ArrayLike | None = None,
                         scale_u: ArrayLike | None = None) -> MimoRobustResponse:
    """``M(omega)`` of the robust nine- or four-block problem (module docstring).

    Parameters
    ----------
    grid : MimoYoulaGrid
        The parametrization (physical coordinates) on the analysis grid.
    weights : MimoWeights
        ``W1``, ``alpha``, ``Tr``, ``beta1``, ``beta2``.
    K_s : control.LTI
        Shaped controller: ``m x (q + p)`` (nine-block, inputs ``[r_z; e_y]``) or ``m x p``
        (four-block), in the time base of ``weights`` use (discrete: its ``dt``).
    W_z, W_u : array_like
        Overbound values per line (complex or magnitudes; scalars broadcast); ``W_z`` is unused
        for the four-block problem.
    problem : {"nine", "four"}
        Which problem.
    scale_z, scale_u : array_like, shape (m,), optional
        Static column scalings ``s`` of the blocks (:meth:`~inferctl.validate.mimo_consistent.
        MimoEllipsoid.column_scaled`): ``Delta = W Delta_bar diag(s)``, i.e. ``v`` enters the
        block as ``W diag(s) v`` (default ones).

    Returns
    -------
    MimoRobustResponse

    Raises
    ------
    ShapeError
        Sizes that do not fit, or an unknown problem.
    """
    q, p, m = grid.sizes
    w = grid.omega_rad_s
    F = w.size
    Ks = as_statespace(K_s, "K_s")
    tb = timebase_of(Ks)
    ts = tb.ts_s if isinstance(tb, Discrete) else None
    if problem not in ("nine", "four"):
        raise ShapeError(f"problem must be 'nine' or 'four', got {problem!r}")
    n_meas = q + p if problem == "nine" else p
    if (Ks.noutputs, Ks.ninputs) != (m, n_meas):
        raise ShapeError(f"K_s must be {m}x{n_meas} for the {problem}-block problem, got "
                         f"{Ks.noutputs}x{Ks.ninputs}")
    if (weights.n_inputs, weights.n_measured) != (m, p):
        raise ShapeError(f"weights are for m = {weights.n_inputs}, p = {weights.n_measured}; the "
                         f"parametrization has m = {m}, p = {p}")
    Kd = np.asarray(FrequencyResponse.from_system(Ks, w).data)
    W1 = weights.w1_freqresp(w, ts)
    wz, wu = _weight(W_z, F, "W_z"), _weight(W_u, F, "W_u")
    Dinv = np.linalg.inv(grid.D)
    G = np.concatenate([grid.Nz, grid.Ny], axis=1) @ Dinv  # [Gz; Gy]
    Gz, Gy = G[:, :q], G[:, q:]
    # columns x = [w_z (q), w_u (p), r_z (q), r_y (p), r_u (m), u_s (m)]
    n_x = 2 * q + 2 * p + 2 * m
    iz, iu, irz, iry, iru, ius = (0, q, q + p, 2 * q + p, 2 * q + 2 * p, 2 * q + 2 * p + m)
    Up = np.zeros((F, m, n_x), complex)  # u' = W1 (r_u + u_s) + Nk w_u
    Up[:, :, iu:iu + p] = grid.Nk
    Up[:, :, iru:iru + m] = W1
    Up[:, :, ius:ius + m] = W1
    v = Dinv @ Up
    z = Gz @ Up
    z[:, :, iz:iz + q] += np.eye(q)
    y = Gy @ Up
    y[:, :, iu:iu + p] += grid.Dk
    u = np.zeros((F, m, n_x), complex)
    u[:, :, iru:iru + m] = np.eye(m)
    u[:, :, ius:ius + m] = np.eye(m)
    ey = -y
    ey[:, :, iry:iry + p] += np.eye(p)
    a, b1, b2 = weights.alpha, weights.beta1, weights.beta2
    tr = weights.tr_freqresp(w, ts)
    ez = b2 * a * z
    ez[:, :, irz:irz + q] -= (b2 * a * b1 * tr)[:, None, None] * np.eye(q)
    rm = np.zeros((F, q, n_x), complex)
    rm[:, :, irz:irz + q] = b1 * np.eye(q)
    sz = np.ones(m) if scale_z is None else np.asarray(scale_z, dtype=float)
    su = np.ones(m) if scale_u is None else np.asarray(scale_u, dtype=float)
    if sz.shape != (m,) or su.shape != (m,):
        raise ShapeError(f"scale_z and scale_u must have m = {m} entries")
    vz = wz[:, None, None] * (sz[None, :, None] * v)
    vu = wu[:, None, None] * (su[None, :, None] * v)
    if problem == "nine":
        rows = [vz, vu, ez, y, u, rm, ey]
        cols = np.r_[np.arange(iz, iz + q + p), np.arange(irz, n_x)]
        perf = q + p + m
        st = BlockStructure((full_block(m, q, fixed=True), full_block(m, p, fixed=True),
                             full_block(perf)))
    else:
        rows = [vu, y, u, ey]
        cols = np.r_[np.arange(iu, iu + p), np.arange(iry, n_x)]
        perf = p + m
        st = BlockStructure((full_block(m, p, fixed=True), full_block(perf)))
    P = np.concatenate(rows, axis=1)[:, :, cols]
    M = balance_blocks(_lower_lft(P, Kd, n_meas, m), st)
    return MimoRobustResponse(w, M, st, problem)


def mimo_worst_case(grid: MimoYoulaGrid, weights: MimoWeights, K_s: control.LTI,
                    W_z: ArrayLike, W_u: ArrayLike, *, model: control.LTI | None = None,
                    problem: str = "nine", scale_z: ArrayLike | None = None,
                    scale_u: ArrayLike | None = None) -> WorstCase:
    """``J_WC`` of a MIMO controller on the model set with scalar overbounds (module docstring).

    Parameters
    ----------
    grid : MimoYoulaGrid
        Parametrization on the analysis grid.
    weights : MimoWeights
        The weights of the criterion.
    K_s : control.LTI
        Shaped controller (``K = W1 K_s``).
    W_z, W_u : array_like
        Overbounds on the grid (e.g. ``Overbound.magnitude(omega)``).
    model : control.LTI, optional
        The nominal model in state space: its closed loop with ``K_s`` must be stable
        (otherwise ``J_WC = inf`` with the reason).  Without it nominal stability is assumed.
    problem : {"nine", "four"}
        Which criterion.
    scale_z, scale_u : array_like, optional
        Static column scalings of the blocks (:func:`mimo_robust_response`).

    Returns
    -------
    WorstCase
        ``value`` (upper bound of the grid peak), ``lower``, robust stability.
    """
    if model is not None:
        q = grid.sizes[0]
        crit = (mimo_J9(model, weights, K_s, n_z=q) if problem == "nine"
                else mimo_J4(model, weights, K_s))
        if not math.isfinite(crit.value):
            om = grid.omega_rad_s
            inf = np.full(om.size, np.inf)
            return WorstCase(math.inf, math.inf, False, "the controller does not stabilize the "
                             "nominal model", math.nan, math.inf, om, inf, inf)
    r = mimo_robust_response(grid, weights, K_s, W_z, W_u, problem=problem, scale_z=scale_z,
                             scale_u=scale_u)
    return worst_case_of_response(r.M, r.structure, r.omega_rad_s)
