"""A certified interval for the worst case ``J_WC`` at every frequency, not only on a grid (Ch. 7).

``J_WC(P, K) = sup_omega mu_s(M(j omega))`` (Def. 7.1, Table 7.1) with ``M = F_l(P, K)``.  On a
grid the skewed-mu upper bound is certified only at the grid points; between them a lightly
damped peak can rise above every grid value.  This module brackets the supremum over *all*
frequencies:

* **lower**: the largest power-iteration lower bound (:func:`inferctl.robust.skewed.skewed_mu`)
  over the grid, refined at the peak, and the nominal criterion's peak frequency: each value is
  the performance of a model *in* the set at that frequency, so ``lower <= J_WC``;
* **upper**: a level ``a`` with ``||D F_l(P, K) U_a D^{-1}||_inf <= a`` for rational D-scales
  ``D`` (:func:`inferctl.robust.dstep.d_step` at the grid peak), ``U_a`` the skewing of
  eq. (7.6).  The H-infinity norm is a supremum over every frequency (computed by the
  Hamiltonian level-set method of :func:`inferctl.lti.norms.hinf_norm`, relative accuracy
  1e-10), and at each frequency ``sigma_max(D M U_a D^{-1}) <= a`` gives
  ``mu(M diag(I_P / a, I_Delta)) <= 1``, i.e. ``mu_s(M) <= a`` (eq. (7.5); the scaled bound is
  nonincreasing in ``a``).  The robust stability of the set follows too: the submatrix of the
  fixed blocks has ``sigma_max(D_Delta M_DeltaDelta D_Delta^{-1}) <= 1``.

Where the continuous peak exceeds the grid peak, its frequency is added and the D-scales are
fitted again (bounded); ``a`` is raised geometrically from just above the grid peak, with the
D-scales fitted for each ``a`` (the optimal D depends on the skewing), until certified.  The
gap ``upper / lower - 1`` is what is left uncertain about ``J_WC``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import AssumptionError, ConvergenceError, DataError
from inferctl.lti import lft as _lft
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.norms import hinf_norm
from inferctl.lti.ssops import is_stable
from inferctl.robust.blocks import BlockStructure
from inferctl.robust.dk import scaled_plant
from inferctl.robust.dstep import d_step
from inferctl.robust.mu_upper import mu_upper_bound
from inferctl.robust.skewed import skew_columns, skewed_mu

__all__ = ["WorstCaseInterval", "certify_worst_case"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class WorstCaseInterval:
    """``J_WC`` in ``[lower, upper]`` over all frequencies.

    Attributes
    ----------
    lower : float
        Largest skewed-mu lower bound found (attained by a model of the set).
    upper : float
        Certified upper bound over every frequency (``inf``: not certified, see ``reason``).
    grid_upper : float
        Largest skewed-mu upper bound on the (refined) grid.
    lower_freq_hz : float
        Frequency of ``lower``.
    n_probes : int
        Frequencies added where the continuous peak of the scaled loop exceeded the grid's.
    n_norms : int
        H-infinity norms computed.
    reason : str
        ``""``, or why ``upper`` is infinite.
    omega_rad_s : ndarray
        The final grid (rad/s).
    """

    lower: float
    upper: float
    grid_upper: float
    lower_freq_hz: float
    n_probes: int
    n_norms: int
    reason: str = ""
    omega_rad_s: Array = field(repr=False, default_factory=lambda: np.zeros(0))

    @property
    def gap(self) -> float:
        """``upper / lower - 1`` (``nan`` if either is infinite or ``lower <= 0``)."""
        if not (math.isfinite(self.upper) and math.isfinite(self.lower)) or self.lower <= 0:
            return math.nan
        return self.upper / self.lower - 1.0


def _norm(P: GeneralizedPlant, st: BlockStructure, fits: dict, a: float, K: control.StateSpace
          ) -> tuple[float, float]:
    try:
        h = hinf_norm(_lft.lft_lower(scaled_plant(P, st, fits, a), K))
    except (ConvergenceError, AssumptionError, np.linalg.LinAlgError):
        return math.inf, math.nan
    return (float(h.value), float(h.peak_omega_rad_s)) if h.stable else (math.inf, math.nan)


def certify_worst_case(
    P: GeneralizedPlant,
    K: control.StateSpace,
    structure: BlockStructure,
    omega_rad_s: Array,
    *,
    max_probe: int = 3,
    max_raise: int = 4,
    rel_tol: float = 1e-3,
    max_order: int = 4,
    warm: dict | None = None,
) -> WorstCaseInterval:
    """Bracket ``J_WC(P, K)`` over every frequency (see the module docstring for the argument).

    Parameters
    ----------
    P : GeneralizedPlant
        Robust generalized plant (uncertainty blocks ``fixed=True`` in ``structure``).
    K : control.StateSpace
        Controller ``u = K y``.
    structure : BlockStructure
        Structure with fixed (uncertainty) and free (performance) full blocks.
    omega_rad_s : ndarray
        Grid (rad/s, positive, below Nyquist in discrete time), e.g. the analysis grid with
        the refinement at the peaks and the nominal criterion's peak frequency.
    max_probe : int
        Bound on frequencies added at continuous peaks above the grid's.
    max_raise : int
        Levels tried per grid: ``grid peak * (1 + rel_tol 2^j)``, ``j < max_raise``, D-scales
        fitted at each.
    rel_tol : float
        First margin over the grid peak; a certified level within it ends the probing.
    max_order : int
        Bound on the D-scale order.
    warm : dict of int to DScaleFit, optional
        D-scales to start from (for a D-K controller: those of its last D-step).

    Returns
    -------
    WorstCaseInterval
    """
    om = np.unique(np.asarray(omega_rad_s, dtype=float))
    cl = _lft.lft_lower(P, K)
    if not is_stable(cl):
        return WorstCaseInterval(math.inf, math.inf, math.inf, math.nan, 0, 0,
                                 "the controller does not stabilize the nominal model", om)
    plain = structure.sub(range(structure.n_blocks), unfix=True)
    n_norms = n_probes = 0
    upper, reason = math.inf, "no level certified by the fitted D-scales"
    fits: dict | None = warm  # warm start of every D-step from the last
    M = np.asarray(FrequencyResponse.from_system(cl, om).data)  # DC too (closed loop)
    sk = skewed_mu(M, structure)
    up, lo, rs = sk.upper, sk.lower, sk.rs_upper
    for _ in range(max_probe + 1):
        k_lo = int(np.argmax(lo))
        lower = float(lo[k_lo])
        grid_upper = float(np.max(up))
        if not (np.all(rs < 1.0) and math.isfinite(grid_upper)):
            return WorstCaseInterval(lower, math.inf, grid_upper, om[k_lo] / (2 * np.pi), n_probes,
                                     n_norms, "not robustly stable on the grid", om)
        w_pk = math.nan
        # levels just above the grid peak, D-scales fitted at each (optimal D depends on a)
        for j in range(max_raise):
            a = grid_upper * (1 + rel_tol * 2.0**j)
            try:
                pos = om > 0  # D-scales are fitted at positive frequencies
                fits = _fit_at(om[pos], M[pos], structure, plain, P, a, rel_tol, max_order, fits)
            except DataError as exc:
                return WorstCaseInterval(lower, math.inf, grid_upper, om[k_lo] / (2 * np.pi),
                                         n_probes, n_norms, f"D-scale fit failed: {exc}", om)
            h, w = _norm(P, structure, fits, a, K)
            n_norms += 1
            if j == 0:
                w_pk = w
            if h <= a:
                upper, reason = a, ""
                break
        if upper <= grid_upper * (1 + rel_tol) or not math.isfinite(w_pk) or n_probes >= max_probe:
            break
        # the continuous peak lies off the grid: add it (inside the fit's range) and start again
        w_new = min(max(w_pk, 0.0), om[-1] + 0.999 * max(w_pk - om[-1], 0.0))
        if np.any(np.isclose(om, w_new, rtol=1e-9)):
            break
        # the bounds are per frequency: evaluate the new line alone and insert it
        Mn = np.asarray(FrequencyResponse.from_system(cl, np.array([w_new])).data)
        skn = skewed_mu(Mn, structure)
        i = int(np.searchsorted(om, w_new))
        om = np.insert(om, i, w_new)
        M = np.insert(M, i, Mn[0], axis=0)
        up, lo, rs = (np.insert(up, i, skn.upper[0]), np.insert(lo, i, skn.lower[0]),
                      np.insert(rs, i, skn.rs_upper[0]))
        upper, reason = math.inf, "no level certified by the fitted D-scales"
        n_probes += 1
    return WorstCaseInterval(lower, upper, grid_upper, om[k_lo] / (2 * np.pi), n_probes, n_norms,
                             reason, om)


def _fit_at(om: Array, M: NDArray[np.complex128], structure: BlockStructure, plain: BlockStructure,
            P: GeneralizedPlant, a: float, rel_tol: float, max_order: int, warm: dict | None) -> dict:
    Mu = skew_columns(M, structure, a)
    ub = mu_upper_bound(Mu, plain)
    d_opt = {j: np.abs(ub.d_blocks[j][:, 0, 0]) for j in range(plain.n_blocks)
             if not np.allclose(np.abs(ub.d_blocks[j][:, 0, 0]), 1.0, rtol=1e-9)}
    return d_step(om, Mu, ub.value, d_opt, plain, P.timebase, max_order=max_order,
                  loss_tol=0.25 * rel_tol, warm=warm, polish_nfev=80).fits
