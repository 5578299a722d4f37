"""Four- and nine-block generalized plants for vector ``u``, ``y``, ``z`` (issue 20 item 4).

The SISO problems of :mod:`inferctl.design.problems` (thesis eq. 3.4, 3.12, 4.18, 4.20) with
``m`` inputs, ``p`` measured outputs and ``q`` performance variables, on the shaped plant
``Gs = [Gz; Gy] W1`` with the ``m x m`` shaping filter of :mod:`inferctl.design.mimo_weights`.
The SISO functions are not changed; for ``m = p = q = 1`` these plants have the same transfer
matrices (tested).  Signal orders:

* four-block (:func:`mimo_four_block_plant`, eq. 3.4): inputs ``[r_y (p); r_u (m); u_s (m)]``,
  outputs ``[y (p); u (m); e (p)]``, ``e = r_y - y``; ``r_u`` enters at the shaped input and ``u``
  is the shaped input, so ``F_l(P4, K_s) = [Gy W1; I] S_i [K_s  I]``, ``S_i = (I + K_s Gy W1)^{-1}``
  (``m x m``).
* nine-block (:func:`mimo_nine_block_plant`, eq. 3.12-3.14 for vectors): inputs
  ``[r_z (q); r_y (p); r_u (m); u_s (m)]``, outputs ``[e_z (q); y (p); u (m); r_z (q); r_y - y (p)]``,
  with ``V = diag(beta1 I_q, I_p, I_m)``, ``W = diag(beta2 I_q, I_p, I_m)`` and ``alpha`` folded in::

      F_l(P9, K_s) = W ([alpha Gz W1; Gy W1; I] S_i [K_s1  K_s2  I] - diag(alpha Tr I_q, 0, 0)) V,

  ``S_i = (I + K_s2 Gy W1)^{-1}``, the measured reference is the actual ``r_z`` (``beta1`` times
  the normalized input), and the final controller is ``K = W1 K_s`` with inputs ``[r_z; e_y]``.

The criterion is the thesis's (3.14) for vector signals: the tracking criterion
(docs/tracking.md) needs a ``y`` reference model ``kappa``, which for ``m >= 2`` inputs is not
determined by ``z`` (several input vectors give the same ``z``); it is left for later.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.mimo_weights import MimoWeights
from inferctl.design.problems import as_ss
from inferctl.errors import ShapeError
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.ssops import ss_data
from inferctl.lti.timebase import Discrete, timebase_of

__all__ = ["mimo_final_controller", "mimo_four_block_plant", "mimo_nine_block_plant",
           "shaped_four_block_plant"]


def _ts(sys: control.StateSpace) -> float | None:
    tb = timebase_of(sys)
    return tb.ts_s if isinstance(tb, Discrete) else None


def _wrap(dyn: control.StateSpace, Mi: NDArray, Mo_dyn: NDArray, Mo_dir: NDArray) -> control.StateSpace:
    """``out = Mo_dyn dyn(Mi x) + Mo_dir x`` as one state-space system."""
    A, B, C, D = ss_data(dyn)
    return control.ss(A, B @ Mi, Mo_dyn @ C, Mo_dyn @ D @ Mi + Mo_dir, dyn.dt)


def _check_sizes(G: control.StateSpace, weights: MimoWeights, n_rows: int, what: str) -> None:
    m = weights.n_inputs
    if G.ninputs != m:
        raise ShapeError(f"G has {G.ninputs} inputs but the weights are for m = {m}")
    if G.noutputs != n_rows:
        raise ShapeError(f"G must have {n_rows} outputs ({what}), got {G.noutputs}")


def shaped_four_block_plant(Gs: control.LTI) -> GeneralizedPlant:
    """Four-block plant (eq. 3.4) of a given shaped plant ``Gs`` (``p x m``), no weights.

    Parameters
    ----------
    Gs : control.StateSpace
        Shaped plant ``u_s -> y``, continuous or discrete.

    Returns
    -------
    GeneralizedPlant
        Inputs ``[r_y; r_u; u_s]``, outputs ``[y; u; e]`` (module docstring).
    """
    gs = as_ss(Gs, "Gs")
    p, m = gs.noutputs, gs.ninputs
    I_p, I_m = np.eye(p), np.eye(m)
    Mi = np.hstack([np.zeros((m, p)), I_m, I_m])
    Mo_dyn = np.vstack([I_p, np.zeros((m, p)), -I_p])
    Mo_dir = np.vstack([np.zeros((p, p + 2 * m)), np.hstack([np.zeros((m, p)), I_m, I_m]),
                        np.hstack([I_p, np.zeros((p, 2 * m))])])
    return GeneralizedPlant(_wrap(gs, Mi, Mo_dyn, Mo_dir), n_u=m, n_y=p,
                            w_groups=(("r_y", p), ("r_u", m)), z_groups=(("z_y", p), ("z_u", m)))


def mimo_four_block_plant(G: control.LTI, weights: MimoWeights) -> GeneralizedPlant:
    """Four-block plant (eq. 3.4, 4.18) on ``Gs = Gy W1`` for ``p`` loops and ``m`` inputs.

    Parameters
    ----------
    G : control.StateSpace
        ``[Gz; Gy]`` or ``Gy`` (``m`` inputs); the last ``p`` outputs are used.
    weights : MimoWeights
        Only ``W1`` enters.

    Returns
    -------
    GeneralizedPlant
        Inputs ``[r_y (p); r_u (m); u_s (m)]``, outputs ``[y (p); u (m); e (p)]``.

    Raises
    ------
    ShapeError
        If ``G`` has other than ``m`` inputs or fewer than ``p`` outputs.
    """
    Gss = as_ss(G, "G")
    p = weights.n_measured
    if Gss.noutputs < p:
        raise ShapeError(f"G must have at least p = {p} outputs, got {Gss.noutputs}")
    gy = Gss[list(range(Gss.noutputs - p, Gss.noutputs)), :]
    _check_sizes(gy, weights, p, "Gy")
    return shaped_four_block_plant(control.series(weights.w1_ss(_ts(gy)), gy))


def _reference(weights: MimoWeights, q: int, ts: float | None) -> control.StateSpace:
    """``r_z (q) -> [t; r_m]`` with ``r_m = beta1 r_z`` and ``t = Tr r_m`` (eq. 3.12 with ``V``)."""
    At, Bt, Ct, Dt = ss_data(weights.tr_ss(q, ts))
    b1 = weights.beta1
    nt = At.shape[0]
    C = np.vstack([Ct, np.zeros((q, nt))])
    D = b1 * np.vstack([Dt, np.eye(q)])
    return control.ss(At, b1 * Bt, C, D, ts if ts is not None else 0)


def mimo_nine_block_plant(G: control.LTI, weights: MimoWeights, *, n_z: int) -> GeneralizedPlant:
    """Nine-block inferential plant (eq. 3.12-3.14, 4.20) for vector ``u``, ``y``, ``z``.

    Parameters
    ----------
    G : control.StateSpace
        ``[Gz; Gy]``, ``q + p`` outputs by ``m`` inputs, continuous or discrete.
    weights : MimoWeights
        ``W1``, ``alpha``, ``Tr``, ``beta1``, ``beta2``.
    n_z : int
        Number ``q`` of performance variables (the first outputs of ``G``).

    Returns
    -------
    GeneralizedPlant
        Inputs ``[r_z; r_y; r_u; u_s]`` (``V``-normalized), outputs
        ``[e_z; y; u; r_z; r_y - y]`` (``W``-weighted), module docstring.

    Raises
    ------
    ShapeError
        If ``G`` is not ``(q + p) x m``.
    """
    Gss = as_ss(G, "G")
    q, p, m = int(n_z), weights.n_measured, weights.n_inputs
    if q < 1:
        raise ShapeError(f"n_z must be >= 1, got {n_z}")
    _check_sizes(Gss, weights, q + p, f"q + p = {q} + {p}")
    ts = _ts(Gss)
    gs = control.series(weights.w1_ss(ts), Gss)
    dyn = control.append(gs, _reference(weights, q, ts))  # [v; r_z] -> [z_s; y_s; t; r_m]
    a, b2 = weights.alpha, weights.beta2
    Z = np.zeros
    I_q, I_p, I_m = np.eye(q), np.eye(p), np.eye(m)
    Mi = np.block([[Z((m, q)), Z((m, p)), I_m, I_m], [I_q, Z((q, p)), Z((q, m)), Z((q, m))]])
    Mo_dyn = np.block([
        [b2 * a * I_q, Z((q, p)), -b2 * a * I_q, Z((q, q))],
        [Z((p, q)), I_p, Z((p, q)), Z((p, q))],
        [Z((m, q)), Z((m, p)), Z((m, q)), Z((m, q))],
        [Z((q, q)), Z((q, p)), Z((q, q)), I_q],
        [Z((p, q)), -I_p, Z((p, q)), Z((p, q))],
    ])
    Mo_dir = np.block([
        [Z((q + p, q + p + 2 * m))],
        [Z((m, q)), Z((m, p)), I_m, I_m],
        [Z((q, q + p + 2 * m))],
        [Z((p, q)), I_p, Z((p, 2 * m))],
    ])
    return GeneralizedPlant(_wrap(dyn, Mi, Mo_dyn, Mo_dir), n_u=m, n_y=q + p,
                            w_groups=(("r_z", q), ("r_y", p), ("r_u", m)),
                            z_groups=(("e_z", q), ("z_y", p), ("z_u", m)))


def mimo_final_controller(K_s: control.LTI, weights: MimoWeights) -> control.StateSpace:
    """Return the final controller ``K = W1 K_s`` (Sec. 4.5.1), in the time base of ``K_s``.

    Parameters
    ----------
    K_s : control.LTI
        Shaped controller (``m`` outputs).
    weights : MimoWeights
        ``W1``.

    Returns
    -------
    control.StateSpace
        ``W1 K_s``.

    Raises
    ------
    ShapeError
        If ``K_s`` does not have ``m`` outputs.
    """
    Ks = as_ss(K_s, "K_s")
    if Ks.noutputs != weights.n_inputs:
        raise ShapeError(f"K_s must have m = {weights.n_inputs} outputs, got {Ks.noutputs}")
    return control.series(Ks, weights.w1_ss(_ts(Ks)))
