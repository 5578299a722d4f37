r"""The MIMO model set in state space and its robust four- and nine-block plants (issue 20 item 5).

The dual-Youla set of :mod:`inferctl.validate.mimo_youla` (thesis eq. 6.25 for matrices) with the
overbounds of Ch. 6 as stable scalar weights (``Delta_z = W_z Delta_bar_z diag(s_z)``,
``Delta_u = W_u Delta_bar_u diag(s_u)``, ``||Delta_bar||_inf <= 1``, static column scalings
``s`` of :meth:`~inferctl.validate.mimo_consistent.MimoEllipsoid.column_scaled`, default ones),
in upper-LFT form as a *system*: the same equations as the per-frequency
:func:`inferctl.robust.mimo_analysis.mimo_robust_response`, with the factors as state-space
systems (``De``, ``Nt`` from the co-inner LCF of the controller row, ``Nk``, ``Dk`` from the
normalized RCF of ``lambda K``, exactly as :func:`~inferctl.validate.mimo_youla.mimo_youla_grid`
builds them)::

    u' = W1 u_s + Nk w_u,   v = De u' + Nt Gy u'  (= D^{-1} u'),
    z = Gz u' + w_z,        y = Gy u' + Dk w_u,
    w_z = W_z wb_z / d_z,   w_u = W_u wb_u / d_u,   vb_z = d_z diag(s_z) v,  vb_u = d_u diag(s_u) v,

``wb = Delta_bar vb``.  The scalar weight commutes with a full block, so it is placed on the
block's output side (``q`` resp. ``p`` copies).  ``d_z``, ``d_u`` are optional static block
scalings (a scalar D-scale times identity: skewed mu unchanged) that balance the physical units
of the uncertainty channels against the performance channels for the D-K iteration (the
per-frequency :func:`~inferctl.robust.mimo_analysis.balance_blocks` does the same for analysis).

The robust problems replace ``[Gz; Gy]`` of :mod:`inferctl.design.mimo_problems` (eq. 3.4,
3.12-3.14) by this set:

* nine-block: inputs ``[wb_z (q); wb_u (p); r_z (q); r_y (p); r_u (m); u_s (m)]``, outputs
  ``[vb_z (m); vb_u (m); e_z (q); y (p); u (m); beta1 r_z (q); r_y - y (p)]``,
  ``e_z = beta2 alpha (z - Tr beta1 r_z)``, plant input ``W1 (r_u + u_s)``, ``u = r_u + u_s``;
* four-block: inputs ``[wb_u (p); r_y; r_u; u_s]``, outputs ``[vb_u (m); y; u; r_y - y]``;

with the structure ``[Delta_bar_z full q x m fixed; Delta_bar_u full p x m fixed; Delta_P full]``
(eq. 6.27, 7.2; four-block without ``Delta_bar_z``), the one of
:func:`~inferctl.robust.mimo_analysis.mimo_robust_response`.  With ``W_z = W_u = 0`` the
performance channels are :func:`~inferctl.design.mimo_problems.mimo_nine_block_plant` /
``mimo_four_block_plant`` of the model (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.design.mimo_weights import MimoWeights
from inferctl.errors import ShapeError
from inferctl.identify.mimo_crfactors import mimo_controller_row
from inferctl.lti.coprime import coinner_lcf, normalized_rcf
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.ssops import as_statespace, ss_data
from inferctl.lti.timebase import Discrete, timebase_of
from inferctl.robust.blocks import BlockStructure, full_block

__all__ = ["MimoRobustPlants", "mimo_robust_plants", "mimo_robust_structure"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class MimoRobustPlants:
    """The robust nine- and four-block plants of a MIMO model set (module docstring).

    Attributes
    ----------
    P9, P4 : GeneralizedPlant
        Nine-block (``n_u = m``, ``n_y = q + p``) and four-block (``n_u = m``, ``n_y = p``) plants.
    st9, st4 : BlockStructure
        Their structures (fixed uncertainty blocks first).
    sizes : tuple of int
        ``(q, p, m)``.
    block_scales : tuple of float
        ``(d_z, d_u)``: the static scalings of the uncertainty channels (mu unchanged).
    """

    P9: GeneralizedPlant
    P4: GeneralizedPlant
    st9: BlockStructure
    st4: BlockStructure
    sizes: tuple[int, int, int]
    block_scales: tuple[float, float]


def mimo_robust_structure(q: int, p: int, m: int, problem: str) -> BlockStructure:
    """Structure ``[Delta_bar_z (q x m) fixed, Delta_bar_u (p x m) fixed, Delta_P]`` (eq. 6.27).

    Parameters
    ----------
    q, p, m : int
        Performance variables, measured outputs, inputs.
    problem : {"nine", "four"}
        Four-block: without ``Delta_bar_z``, ``Delta_P`` of size ``p + m``.

    Returns
    -------
    BlockStructure
    """
    if problem == "nine":
        return BlockStructure((full_block(m, q, fixed=True), full_block(m, p, fixed=True),
                               full_block(q + p + m)))
    if problem == "four":
        return BlockStructure((full_block(m, p, fixed=True), full_block(p + m)))
    raise ShapeError(f"problem must be 'nine' or 'four', got {problem!r}")


def _append(systems: list[control.StateSpace], dt: object) -> control.StateSpace:
    """Block-diagonal realization (states in order), inputs and outputs stacked."""
    mats = [ss_data(s) for s in systems]
    n = sum(a.shape[0] for a, _, _, _ in mats)
    ni = sum(b.shape[1] for _, b, _, _ in mats)
    no = sum(c.shape[0] for _, _, c, _ in mats)
    A, B, C, D = np.zeros((n, n)), np.zeros((n, ni)), np.zeros((no, n)), np.zeros((no, ni))
    k = i = o = 0
    for a, b, c, d in mats:
        nk, nik, nok = a.shape[0], b.shape[1], c.shape[0]
        A[k:k + nk, k:k + nk] = a
        B[k:k + nk, i:i + nik] = b
        C[o:o + nok, k:k + nk] = c
        D[o:o + nok, i:i + nik] = d
        k, i, o = k + nk, i + nik, o + nok
    return control.ss(A, B, C, D, dt)


def _connect(S: control.StateSpace, E: Array, F: Array, G: Array, H: Array) -> control.StateSpace:
    """Close ``u_S = E y_S + F x`` (no algebraic loop) and return ``x -> G y_S + H x``."""
    A, B, C, D = ss_data(S)
    Z = np.linalg.inv(np.eye(D.shape[0]) - D @ E)
    Bx = B @ (E @ Z @ D @ F + F)
    return control.ss(A + B @ E @ Z @ C, Bx, G @ Z @ C, G @ Z @ D @ F + H, S.dt)


def _copies(W: control.StateSpace, n: int, dt: object) -> control.StateSpace:
    return _append([W] * n, dt)


def _siso(W: control.LTI | float, name: str, dt: object) -> control.StateSpace:
    if isinstance(W, (int, float)):
        return control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[float(W)]], dt)
    s = as_statespace(W, name)
    if (s.ninputs, s.noutputs) != (1, 1):
        raise ShapeError(f"{name} must be a scalar (SISO) weight, got {s.noutputs}x{s.ninputs}")
    return s


def _scales(s: ArrayLike | None, m: int, name: str) -> Array:
    a = np.ones(m) if s is None else np.asarray(s, dtype=float)
    if a.shape != (m,) or not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ShapeError(f"{name} must have m = {m} positive entries")
    return a


def mimo_robust_plants(model: control.LTI, controller: control.LTI, n_z: int,
                       weights: MimoWeights, W_z: control.LTI | float, W_u: control.LTI | float,
                       *, K1: control.LTI | None = None, V1: ArrayLike | None = None,
                       V2: ArrayLike | None = None, V3: ArrayLike | None = None,
                       rcf_weight: float = 1.0, scale_z: ArrayLike | None = None,
                       scale_u: ArrayLike | None = None,
                       block_scales: tuple[float, float] = (1.0, 1.0)) -> MimoRobustPlants:
    """Robust nine- and four-block plants of the MIMO dual-Youla set (module docstring).

    Parameters
    ----------
    model : control.LTI
        Identified model ``u -> [z; y]`` (``q + p`` by ``m``), physical, the set's nominal model.
    controller : control.LTI
        The ``m x p`` experimental controller of the set (``u = -K y + r_u``).
    n_z : int
        ``q``.
    weights : MimoWeights
        ``W1``, ``alpha``, ``Tr``, ``beta1``, ``beta2``.
    W_z, W_u : control.LTI or float
        Scalar stable overbounds (e.g. :attr:`inferctl.validate.overbound.Overbound.weight`),
        model time base; ``0`` removes a block's effect.
    K1, V1, V2, V3, rcf_weight : optional
        The controller row and ``lambda`` of :func:`~inferctl.validate.mimo_youla.mimo_youla_grid`
        (use the same values there for the analysis).
    scale_z, scale_u : array_like, shape (m,), optional
        Static column scalings of the blocks.
    block_scales : (float, float)
        ``(d_z, d_u)`` static scalings of the uncertainty channels.

    Returns
    -------
    MimoRobustPlants

    Raises
    ------
    ShapeError
        Sizes that do not fit.
    """
    G = as_statespace(model, "model")
    K = as_statespace(controller, "controller")
    q = int(n_z)
    m, p = K.noutputs, K.ninputs
    if q < 1:
        raise ShapeError(f"n_z must be >= 1, got {n_z}")
    if (G.noutputs, G.ninputs) != (q + p, m):
        raise ShapeError(f"model must be (q + p) x m = {q + p}x{m} for a {m}x{p} controller, "
                         f"got {G.noutputs}x{G.ninputs}")
    if (weights.n_inputs, weights.n_measured) != (m, p):
        raise ShapeError(f"weights are for m = {weights.n_inputs}, p = {weights.n_measured}; the "
                         f"controller is {m}x{p}")
    dz, du = (float(block_scales[0]), float(block_scales[1]))
    if not (dz > 0 and du > 0 and np.isfinite(dz) and np.isfinite(du)):
        raise ShapeError(f"block_scales must be positive and finite, got {block_scales}")
    sz, su = _scales(scale_z, m, "scale_z"), _scales(scale_u, m, "scale_u")
    tb = timebase_of(G)
    ts = tb.ts_s if isinstance(tb, Discrete) else None
    dt = G.dt
    # controller factors exactly as mimo_youla_grid
    H = mimo_controller_row(K, q, V1=V1, V2=V2, K1=K1, V3=V3)
    lcf = coinner_lcf(H, minimal=K1 is not None)
    V2a = np.eye(p) if V2 is None else np.atleast_2d(np.asarray(V2, dtype=float))
    if V2a.shape == (1, 1):
        V2a = float(V2a[0, 0]) * np.eye(p)
    elif V2a.shape == (1, p):
        V2a = np.diag(V2a[0])
    An, Bn, Cn, Dn = ss_data(lcf.N)
    Nt = control.ss(An, Bn[:, q:q + p] @ np.linalg.inv(V2a), Cn,
                    Dn[:, q:q + p] @ np.linalg.inv(V2a), dt)
    rcf = normalized_rcf(float(rcf_weight) * K)
    Ar, Br, Cr, Dr = ss_data(rcf.N)
    Nk = control.ss(Ar, Br, Cr / float(rcf_weight), Dr / float(rcf_weight), dt)
    # subsystems: G (u' -> [Gz; Gy]), W1 (u_s -> .), Nt (Gy u' -> .), De (u' -> .), Nk, Dk
    # (w_u -> .), W_z copies (q), W_u copies (p), Tr beta1 (q)
    W1 = weights.w1_ss(ts)
    Wz = _copies(_siso(W_z, "W_z", dt), q, dt)
    Wu = _copies(_siso(W_u, "W_u", dt), p, dt)
    Tr = weights.tr_ss(q, ts)
    subs = [G, W1, Nt, lcf.M, Nk, rcf.M, Wz, Wu, Tr]
    S = _append([as_statespace(s, "subsystem") for s in subs], dt)
    ins = np.cumsum([0] + [s.ninputs for s in subs])
    outs = np.cumsum([0] + [s.noutputs for s in subs])
    iG, iW1, iNt, iDe, iNk, iDk, iWz, iWu, iTr = (int(v) for v in ins[:-1])
    oG, oW1, oNt, oDe, oNk, oDk, oWz, oWu, oTr = (int(v) for v in outs[:-1])
    nyS, nuS = int(outs[-1]), int(ins[-1])
    # external inputs x = [wb_z (q), wb_u (p), r_z (q), r_y (p), r_u (m), u_s (m)]
    xz, xu, xrz, xry, xru, xus = np.cumsum([0, q, p, q, p, m])
    nx = 2 * q + 2 * p + 2 * m
    E, F = np.zeros((nuS, nyS)), np.zeros((nuS, nx))
    Im, Iq, Ip = np.eye(m), np.eye(q), np.eye(p)
    for into in (iG, iDe):  # u' = W1_out + Nk_out
        E[into:into + m, oW1:oW1 + m] = Im
        E[into:into + m, oNk:oNk + m] = Im
    E[iNt:iNt + p, oG + q:oG + q + p] = Ip  # Nt reads Gy u'
    F[iW1:iW1 + m, xru:xru + m] = Im  # W1 (r_u + u_s)
    F[iW1:iW1 + m, xus:xus + m] = Im
    F[iWz:iWz + q, xz:xz + q] = Iq / dz
    F[iWu:iWu + p, xu:xu + p] = Ip / du
    E[iNk:iNk + p, oWu:oWu + p] = Ip  # [Nk; Dk] read w_u
    E[iDk:iDk + p, oWu:oWu + p] = Ip
    F[iTr:iTr + q, xrz:xrz + q] = weights.beta1 * Iq  # t = Tr beta1 r_z
    a, b1, b2 = weights.alpha, weights.beta1, weights.beta2
    # signal rows of y_S used below
    v_rows = np.zeros((m, nyS))
    v_rows[:, oNt:oNt + m] = Im
    v_rows[:, oDe:oDe + m] = Im
    z_rows = np.zeros((q, nyS))
    z_rows[:, oG:oG + q] = Iq
    z_rows[:, oWz:oWz + q] = Iq
    y_rows = np.zeros((p, nyS))
    y_rows[:, oG + q:oG + q + p] = Ip
    y_rows[:, oDk:oDk + p] = Ip
    t_rows = np.zeros((q, nyS))
    t_rows[:, oTr:oTr + q] = Iq
    Zx = np.zeros
    u_dir = Zx((m, nx))
    u_dir[:, xru:xru + m] = Im
    u_dir[:, xus:xus + m] = Im
    rm_dir = Zx((q, nx))
    rm_dir[:, xrz:xrz + q] = b1 * Iq
    ey_dir = Zx((p, nx))
    ey_dir[:, xry:xry + p] = Ip
    Gm = np.vstack([dz * sz[:, None] * v_rows, du * su[:, None] * v_rows,
                    b2 * a * (z_rows - t_rows), y_rows, Zx((m, nyS)), Zx((q, nyS)), -y_rows])
    Hm = np.vstack([Zx((2 * m, nx)), Zx((q, nx)), Zx((p, nx)), u_dir, rm_dir, ey_dir])
    sys9 = _connect(S, E, F, Gm, Hm)
    P9 = GeneralizedPlant(sys9, n_u=m, n_y=q + p,
                          w_groups=(("delta_z", q), ("delta_u", p), ("r_z", q), ("r_y", p),
                                    ("r_u", m)),
                          z_groups=(("delta_z", m), ("delta_u", m), ("e_z", q), ("z_y", p),
                                    ("z_u", m)))
    # four-block: drop wb_z, r_z (inputs) and vb_z, e_z, beta1 r_z (outputs)
    A9, B9, C9, D9 = ss_data(sys9)
    cin = np.r_[np.arange(xu, xu + p), np.arange(xry, nx)]
    o_vu, o_y = m, 2 * m + q
    o_u, o_ey = o_y + p, o_y + p + m + q
    cout = np.r_[np.arange(o_vu, o_vu + m), np.arange(o_y, o_y + p + m), np.arange(o_ey, o_ey + p)]
    # the states of W_z and Tr drive only e_z: nothing of the four-block plant reads them
    nst = np.cumsum([0] + [ss_data(as_statespace(s, "subsystem"))[0].shape[0] for s in subs])
    drop = np.r_[np.arange(nst[6], nst[7]), np.arange(nst[8], nst[9])]
    keep = np.setdiff1d(np.arange(A9.shape[0]), drop)
    sys4 = control.ss(A9[np.ix_(keep, keep)], B9[np.ix_(keep, cin)], C9[np.ix_(cout, keep)],
                      D9[np.ix_(cout, cin)], dt)
    del o_u
    P4 = GeneralizedPlant(sys4, n_u=m, n_y=p,
                          w_groups=(("delta_u", p), ("r_y", p), ("r_u", m)),
                          z_groups=(("delta_u", m), ("z_y", p), ("z_u", m)))
    return MimoRobustPlants(P9, P4, mimo_robust_structure(q, p, m, "nine"),
                            mimo_robust_structure(q, p, m, "four"), (q, p, m), (dz, du))
