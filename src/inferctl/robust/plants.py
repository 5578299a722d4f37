"""Robust generalized plants: four-block with ``Delta_u``, nine-block with ``Delta_z, Delta_u``.

The validated model set (thesis eq. (6.25)-(6.27)) in upper-LFT form with the overbounds absorbed,
``Q_W`` (:func:`inferctl.validate.interconnect.uncertain_plant_weighted`: inputs
``[w_z, w_u, u]``, outputs ``[v_z, v_u, z, y]``, in the shaped coordinates of the identification:
``z = alpha Gz W1 u``, ``y = Gy W1 u``, ``Delta_bar`` unit-bounded), takes the place of the plant
in the synthesis interconnections:

* nine-block (eq. (3.12), weighted as in (3.14) and (4.20)): inputs
  ``[w_z, w_u, r_z, r_y, r_u, u_s]``, outputs ``[v_z, v_u, e_z, y, u, r_z, r_y - y]`` with
  ``e_z = beta2 (z - alpha Tr beta1 r_z)``, the plant input ``r_u + u_s`` and ``r_z`` entering
  as ``beta1 r_z``;
* four-block (eq. (3.4)): ``Delta_u`` only (the set ``P4`` of ``Gy``): inputs
  ``[w_u, r_y, r_u, u_s]``, outputs ``[v_u, y, u, r_y - y]``.

With ``Delta_bar = 0`` both reduce to :func:`inferctl.design.problems.nine_block_plant` and
``four_block_plant`` of the nominal model (tested), so ``J_WC >= J`` on the same weights.  The
uncertainty channels are marked in the plant's ``w_groups``/``z_groups`` and by the returned
block structure (``fixed=True``).
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.problems import reference_block
from inferctl.design.tracking import dc_ratio
from inferctl.design.weights import Weights
from inferctl.errors import ShapeError
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.ssops import ss_data
from inferctl.lti.timebase import Discrete, timebase_of
from inferctl.robust.blocks import BlockStructure, full_block

__all__ = [
    "FOUR_BLOCK_STRUCTURE",
    "NINE_BLOCK_STRUCTURE",
    "robust_four_block_plant",
    "robust_kappa",
    "robust_nine_block_plant",
]

#: ``Delta_bar_z``, ``Delta_bar_u`` (fixed, unit bound) and the 3x3 performance block (eq. 6.27).
NINE_BLOCK_STRUCTURE = BlockStructure((full_block(1, fixed=True), full_block(1, fixed=True),
                                       full_block(3)))
#: ``Delta_bar_u`` (fixed) and the 2x2 performance block of the four-block problem.
FOUR_BLOCK_STRUCTURE = BlockStructure((full_block(1, fixed=True), full_block(2)))


def _wrap(dyn: control.StateSpace, Mi: NDArray[np.float64], Mo_dyn: NDArray[np.float64],
          Mo_dir: NDArray[np.float64]) -> control.StateSpace:
    """``out = Mo_dyn dyn(Mi x) + Mo_dir x`` as one realization."""
    A, B, C, D = ss_data(dyn)
    return control.ss(A, B @ Mi, Mo_dyn @ C, Mo_dyn @ D @ Mi + Mo_dir, dyn.dt)


def _check_q(Q: control.StateSpace, n_in: int, n_out: int, what: str) -> None:
    if (Q.ninputs, Q.noutputs) != (n_in, n_out):
        raise ShapeError(f"{what}: the uncertain plant must have inputs [w_z, w_u, u] and outputs "
                         f"[v_z, v_u, z, y] (3 inputs, 4 outputs), got {Q.ninputs} inputs, "
                         f"{Q.noutputs} outputs")


def robust_nine_block_plant(Q: control.StateSpace, weights: Weights
                            ) -> tuple[GeneralizedPlant, BlockStructure]:
    """Robust nine-block inferential generalized plant (eq. (3.12), (6.25)-(6.27)).

    Parameters
    ----------
    Q : control.StateSpace
        Uncertain shaped plant, inputs ``[w_z, w_u, u_s]``, outputs ``[v_z, v_u, z, y]``
        (``z`` already scaled by ``alpha``), e.g. ``uncertain_plant_weighted(dy, W_z, W_u)``.
    weights : Weights
        ``Tr``, ``alpha``, ``beta1``, ``beta2`` (``W1`` is inside ``Q``).

    Returns
    -------
    (GeneralizedPlant, BlockStructure)
        The plant (``n_u = 1``, ``n_y = 2``) and its structure ``[Delta_z, Delta_u, Delta_P]``.

    Raises
    ------
    ShapeError
        ``Q`` has the wrong channels.
    """
    _check_q(Q, 3, 4, "robust_nine_block_plant")
    tb = timebase_of(Q)
    ts = tb.ts_s if isinstance(tb, Discrete) else None
    a, b2 = weights.alpha, weights.beta2
    kappa = robust_kappa(Q, weights)
    dyn = control.append(Q, reference_block(weights, ts))
    # dyn inputs [w_z, w_u, v, r_z], outputs [v_z, v_u, z, y, t, r_m] (t = Tr r_m, r_m = beta1 W_r r_z)
    # x = [w_z, w_u, r_z, r_y, r_u, u_s]; plant input v = r_u + u_s
    Mi = np.array([[1.0, 0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0, 0], [0, 0, 0, 0, 1.0, 1.0],
                   [0, 0, 1.0, 0, 0, 0]])
    # outputs [v_z, v_u, e_z, y - kappa t, u, r_m, r_y - y];  e_z = beta2 (z - alpha t)
    Mo_dyn = np.array([[1.0, 0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0, 0], [0, 0, b2, 0, -b2 * a, 0],
                       [0, 0, 0, 1.0, -kappa, 0], [0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 1.0],
                       [0, 0, 0, -1.0, 0, 0]])
    Mo_dir = np.zeros((7, 6))
    Mo_dir[4, 4] = Mo_dir[4, 5] = 1.0  # u = r_u + u_s (weighted control)
    Mo_dir[6, 3] = 1.0  # r_y - y
    sys = _wrap(dyn, Mi, Mo_dyn, Mo_dir)
    P = GeneralizedPlant(sys, n_u=1, n_y=2, w_groups=(("delta_z", 1), ("delta_u", 1), ("w", 3)),
                         z_groups=(("delta_z", 1), ("delta_u", 1), ("z", 3)))
    return P, NINE_BLOCK_STRUCTURE


def robust_kappa(Q: control.StateSpace, weights: Weights) -> float:
    """Return ``kappa = Gy(0)/Gz(0)`` of the nominal model inside ``Q`` (``z`` there is ``alpha Gz``).

    Parameters
    ----------
    Q : control.StateSpace
        Uncertain shaped plant (inputs ``[w_z, w_u, u_s]``, outputs ``[v_z, v_u, z, y]``).
    weights : Weights
        The criterion (``kappa`` is 0 for the thesis's, the spec's own if set).

    Returns
    -------
    float
        ``kappa``.
    """
    if weights.tracking is None:
        return 0.0
    if weights.tracking.kappa is not None:
        return weights.tracking.kappa
    A, B, C, D = ss_data(Q)
    nominal = control.ss(A, B[:, 2:], C[2:], D[2:, 2:], Q.dt)  # u -> [alpha Gz W1, Gy W1]
    return weights.alpha * dc_ratio(nominal)


def robust_four_block_plant(Q: control.StateSpace, weights: Weights
                            ) -> tuple[GeneralizedPlant, BlockStructure]:
    """Robust four-block generalized plant (eq. (3.4)) on the set ``P4`` (``Delta_u`` only).

    Parameters
    ----------
    Q : control.StateSpace
        Uncertain shaped plant as for :func:`robust_nine_block_plant`; ``w_z``, ``v_z`` and ``z``
        are dropped.
    weights : Weights
        Unused beyond ``W1`` (inside ``Q``); accepted for a uniform signature.

    Returns
    -------
    (GeneralizedPlant, BlockStructure)
        The plant (inputs ``[w_u, r_y, r_u, u_s]``, outputs ``[v_u, y, u, r_y - y]``) and
        ``[Delta_u, Delta_P]``.

    Raises
    ------
    ShapeError
        ``Q`` has the wrong channels.
    """
    _check_q(Q, 3, 4, "robust_four_block_plant")
    del weights
    A, B, C, D = ss_data(Q)
    q4 = control.ss(A, B[:, 1:], C[[1, 3]], D[np.ix_([1, 3], [1, 2])], Q.dt)  # [w_u, u] -> [v_u, y]
    # x = [w_u, r_y, r_u, u_s]; plant input r_u + u_s
    Mi = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 1.0]])
    Mo_dyn = np.array([[1.0, 0], [0, 1.0], [0, 0], [0, -1.0]])
    Mo_dir = np.zeros((4, 4))
    Mo_dir[2, 2] = Mo_dir[2, 3] = 1.0
    Mo_dir[3, 1] = 1.0
    sys = _wrap(q4, Mi, Mo_dyn, Mo_dir)
    P = GeneralizedPlant(sys, n_u=1, n_y=1, w_groups=(("delta_u", 1), ("w", 2)),
                         z_groups=(("delta_u", 1), ("z", 2)))
    return P, FOUR_BLOCK_STRUCTURE
