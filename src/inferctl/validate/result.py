"""Result objects of the validation and their ``results.json`` section (issue 8, item 8).

Frequencies are in Hz in every field whose name says so (``freqs_hz``), the perturbations are
in the coordinates of the identification (shaped plant, see :mod:`inferctl.validate.youla`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inferctl.validate.bands import ModelSetBands
from inferctl.validate.between_lines import BetweenLines
from inferctl.validate.overbound import Overbound
from inferctl.validate.truth import OutsideBand

__all__ = ["DataPoints", "DatasetGammas", "Envelope", "TruthCheck", "ValidationOptions",
           "ValidationResult", "validation_to_json"]

FArray = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True)
class ValidationOptions:
    """Options of :func:`~inferctl.validate.api.validate_model`.

    Attributes
    ----------
    probability : float
        Probability level of the disturbance model (thesis: 0.99).
    bound : {"consistent", "smallest"}
        Which gamma the overbound and the robust design use: the largest ``|Delta|`` consistent
        with the data (default, contains the truth at the stated probability) or the thesis's
        smallest non-invalidating one.
    simultaneous : bool
        Probability for the whole disturbance box instead of per component (thesis).
    max_order_u, max_order_z : int
        Highest overbound orders (thesis: 8 and 15).
    tightness_target : float
        Accept the lowest order with median ``|W| / gamma`` at most this.
    check_gssv : bool
        Also compute the smallest gamma by GSSV bisection and compare (Prop. 6.1).
    gssv_rtol : float
        Relative bracket of the bisection.
    fine_factor : int
        The truth is also checked on a grid this many times finer than the local spacing of the
        lines of all data sets together (:func:`~inferctl.validate.api.subdivided_grid_hz`).
    combine : {"intersection", "envelope"}
        How the data sets' consistent gammas combine at a shared line: the largest ``|Delta|``
        of the intersection of all their consistent sets at the Bonferroni level (default,
        :func:`~inferctl.validate.intersection.joint_consistent`), or the maximum over the data
        sets (before issue 16). The smallest gamma is always the maximum (Sec. 6.3).
    between_lines_zeta_safety : float
        The overbounds cover ``F gamma`` near the identified model's light modes, ``F`` the
        Lorentzian bound of a peak between two lines with the model's damping times this
        (:mod:`inferctl.validate.between_lines`); 0 (the default) turns it off.
    amplitude_sets : tuple of str
        Data sets measured at another excitation amplitude (the low-amplitude set of
        ``[validation] low_amplitude``).  A nonlinear plant has one best linear approximation
        per level, so these are not intersected with the others: at a shared line the set's
        ``gamma`` is the largest of the others' joint consistent ``gamma`` and each of these
        sets' own consistent ``gamma`` (docs/validation.md section 13).  With ``combine =
        "envelope"`` every set enters the maximum anyway.
    overbound_warp, overbound_slack_margin : float
        :attr:`~inferctl.validate.overbound.OverboundOptions.warp` and ``slack_margin`` of both
        overbound fits (0, 0: the fit in ``cos(omega ts)``, the default; 0.5 and 1e-6 the
        measured opt-in values; docs/overbound.md).
    """

    probability: float = 0.99
    bound: str = "consistent"
    simultaneous: bool = False
    max_order_u: int = 8
    max_order_z: int = 15
    tightness_target: float = 1.5
    check_gssv: bool = True
    gssv_rtol: float = 1e-9
    fine_factor: int = 10
    combine: str = "intersection"
    between_lines_zeta_safety: float = 0.0
    amplitude_sets: tuple[str, ...] = ()
    overbound_warp: float = 0.0
    overbound_slack_margin: float = 0.0


@dataclass(frozen=True, eq=False)
class DatasetGammas:
    """Per data set, on its own grid: both gammas of both blocks and diagnostics.

    ``kappa_u``, ``kappa_z``: disturbance inflation needed where the data contradict the model
    set (1 elsewhere); ``gssv_gamma_u``, ``gssv_gamma_z``: the bisection result (or empty);
    ``disturbance_bound``: radius of the disturbance model of each row ``z, y, u`` of the
    closed-loop column (per row, Fig. 6.5); ``plant``: the data's ``[Gz, Gy]`` (physical) and
    ``plant_radius`` its radius at the probability level (Fig. 6.6).
    """

    name: str
    freqs_hz: FArray
    gamma_u: FArray
    gamma_z: FArray
    gamma_u_consistent: FArray
    gamma_z_consistent: FArray
    kappa_u: FArray
    kappa_z: FArray
    gssv_gamma_u: FArray
    gssv_gamma_z: FArray
    n_periods: int
    disturbance_bound: FArray
    plant: CArray
    plant_radius: FArray


@dataclass(frozen=True, eq=False)
class Envelope:
    """The data sets combined per frequency, on the union of their grids (Hz).

    ``gamma_u``, ``gamma_z`` (smallest): the maximum over the data sets (Sec. 6.3).
    ``gamma_u_consistent``, ``gamma_z_consistent``: the intersection of the data sets'
    consistent sets (``ValidationOptions.combine = "intersection"``) or their maximum.
    """

    freqs_hz: FArray
    gamma_u: FArray
    gamma_z: FArray
    gamma_u_consistent: FArray
    gamma_z_consistent: FArray

    def selected(self, bound: str) -> tuple[FArray, FArray]:
        """``(gamma_u, gamma_z)`` of the selected bound."""
        if bound == "smallest":
            return self.gamma_u, self.gamma_z
        return self.gamma_u_consistent, self.gamma_z_consistent


@dataclass(frozen=True, eq=False)
class DataPoints:
    """Data of one data set for the band figures: ``[Gz, Gy]`` (physical) and ``[Nz, Ny, D]``."""

    freqs_hz: FArray
    plant: CArray
    factors: CArray


@dataclass(frozen=True, eq=False)
class TruthCheck:
    """The twin's true ``|Delta|`` against the bounds.

    ``coverage`` keys: ``gamma_u``, ``gamma_z``, ``gamma_u_consistent``, ``gamma_z_consistent``
    (fraction of the envelope's validation frequencies where ``|Delta_true| <= gamma``) and
    ``overbound_u``, ``overbound_z`` (fraction of the fine grid where ``|Delta_true| <= |W|``).
    ``outside`` has the same keys and lists the bands where the truth is outside.
    """

    freqs_hz: FArray
    delta_u: FArray
    delta_z: FArray
    fine_freqs_hz: FArray
    fine_delta_u: FArray
    fine_delta_z: FArray
    coverage: dict[str, float]
    coverage_per_dataset: dict[str, dict[str, float]]
    outside: dict[str, list[OutsideBand]]


@dataclass(frozen=True, eq=False)
class ValidationResult:
    """Everything the validation stage reports (issue 8, item 8), plus the arrays for the figures.

    Attributes
    ----------
    probability, bound : float, str
        The options used.
    dataset_names : tuple of str
        The data sets, in order.
    datasets : dict of str to DatasetGammas
        Per data set.
    envelope : Envelope
        Maximum over the data sets.
    overbound_u, overbound_z : Overbound
        Parametric overbounds of the selected bound.
    bands : ModelSetBands
        Nonparametric bands (envelope grid, selected bound; Fig. 6.10, 6.11).
    bands_parametric : ModelSetBands
        Bands of the overbound on the fine grid (Fig. 6.12).
    data_points : dict of str to DataPoints
        Measurement points for the band figures.
    truth : TruthCheck or None
        Against the twin's exact FRF (None for recorded data).
    gssv_max_abs_diff : dict of str to float
        ``max |gamma_bisection - gamma_exact| / scale`` per block over all data sets and the
        frequencies where both are finite (scale: the disc size at that frequency).
    bezout_max : float
        Largest Bezout residual over all grids.
    timings_s : dict of str to float
        Wall time of the steps.
    between_lines : BetweenLines or None
        The factors ``F`` the overbounds cover above ``gamma`` near light modes
        (:mod:`inferctl.validate.between_lines`); tightness is against ``gamma`` itself.
    """

    probability: float
    bound: str
    dataset_names: tuple[str, ...]
    datasets: dict[str, DatasetGammas]
    envelope: Envelope
    overbound_u: Overbound
    overbound_z: Overbound
    bands: ModelSetBands
    bands_parametric: ModelSetBands
    data_points: dict[str, DataPoints]
    truth: TruthCheck | None
    gssv_max_abs_diff: dict[str, float]
    bezout_max: float
    timings_s: dict[str, float]
    between_lines: BetweenLines | None = None


def _num(v: float) -> float | None:
    """Return a JSON number (None for inf/NaN, which strict JSON lacks)."""
    return float(v) if np.isfinite(v) else None


def _arr(x: FArray) -> list[float | None]:
    return [_num(v) for v in np.asarray(x, dtype=float)]


def _overbound_json(ob: Overbound) -> dict[str, Any]:
    return {"order": ob.order, "tightness_median": ob.tightness_median,
            "tightness_p90": ob.tightness_p90, "min_ratio": ob.min_ratio,
            "met_target": ob.met_target, "model": ob.zpk_hz(), "method": ob.method,
            "orders_tried": [int(v) for v in ob.orders_tried], "medians": _arr(ob.medians)}


def validation_to_json(res: ValidationResult) -> dict[str, Any]:
    """Return the ``validation`` section of ``results.json`` (issue 8, item 8), JSON-ready.

    Parameters
    ----------
    res : ValidationResult
        The result of :func:`~inferctl.validate.api.validate_model`.

    Returns
    -------
    dict
        Keys ``probability, bound, datasets, per_dataset, overbound_u, overbound_z, envelope,
        gssv_max_abs_diff, bezout_max, timings_s`` and, with a truth, ``coverage_truth,
        coverage_truth_per_dataset, truth_outside_hz``; inf/NaN become ``None`` (strict JSON).
    """
    out: dict[str, Any] = {
        "probability": res.probability,
        "bound": res.bound,
        "datasets": list(res.dataset_names),
        "per_dataset": {
            n: {"freqs_hz": _arr(d.freqs_hz), "gamma_u": _arr(d.gamma_u), "gamma_z": _arr(d.gamma_z),
                "gamma_u_consistent": _arr(d.gamma_u_consistent),
                "gamma_z_consistent": _arr(d.gamma_z_consistent), "n_periods": d.n_periods,
                "n_inconsistent_u": int(np.sum(d.kappa_u > 1)),
                "n_inconsistent_z": int(np.sum(d.kappa_z > 1))}
            for n, d in res.datasets.items()},
        "overbound_u": _overbound_json(res.overbound_u),
        "overbound_z": _overbound_json(res.overbound_z),
        "envelope": {"freqs_hz": _arr(res.envelope.freqs_hz), "gamma_u": _arr(res.envelope.gamma_u),
                     "gamma_z": _arr(res.envelope.gamma_z),
                     "gamma_u_consistent": _arr(res.envelope.gamma_u_consistent),
                     "gamma_z_consistent": _arr(res.envelope.gamma_z_consistent)},
        "gssv_max_abs_diff": res.gssv_max_abs_diff,
        "bezout_max": res.bezout_max,
        "timings_s": res.timings_s,
    }
    if res.between_lines is not None:
        bl = res.between_lines
        out["between_lines"] = {
            "zeta_safety": bl.zeta_safety, "n_lines_inflated": bl.n_inflated,
            "max_factor": float(np.max(bl.factor)),
            "modes": [{"f0_hz": r.f0_hz, "zeta": r.zeta} for r in bl.resonances]}
    if res.truth is not None:
        out["coverage_truth"] = dict(res.truth.coverage)
        out["coverage_truth_per_dataset"] = res.truth.coverage_per_dataset
        out["truth_outside_hz"] = {
            k: [{"f_lo_hz": b.f_lo_hz, "f_hi_hz": b.f_hi_hz, "n_points": b.n_points,
                 "max_ratio": _num(b.max_ratio)} for b in v] for k, v in res.truth.outside.items()}
    return out
