r"""Robust MIMO controllers ``K4_RP``, ``K9_RP``: skewed-mu D-K with full blocks (issue 20 item 5).

The MIMO model set in state space (:mod:`inferctl.robust.mimo_plants`) and the SISO D-K iteration
:func:`inferctl.robust.dk.dk_iteration`, reused unchanged: its structure is a
:class:`~inferctl.robust.blocks.BlockStructure` of full (non-square) blocks, its D-step fits one
scalar ``d_j(omega)`` per block (``mu_upper_bound`` returns ``d_j I``, ``dstep`` fits
``|d_j|``), and ``scaled_plant`` applies it as ``d_j I`` on the block's ``n_z`` rows and
``d_j^{-1} I`` on its ``n_w`` columns: the full-block D-scales (scalar times identity) of the
skewed-mu upper bound (Def. 7.1, eq. 7.5).  The K-step is eq. (7.6):
``min_K ||diag(D, I) F_l(P, K) diag(D^{-1} U_alpha, I)||_inf``, ``U_alpha = diag(alpha I_Delta,
I_P)`` with ``alpha`` the current skewed-mu peak, lowered by fixed-point steps; bounded
iterations, the stop reasons of the SISO loop ("converged" when the best peak changes by less
than ``rel_tol``).

Units.  In physical units the uncertainty channels differ from the performance channels by
``1e4`` (docs/mimo.md); the D-step solver starts from Osborne scalings clipped to ``d^2`` within
``1e+-6``.  So the plant's uncertainty channels get a static scalar per block first
(:func:`static_block_scales`: the per-frequency balance of :func:`~inferctl.robust.mimo_analysis.
balance_blocks` on the nominal controller's loop, geometric mean over the grid); a scalar times
identity commutes with the full block, so skewed mu and the synthesis problem are unchanged.

``J_WC`` of the result is graded per frequency on the analysis grid by
:func:`~inferctl.robust.mimo_analysis.mimo_worst_case` (``[lower, upper]``), the same analysis as
for the nominal controllers.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TypeAlias

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.design.mimo_nominal import MimoNominalDesign, design_nominal_mimo
from inferctl.design.mimo_problems import mimo_final_controller
from inferctl.design.mimo_weights import MimoWeights
from inferctl.errors import ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.robust.balance import balanced_realization
from inferctl.robust.blocks import BlockStructure
from inferctl.robust.dk import DKInfo, DKOptions, closed_loop_response, dk_iteration
from inferctl.robust.mimo_analysis import balance_blocks, mimo_worst_case
from inferctl.robust.mimo_plants import MimoRobustPlants, mimo_robust_plants
from inferctl.robust.worst_case import WorstCase
from inferctl.validate.mimo_youla import mimo_youla_grid
from inferctl.validate.overbound import Overbound

__all__ = ["MimoRobustDesign", "MimoRobustOptions", "design_robust_mimo", "static_block_scales"]

Array = NDArray[np.float64]
Weight: TypeAlias = "Overbound | control.LTI | float"


@dataclass(frozen=True)
class MimoRobustOptions:
    """Options of :func:`design_robust_mimo`.

    Attributes
    ----------
    dk : DKOptions
        D-K options; its grid defaults to every ``dk_stride``-th line of the analysis grid.
    dk_stride : int
        Subsampling of the analysis grid for the D-K iteration (the grading uses all lines).
    n_extra : int
        D-K grid points from 0.1 Hz up to the first line (plus two above the last line up to
        0.98 Nyquist).
    problems : tuple of str
        ``"nine"`` (``K9_RP``) and/or ``"four"`` (``K4_RP``).
    gamma_rel_tol : float
        Bisection tolerance of the nominal designs (when they are computed here).
    """

    dk: DKOptions = field(default_factory=lambda: DKOptions(max_iter=4, max_order=4,
                                                            gamma_rel_tol=1e-2))
    dk_stride: int = 2
    problems: tuple[str, ...] = ("nine", "four")
    n_extra: int = 6
    gamma_rel_tol: float = 1e-2


@dataclass(frozen=True, eq=False)
class MimoRobustDesign:
    """Result of :func:`design_robust_mimo`.

    Attributes
    ----------
    shaped : dict of str to control.StateSpace
        ``"K9_RP"`` (``m x (q + p)``, inputs ``[r_z; e_y]``) and/or ``"K4_RP"`` (``m x p``),
        shaped (``K = W1 K_s``).
    controllers : dict of str to control.StateSpace
        The final controllers ``W1 K_s``.
    dk : dict of str to DKInfo
        D-K diagnostics per controller (iterations, stop reason, time).
    mu_peak : dict of str to float
        The D-K peak (skewed-mu upper bound on the D-K grid, in the D-K's own assembly).
    worst_case : dict of str to WorstCase
        ``J_WC`` on the analysis grid (:func:`~inferctl.robust.mimo_analysis.mimo_worst_case`),
        also for the nominal controllers (``"K9_NP"``, ``"K4_NP"``) on the same set.
    plants : dict of str to MimoRobustPlants
        The robust plants of each D-K run (``"K9_RP"``, ``"K4_RP"``), with their static block
        scales.
    omega_rad_s : ndarray
        Analysis grid (rad/s).
    """

    shaped: dict[str, control.StateSpace]
    controllers: dict[str, control.StateSpace]
    dk: dict[str, DKInfo]
    mu_peak: dict[str, float]
    worst_case: dict[str, WorstCase]
    plants: dict[str, MimoRobustPlants] = field(repr=False)
    omega_rad_s: Array = field(repr=False)


def static_block_scales(M: NDArray[np.complex128], structure: BlockStructure) -> tuple[float, ...]:
    """Return static scalings of the fixed blocks: the grid's geometric mean of the per-frequency balance.

    Parameters
    ----------
    M : ndarray, shape (F, n_z, n_w)
        Closed loop with the uncertainty blocks first and the performance block last.
    structure : BlockStructure
        Full blocks.

    Returns
    -------
    tuple of float
        ``d_j`` per block except the last (the balance of :func:`~inferctl.robust.mimo_analysis.
        balance_blocks` scales the rows of block ``j`` by ``d_j(omega)``; read off the rows
        against the unscaled performance columns).
    """
    Mb = balance_blocks(M, structure)
    rs, cs = structure.row_slices(), structure.col_slices()
    out = []
    for j in range(structure.n_blocks - 1):
        a = np.linalg.norm(Mb[:, rs[j], cs[-1]], axis=(1, 2))
        b = np.linalg.norm(M[:, rs[j], cs[-1]], axis=(1, 2))
        ok = (a > 0) & (b > 0) & np.isfinite(a) & np.isfinite(b)
        out.append(float(np.exp(np.mean(np.log(a[ok] / b[ok])))) if np.any(ok) else 1.0)
    return tuple(out)


def _dk_grid(model: control.StateSpace, om: Array, opt: MimoRobustOptions) -> Array:
    """Return the D-K grid (rad/s): every ``dk_stride``-th line plus points outside the lines.

    Log points from 0.1 Hz to the first line and from the last line to 0.98 Nyquist: the K-step
    sees every frequency, so the D-scale fits must not run off outside the lines.
    """
    lines = om[::opt.dk_stride]
    lo = 2 * np.pi * 0.1
    ext = [np.geomspace(lo, om[0], opt.n_extra + 1)[:-1]] if om[0] > lo else []
    ts = getattr(model, "dt", None)
    if isinstance(ts, float) and ts > 0:
        top = 0.98 * np.pi / ts
        if top > om[-1]:
            ext.append(np.geomspace(om[-1], top, 3)[1:])
    return np.union1d(lines, np.concatenate(ext) if ext else np.zeros(0))


def _weight_parts(W: Weight, omega: Array, name: str) -> tuple[control.LTI | float, Array]:
    """State-space weight and its magnitude on the grid."""
    if isinstance(W, Overbound):
        return W.weight, W.magnitude(omega)
    if isinstance(W, (int, float)):
        if not (math.isfinite(W) and W >= 0):
            raise ShapeError(f"{name} must be a non-negative number or a weight, got {W!r}")
        return float(W), np.full(omega.size, float(W))
    fr = FrequencyResponse.from_system(W, omega)
    if fr.data.shape[1:] != (1, 1):
        raise ShapeError(f"{name} must be a scalar (SISO) weight, got {fr.data.shape[1:]}")
    return W, np.abs(fr.data[:, 0, 0])


def design_robust_mimo(model: control.StateSpace, controller: control.LTI, n_z: int,
                       weights: MimoWeights, W_z: Weight, W_u: Weight, omega_rad_s: ArrayLike,
                       *, nominal: MimoNominalDesign | None = None,
                       options: MimoRobustOptions | None = None,
                       scale_z: ArrayLike | None = None, scale_u: ArrayLike | None = None,
                       rcf_weight: float = 1.0) -> MimoRobustDesign:
    """``K9_RP`` / ``K4_RP`` by skewed-mu D-K iteration on the MIMO model set (module docstring).

    Parameters
    ----------
    model : control.StateSpace
        Identified model ``u -> [z; y]`` (physical, ``q + p`` by ``m``): the set's nominal model.
    controller : control.LTI
        ``m x p`` experimental controller of the set (``u = -K y + r_u``).
    n_z : int
        ``q``.
    weights : MimoWeights
        Synthesis weights (as for the nominal designs).
    W_z, W_u : Overbound, control.LTI or float
        Scalar overbounds of ``||Delta_z||``, ``||Delta_u||`` (Ch. 6), model time base.
    omega_rad_s : array_like
        Analysis grid (rad/s), e.g. the validation lines.
    nominal : MimoNominalDesign, optional
        ``K9_NP``/``K4_NP`` on the model (graded on the same set, and their loops set the static
        block scales); designed here if omitted.
    options : MimoRobustOptions, optional
        D-K options and which problems.
    scale_z, scale_u : array_like, shape (m,), optional
        Static column scalings of the blocks.
    rcf_weight : float
        ``lambda`` of the right controller factors.

    Returns
    -------
    MimoRobustDesign

    Raises
    ------
    ConvergenceError
        No controller is robustly stable for the validated bound (from :func:`dk_iteration`).
    ShapeError
        Sizes that do not fit or an unknown problem.
    """
    opt = options or MimoRobustOptions()
    bad = [p for p in opt.problems if p not in ("nine", "four")]
    if bad or not opt.problems:
        raise ShapeError(f"problems must be a non-empty subset of ('nine', 'four'), got {opt.problems}")
    if opt.dk_stride < 1:
        raise ShapeError(f"dk_stride must be >= 1, got {opt.dk_stride}")
    om = np.asarray(omega_rad_s, dtype=float)
    q = int(n_z)
    wz_sys, wz_mag = _weight_parts(W_z, om, "W_z")
    wu_sys, wu_mag = _weight_parts(W_u, om, "W_u")
    nom = nominal or design_nominal_mimo(model, weights, n_z=q, gamma_rel_tol=opt.gamma_rel_tol)
    raw = mimo_robust_plants(model, controller, q, weights, wz_sys, wu_sys, scale_z=scale_z,
                             scale_u=scale_u, rcf_weight=rcf_weight)
    om_dk = _dk_grid(model, om, opt)
    d9 = static_block_scales(closed_loop_response(raw.P9, nom.K9_s, om_dk), raw.st9)
    d4 = static_block_scales(closed_loop_response(raw.P4, nom.K4_s, om_dk), raw.st4)
    dko = (opt.dk if opt.dk.omega_rad_s is not None
           else dataclasses.replace(opt.dk, omega_rad_s=tuple(om_dk)))
    grid = mimo_youla_grid(model, controller, q, om, rcf_weight=rcf_weight)
    shaped: dict[str, control.StateSpace] = {}
    infos: dict[str, DKInfo] = {}
    peaks: dict[str, float] = {}
    plants: dict[str, MimoRobustPlants] = {}
    for problem in opt.problems:
        scales = (d9[0], d9[1]) if problem == "nine" else (1.0, d4[0])
        pl = mimo_robust_plants(model, controller, q, weights, wz_sys, wu_sys, scale_z=scale_z,
                                scale_u=scale_u, rcf_weight=rcf_weight, block_scales=scales)
        P, st = (pl.P9, pl.st9) if problem == "nine" else (pl.P4, pl.st4)
        res = dk_iteration(P, st, dko)
        name = "K9_RP" if problem == "nine" else "K4_RP"
        shaped[name] = balanced_realization(res.controller)
        infos[name], peaks[name], plants[name] = res.info, float(res.mu_peak), pl
    graded = {**shaped, "K9_NP": nom.K9_s, "K4_NP": nom.K4_s}
    wcs = {name: mimo_worst_case(grid, weights, Ks, wz_mag, wu_mag, model=model,
                                 problem="nine" if name.startswith("K9") else "four",
                                 scale_z=scale_z, scale_u=scale_u)
           for name, Ks in graded.items()
           if ("nine" if name.startswith("K9") else "four") in opt.problems}
    finals = {n: mimo_final_controller(k, weights) for n, k in shaped.items()}
    return MimoRobustDesign(shaped, finals, infos, peaks, wcs, plants, om)
