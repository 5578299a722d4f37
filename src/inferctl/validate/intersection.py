r"""The consistent set of *all* data sets: the intersection of their discs per line (issue 16).

Each data set ``i`` of Sec. 6.2.2 gives, per line and block, a set of perturbations consistent
with it and its disturbance model (eq. 6.29-6.32): an intersection of discs ``C_i`` that holds
the true ``Delta`` with probability ``p`` (``inferctl.validate.perturbation.disc_set``).  The
thesis's smallest gamma asks that no data set invalidate the model set, so its envelope is the
*maximum* over the data sets (Sec. 6.3).  For the consistent bound that maximum is the wrong
combination: the truth lies in every ``C_i`` at once, so in ``C = C_1 ∩ ... ∩ C_n`` with
probability at least ``1 - n (1 - p_i)`` (Boole's inequality; no independence needed).  With
``p_i = 1 - (1 - p) / n`` for the ``n`` data sets that share the line (Bonferroni), ``C`` holds
the truth with probability ``>= p``, the level of one data set, and

    gamma_consistent = max_{Delta in C} |Delta|  <=  min_i max_{Delta in C_i} |Delta|.

The maximum bound is what made the model set a statistic of its *worst* data set: at the
182 Hz bracket resonance of the twin, the repeated-input data set runs the identification
input, which the distortion shaping lowered there by 0.11-0.29 (a random choice of the
detection experiment's eight-realization variance estimate), and its consistent gamma varied
0.15-1.03 over five seeds while the other data sets gave 0.01-0.19 (docs/validation.md).

The radii of one data set are ``chi2_radius_factor(p) sigma / |a|`` (eq. 6.31), so the
Bonferroni level rescales them by ``f(p_i) / f(p)``.  Where the data sets contradict each other
(an empty intersection: the distortion of one realization, or a ``p`` event), the radii are
inflated jointly by the smallest ``kappa`` that makes ``C`` nonempty
(:func:`~inferctl.validate.discs.inflation`), as within one data set.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.validate.discs import farthest_modulus, inflation
from inferctl.validate.disturbance import chi2_radius_factor
from inferctl.validate.perturbation import BLOCK_ROWS, GammaResult

__all__ = ["JointConsistent", "joint_consistent"]

FArray = NDArray[np.float64]

#: Lines of two data sets closer than this (Hz) are the same line.
_LINE_TOL_HZ = 1e-6


@dataclass(frozen=True, eq=False)
class JointConsistent:
    """The consistent gamma of all data sets together, per line of the union of their grids.

    Attributes
    ----------
    freqs_hz : ndarray, shape (L,)
        The union of the data sets' lines (Hz), increasing.
    gamma : ndarray, shape (L,)
        ``max |Delta|`` over the intersection of every data set's discs at that line.
    n_sets : ndarray of int, shape (L,)
        Data sets that have the line (the Bonferroni ``n``).
    kappa : ndarray, shape (L,)
        Joint inflation of the radii (1 where the data sets agree).
    """

    freqs_hz: FArray
    gamma: FArray
    n_sets: NDArray[np.int64]
    kappa: FArray


def joint_consistent(results: Mapping[str, GammaResult], probability: float, *,
                     simultaneous: bool = False) -> JointConsistent:
    """Consistent gamma of one block from the discs of every data set (module docstring).

    Parameters
    ----------
    results : mapping of str to GammaResult
        One block's exact result per data set (:func:`~inferctl.validate.perturbation.exact_gamma`),
        each on its own grid, with its discs at level ``probability``.
    probability : float
        The level ``p`` the joint set must have (the per-set level of the discs).
    simultaneous : bool
        Whether the discs were made with a box probability (``chi2_radius_factor``).

    Returns
    -------
    JointConsistent
    """
    blocks = {r.block for r in results.values()}
    if len(blocks) != 1:
        raise ValueError(f"joint_consistent needs one block, got {sorted(blocks)}")
    n_comp = len(BLOCK_ROWS[blocks.pop()])
    f_all = np.concatenate([r.freqs_hz for r in results.values()])
    key = np.round(f_all / _LINE_TOL_HZ).astype(np.int64)
    uniq, inv = np.unique(key, return_inverse=True)
    n_lines = uniq.size
    n_sets = np.bincount(inv, minlength=n_lines)
    width = max(r.discs.centres.shape[1] for r in results.values())
    slots = int(np.max(n_sets)) * width
    centres = np.zeros((n_lines, slots), dtype=complex)
    radii = np.full((n_lines, slots), np.inf)
    freqs = np.zeros(n_lines)
    fill = np.zeros(n_lines, dtype=np.int64)
    f0 = chi2_radius_factor(probability, n_comp, simultaneous=simultaneous)
    # per-line Bonferroni level 1 - (1 - p)/n: radius factor ratio f(p_n)/f(p) (eq. 6.31)
    scale_of_n = {int(n): chi2_radius_factor(1.0 - (1.0 - probability) / n, n_comp,
                                             simultaneous=simultaneous) / f0
                  for n in np.unique(n_sets)}
    start = 0
    for r in results.values():
        k = r.freqs_hz.size
        idx = inv[start:start + k]
        start += k
        c, rho = r.discs.centres, r.discs.radii
        w = c.shape[1]
        s = np.array([scale_of_n[int(n)] for n in n_sets[idx]])
        cols = fill[idx][:, None] + np.arange(w)[None, :]
        centres[idx[:, None], cols] = c
        radii[idx[:, None], cols] = rho * s[:, None]
        fill[idx] += w
        freqs[idx] = r.freqs_hz
    # 200 bisection steps at most, as within one data set (bounded)
    with np.errstate(invalid="ignore"):  # inactive discs (rho = inf) give inf - inf, masked
        kappa = inflation(centres, radii)
        gamma = farthest_modulus(centres, radii * kappa[:, None])
    return JointConsistent(freqs, np.asarray(gamma, dtype=float), n_sets.astype(np.int64), kappa)
