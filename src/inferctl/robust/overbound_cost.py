r"""What a parametric overbound costs the robust design: ``J_WC`` with ``|W|`` against ``gamma`` itself.

The model set of Sec. 6.3 bounds ``|Delta_u(omega)| <= |W_u|`` and ``|Delta_z| <= |W_z|``; the data
allow the tighter frequency-wise set ``|Delta_u(omega_i)| <= gamma_u(omega_i)`` (the consistent
bounds, the tightest the validation data support).  On one grid (the validation lines) both sets
give a worst-case performance ``J_WC(P9, K)`` (Table 7.1, skewed mu, Def. 7.1) of the same closed
loop: the uncertainty blocks are SISO complex (Sec. 6.3), so only the magnitude of the weight at
each frequency enters mu, and the weighted closed loop is the unweighted one with its uncertainty
rows ``v_z, v_u`` scaled by ``|W_z|, |W_u|`` -- or by ``gamma_z, gamma_u``.  The ratio
``J_WC(|W|) / J_WC(gamma) >= 1`` (``|W| >= gamma`` at every line, mu is monotone in the row
scaling of a fixed block) is the price of the parametric overbound in the quantity that matters.

Nothing in :mod:`inferctl.robust` is changed: the closed loop comes from
:func:`~inferctl.robust.dk.closed_loop_response`, the worst case from
:func:`~inferctl.robust.worst_case.worst_case_of_response`.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.design.problems import as_controller_12
from inferctl.design.weights import Weights
from inferctl.errors import DataError
from inferctl.lti import lft as _lft
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.ssops import is_stable
from inferctl.robust.dk import closed_loop_response
from inferctl.robust.plants import robust_nine_block_plant
from inferctl.robust.worst_case import WorstCase, worst_case_of_response
from inferctl.validate.interconnect import uncertain_plant
from inferctl.validate.youla import dual_youla_identified

__all__ = ["OverboundCost", "overbound_cost"]

FArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class OverboundCost:
    """``J_WC(P9, K)`` on the validation lines with the overbounds and with the gammas.

    Attributes
    ----------
    parametric, frequency_wise : WorstCase
        With ``|W_u|, |W_z|`` and with ``gamma_u, gamma_z`` as the uncertainty radii.
    ratio : float
        ``parametric.value / frequency_wise.value`` (``inf`` if only the parametric set is not
        robustly stabilized, NaN if neither is).
    freqs_hz : ndarray
        The grid (Hz).
    """

    parametric: WorstCase
    frequency_wise: WorstCase
    ratio: float
    freqs_hz: FArray

    def to_json(self) -> dict[str, object]:
        """JSON-ready summary (``None`` for inf/NaN)."""
        def num(v: float) -> float | None:
            return float(v) if np.isfinite(v) else None

        return {"J_wc_overbound": num(self.parametric.value),
                "J_wc_gamma": num(self.frequency_wise.value), "ratio": num(self.ratio),
                "robustly_stable_overbound": self.parametric.robustly_stable,
                "robustly_stable_gamma": self.frequency_wise.robustly_stable,
                "peak_freq_hz_overbound": num(self.parametric.peak_freq_hz),
                "peak_freq_hz_gamma": num(self.frequency_wise.peak_freq_hz),
                "n_freq": int(self.freqs_hz.size)}


def overbound_cost(model: control.StateSpace, ks_exp: control.StateSpace, weights: Weights,
                   k_shaped: control.StateSpace, omega_rad_s: ArrayLike, W_u: control.LTI,
                   W_z: control.LTI, gamma_u: ArrayLike, gamma_z: ArrayLike) -> OverboundCost:
    """``J_WC(P9, K)`` with the parametric overbounds against the frequency-wise bounds.

    Parameters
    ----------
    model : control.StateSpace
        Identified physical model ``u -> [z, y]`` (nominal model of the set).
    ks_exp : control.StateSpace
        Shaped experimental controller ``W1^{-1} K_exp`` (the controller of the dual-Youla set).
    weights : Weights
        Synthesis weights.
    k_shaped : control.StateSpace
        Shaped controller to grade (e.g. ``RobustDesign.shaped["K9_RP"]``), SISO or 1x2.
    omega_rad_s : array_like
        The validation lines (rad/s), where ``gamma`` is known.
    W_u, W_z : control.LTI
        The overbounds (model time base).
    gamma_u, gamma_z : array_like
        The bounds on the grid (e.g. the envelope of the consistent gammas).

    Returns
    -------
    OverboundCost

    Raises
    ------
    DataError
        Mismatched lengths or negative gammas.
    """
    om = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    gu = as_array(gamma_u, "gamma_u", shape=(om.size,))
    gz = as_array(gamma_z, "gamma_z", shape=(om.size,))
    if np.any(gu < 0) or np.any(gz < 0):
        raise DataError("gamma_u and gamma_z must be non-negative")
    dy = dual_youla_identified(model, ks_exp, weights)
    P9, st9 = robust_nine_block_plant(uncertain_plant(dy), weights)  # unweighted v rows
    K = as_controller_12(k_shaped, k_shaped.dt) if k_shaped.ninputs == 1 else k_shaped
    if not is_stable(_lft.lft_lower(P9, K)):
        raise DataError("the controller does not stabilize the nominal model: no worst case")
    M = closed_loop_response(P9, K, om)  # rows [v_z, v_u, e_z, y, u] (eq. 6.27)

    def mag(W: control.LTI) -> FArray:
        return np.abs(np.asarray(FrequencyResponse.from_system(W, om).data)[:, 0, 0])

    def wc(rz: FArray, ru: FArray) -> WorstCase:
        A = M.copy()
        A[:, 0, :] *= rz[:, None]  # Delta_z = rz Delta_bar_z: the radius enters v_z's row
        A[:, 1, :] *= ru[:, None]
        return worst_case_of_response(A, st9, om)

    par, fw = wc(mag(W_z), mag(W_u)), wc(gz, gu)
    if par.robustly_stable and fw.robustly_stable:
        ratio = par.value / fw.value
    else:
        ratio = np.inf if fw.robustly_stable else np.nan
    return OverboundCost(par, fw, float(ratio), om / (2 * np.pi))
