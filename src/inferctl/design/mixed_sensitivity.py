"""Generic S/KS/T mixed-sensitivity generalized plant (the signal layout of ``augw``)."""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.problems import as_ss
from inferctl.errors import DataError, ShapeError
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.ssops import make_ss, ss_data
from inferctl.lti.timebase import TimeBase, same_timebase, timebase_of

__all__ = ["mixed_sensitivity_plant"]


def _square_weight(W: object, n: int, name: str, tb: TimeBase) -> control.StateSpace:
    """Return a weight as an ``n x n`` state-space system in ``tb`` (SISO: on every channel)."""
    Wss = as_ss(W, name, tb.to_control_dt())
    if not Wss.nstates:
        Wss = make_ss(np.zeros((0, 0)), np.zeros((0, Wss.ninputs)), np.zeros((Wss.noutputs, 0)),
                      ss_data(Wss)[3], tb)
    elif not same_timebase(timebase_of(Wss), tb):
        raise DataError(f"{name}: time base {timebase_of(Wss)} differs from the plant's {tb}")
    if (Wss.noutputs, Wss.ninputs) == (1, 1) and n > 1:
        Wss = control.append(*([Wss] * n))
    if (Wss.noutputs, Wss.ninputs) != (n, n):
        raise ShapeError(f"{name} must be SISO or {n}x{n}, got {Wss.noutputs}x{Wss.ninputs}")
    return Wss


def mixed_sensitivity_plant(
    G: control.LTI, W1: object = None, W2: object = None, W3: object = None
) -> GeneralizedPlant:
    """Generalized plant of the S/KS/T mixed-sensitivity problem (the layout of ``augw``).

    With the error ``v = w - G u`` measured and ``u = K v``, the weighted closed loop is
    ``F_l(P, K) = [W1 S; W2 K S; W3 T]`` with ``S = (I + G K)^{-1}``, ``T = G K S``::

        P = [[W1, -W1 G],
             [ 0,  W2  ],
             [ 0,  W3 G],
             [ I,  -G  ]]

    (Skogestad & Postlethwaite 2005, Sec. 3.8; the same signal layout as python-control's
    ``augw`` and MATLAB's ``augw``).  A missing weight drops its rows.

    Parameters
    ----------
    G : control.StateSpace or control.TransferFunction
        Plant, ``p x m``, continuous or discrete.
    W1, W2, W3 : control.LTI or gain, optional
        Weights on ``S`` (``p x p``), ``K S`` (``m x m``) and ``T`` (``p x p``); a SISO weight
        is used on every channel.  Same time base as ``G`` (static gains take it).

    Returns
    -------
    GeneralizedPlant
        Inputs ``[w (p); u (m)]``, outputs ``[z1; z2; z3; v (p)]`` (present weights only) with
        ``z_groups`` named ``"z1"``, ``"z2"``, ``"z3"``; states ``[x_G; x_W1; x_W2; x_W3]``.

    Raises
    ------
    ShapeError
        If no weight is given or a weight has the wrong size.
    DataError
        If a weight's time base differs from the plant's.

    Examples
    --------
    >>> import control
    >>> G = control.tf([1.0], [1.0, 1.0])
    >>> P = mixed_sensitivity_plant(G, W1=control.tf([1.0], [1.0, 1e-3]), W2=0.1)
    >>> (P.n_w, P.n_u, P.n_z, P.n_y), P.z_groups
    ((1, 1, 2, 1), (('z1', 1), ('z2', 1)))
    """
    Gss = as_ss(G, "G")
    tb = timebase_of(Gss)
    p, m = Gss.noutputs, Gss.ninputs
    if W1 is None and W2 is None and W3 is None:
        raise ShapeError("mixed_sensitivity_plant needs at least one of W1, W2, W3")
    Ag, Bg, Cg, Dg = ss_data(Gss)
    ng = Ag.shape[0]
    blocks_A: list[NDArray] = [Ag]
    rows_B: list[NDArray] = [np.hstack([np.zeros((ng, p)), Bg])]
    coupling: list[NDArray] = []  # contribution of x_G to each weight's state derivative
    C_rows: list[tuple[NDArray, list[NDArray], NDArray]] = []  # (C on x_G, C on weights, D)
    groups: list[tuple[str, int]] = []
    for k, (W, n, name) in enumerate(((W1, p, "W1"), (W2, m, "W2"), (W3, p, "W3"))):
        if W is None:
            continue
        Aw, Bw, Cw, Dw = ss_data(_square_weight(W, n, name, tb))
        # input of each weight as [C on x_G | D on (w, u)]: e = w - G u, u, or G u
        if k == 0:
            in_C, in_D = -Cg, np.hstack([np.eye(p), -Dg])
        elif k == 1:
            in_C, in_D = np.zeros((m, ng)), np.hstack([np.zeros((m, p)), np.eye(m)])
        else:
            in_C, in_D = Cg, np.hstack([np.zeros((p, p)), Dg])
        blocks_A.append(Aw)
        coupling.append(Bw @ in_C)
        rows_B.append(Bw @ in_D)
        C_rows.append((Dw @ in_C, [Cw], Dw @ in_D))
        groups.append((f"z{k + 1}", n))
    sizes = [a.shape[0] for a in blocks_A]
    n_tot = sum(sizes)
    A = np.zeros((n_tot, n_tot))
    offs = np.cumsum([0, *sizes])
    for i, Ai in enumerate(blocks_A):
        A[offs[i]:offs[i + 1], offs[i]:offs[i + 1]] = Ai
        if i:
            A[offs[i]:offs[i + 1], :ng] = coupling[i - 1]
    C = np.zeros((sum(n for _, n in groups) + p, n_tot))
    D = np.zeros((C.shape[0], p + m))
    r = 0
    for i, (cg, cw, d) in enumerate(C_rows):
        h = d.shape[0]
        C[r:r + h, :ng] = cg
        C[r:r + h, offs[i + 1]:offs[i + 2]] = cw[0]
        D[r:r + h] = d
        r += h
    C[r:, :ng] = -Cg
    D[r:] = np.hstack([np.eye(p), -Dg])
    sys = make_ss(A, np.vstack(rows_B), C, D, tb)
    return GeneralizedPlant(sys, n_u=m, n_y=p, z_groups=tuple(groups))
