"""Worst-case performance ``J_WC(P, K)`` over a model set (thesis Sec. 7.2, Table 7.1).

For a generalized plant whose first channels are the (weighted, unit-bounded) uncertainty
channels and whose others are the performance channels, the worst-case performance of a
controller is the peak over frequency of the skewed ``mu`` (Def. 7.1) of the closed loop
``M = F_l(P, K)``: the largest performance ``||W F_u(M, Delta) V||`` over all admissible
``Delta`` (robust performance theorem, Zhou-Doyle-Glover Thm 11.9, with the uncertainty fixed at
its bound).  Robust stability is checked first: the nominal loop must be internally stable and
``mu`` of the uncertainty channels below 1 at every frequency; otherwise ``J_WC = inf`` with the
reason.  The value on the grid is a lower estimate of the true peak between grid points; the
upper bound per frequency is certified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.lti import lft as _lft
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.ssops import is_stable
from inferctl.robust.blocks import BlockStructure, as_matrix_stack
from inferctl.robust.centers import CentersOptions
from inferctl.robust.skewed import skewed_mu

__all__ = ["WorstCase", "worst_case_of_response", "worst_case_performance"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class WorstCase:
    """Worst-case performance of a controller over a model set.

    Attributes
    ----------
    value : float
        ``J_WC``: peak of the skewed-mu upper bound (``inf`` when not robustly stable).
    lower : float
        Peak of the lower bound (a performance some model of the set attains).
    robustly_stable : bool
        Nominal loop stable and ``mu`` of the uncertainty channels ``< 1`` on the grid.
    reason : str
        ``""`` or why ``value`` is infinite.
    peak_freq_hz : float
        Frequency of the peak (Hz).
    rs_peak : float
        Peak ``mu`` upper bound of the uncertainty channels (robust stability margin is ``1/rs_peak``).
    omega_rad_s : ndarray
        Grid (rad/s).
    upper_curve, lower_curve : ndarray
        Skewed-mu bounds per frequency.
    """

    value: float
    lower: float
    robustly_stable: bool
    reason: str
    peak_freq_hz: float
    rs_peak: float
    omega_rad_s: Array = field(repr=False)
    upper_curve: Array = field(repr=False)
    lower_curve: Array = field(repr=False)


def worst_case_of_response(M: object, structure: BlockStructure, omega_rad_s: Array | None = None,
                           options: CentersOptions | None = None) -> WorstCase:
    """``J_WC`` from a closed-loop frequency response (nominal stability already established).

    Parameters
    ----------
    M : array_like, shape (n_freq, n_z, n_w), or FrequencyResponse
        Closed loop with uncertainty (fixed blocks) and performance channels.
    structure : BlockStructure
        Structure; the uncertainty blocks have ``fixed=True``.
    omega_rad_s : ndarray, optional
        Grid (rad/s); taken from ``M`` if it is a FrequencyResponse.
    options : CentersOptions, optional
        Options of the skewed-mu bound.

    Returns
    -------
    WorstCase
    """
    A = as_matrix_stack(M, structure)
    om = np.asarray(getattr(M, "omega_rad_s", omega_rad_s if omega_rad_s is not None
                            else np.arange(A.shape[0], dtype=float)), dtype=float)
    sk = skewed_mu(A, structure, options)
    rs_peak = float(np.max(sk.rs_upper))
    k = int(np.argmax(sk.upper))
    if not sk.robustly_stable:
        j = int(np.argmax(sk.rs_upper))
        return WorstCase(math.inf, math.inf if np.isinf(sk.lower).any() else float(np.max(sk.lower)),
                         False, f"not robustly stable: mu of the uncertainty channels reaches "
                         f"{rs_peak:.4g} >= 1 at {om[j] / (2 * np.pi):.4g} Hz", om[j] / (2 * np.pi),
                         rs_peak, om, sk.upper, sk.lower)
    return WorstCase(float(sk.upper[k]), float(np.max(sk.lower)), True, "", om[k] / (2 * np.pi),
                     rs_peak, om, sk.upper, sk.lower)


def worst_case_performance(P: GeneralizedPlant, K: control.StateSpace, structure: BlockStructure,
                           omega_rad_s: Array, options: CentersOptions | None = None) -> WorstCase:
    """Worst-case performance ``J_WC(P, K)`` of a controller over the model set (Table 7.1).

    Parameters
    ----------
    P : GeneralizedPlant
        Robust generalized plant; its ``w``/``z`` channels follow ``structure``.
    K : control.StateSpace
        Controller ``u = K y``.
    structure : BlockStructure
        Uncertainty blocks ``fixed=True`` (unit-bounded after weighting), performance blocks free.
    omega_rad_s : ndarray
        Analysis grid (rad/s).
    options : CentersOptions, optional
        Options of the skewed-mu bound.

    Returns
    -------
    WorstCase
        ``value = inf`` with the reason when ``K`` does not stabilize the nominal model or the
        whole set.

    Examples
    --------
    A static plant: ``z_Delta = 0.5 u``, ``z_P = w_Delta + w_P``, ``y = w_P``, with ``K = 1``.
    The closed loop is ``M = [[0, 0.5], [1, 1]]`` (rows ``[z_Delta, z_P]``, columns
    ``[w_Delta, w_P]``): nominal performance 1, and the worst unit-bounded ``Delta`` adds
    ``|1 * 0.5|``, so ``J_WC = 1.5`` at every frequency (Table 7.1's column, closed form):

    >>> import control
    >>> import numpy as np
    >>> from inferctl.lti.genplant import GeneralizedPlant
    >>> from inferctl.robust import BlockStructure, full_block, worst_case_performance
    >>> D = [[0.0, 0.0, 0.5], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]   # [w_Delta, w_P, u] -> [z_Delta, z_P, y]
    >>> P = GeneralizedPlant(control.ss([], np.zeros((0, 3)), np.zeros((3, 0)), D), n_u=1, n_y=1)
    >>> K = control.ss([], np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]])
    >>> st = BlockStructure((full_block(1, fixed=True), full_block(1)))
    >>> wc = worst_case_performance(P, K, st, np.logspace(-1, 2, 7))
    >>> round(wc.value, 6), round(wc.lower, 6), wc.robustly_stable
    (1.5, 1.5, True)
    """
    om = np.asarray(omega_rad_s, dtype=float)
    cl = _lft.lft_lower(P, K)
    if not is_stable(cl):
        nan = np.full(om.size, np.inf)
        return WorstCase(math.inf, math.inf, False,
                         "the controller does not stabilize the nominal model (F_l(P, K) unstable)",
                         math.nan, math.inf, om, nan, nan)
    # from the closed loop's state space: well defined at DC even when K has an integrator
    M = np.asarray(FrequencyResponse.from_system(cl, om).data)
    return worst_case_of_response(M, structure, om, options)
