r"""One entry point: validate a model against the four data sets of Sec. 6.2.2 (thesis Ch. 6).

:func:`validate_model` chains the steps of Ch. 6 and of the issue: per data set the disturbance
model (6.29-6.34) and the exact smallest / consistent ``gamma`` of both blocks (disc geometry),
checked by the GSSV bisection (Def. 6.3, Prop. 6.1); the envelope over the data sets (Sec. 6.3);
the parametric overbounds; the model-set bands (App. B); and, for a twin, the truth.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from inferctl._parallel import map_tasks
from inferctl.design.weights import Weights
from inferctl.errors import DataError
from inferctl.experiment.datasets import ExperimentResult
from inferctl.validate.bands import model_set_bands
from inferctl.validate.between_lines import BetweenLines, between_line_factor, model_resonances
from inferctl.validate.disturbance import ValidationData, chi2_radius_factor, validation_data
from inferctl.validate.intersection import joint_consistent
from inferctl.validate.overbound import Overbound, OverboundOptions, fit_overbound
from inferctl.validate.perturbation import GammaResult, block_problem, exact_gamma
from inferctl.validate.result import (
    DataPoints,
    DatasetGammas,
    Envelope,
    TruthCheck,
    ValidationOptions,
    ValidationResult,
)
from inferctl.validate.ssv import bisection_gamma
from inferctl.validate.truth import TruthFrf, coverage, outside_bands, true_deltas
from inferctl.validate.youla import DualYoula, YoulaGrid, dual_youla_identified, youla_grid

__all__ = ["datasets_from_experiments", "subdivided_grid_hz", "validate_identified", "validate_model"]

FArray = NDArray[np.float64]


def datasets_from_experiments(experiments: Mapping[str, ExperimentResult]) -> dict[str, ValidationData]:
    """Build validation data sets from experiment results (e.g. ``run_validation_experiments``).

    Parameters
    ----------
    experiments : mapping of str to ExperimentResult
        The closed-loop experiments (``r_u`` excited), keyed by data-set name.

    Returns
    -------
    dict of str to ValidationData
        In physical coordinates, each on its own grid.
    """
    return {name: validation_data(r.frf, r.multisine, name) for name, r in experiments.items()}


def _per_dataset(dy: DualYoula, data: ValidationData, opt: ValidationOptions
                 ) -> tuple[DatasetGammas, dict[str, GammaResult], YoulaGrid, dict[str, float], DataPoints]:
    g = youla_grid(dy, data.omega_rad_s)
    ds = data if g.shaping is None else data.shaped(g.shaping)
    res: dict[str, GammaResult] = {}
    gssv: dict[str, FArray] = {}
    diff: dict[str, float] = {}
    for blk in ("u", "z"):
        pb = block_problem(g, ds, blk, probability=opt.probability, simultaneous=opt.simultaneous)
        ex = exact_gamma(pb)
        res[blk] = ex
        if opt.check_gssv:
            gb = bisection_gamma(pb, ex.discs, rtol=opt.gssv_rtol)
            scale = np.max(np.where(np.isfinite(ex.discs.radii),
                                    np.abs(ex.discs.centres) + ex.discs.radii, 0.0), axis=1)
            ok = np.isfinite(gb)
            diff[blk] = float(np.max(np.abs(gb[ok] - ex.smallest[ok]) / scale[ok], initial=0.0))
            gssv[blk] = gb
        else:
            gssv[blk] = np.zeros(0)
    fac = chi2_radius_factor(opt.probability)
    var = np.real(np.diagonal(data.covariance, axis1=1, axis2=2))
    col = data.column
    G = col[:, :2] / col[:, 2:3]
    # delta method: dG = (dc_zy - G dc_u) / c_u, with the (zy, u) cross covariance
    cross = data.covariance[:, :2, 2]
    jac_var = (var[:, :2] + np.abs(G) ** 2 * var[:, 2:3] - 2 * np.real(np.conj(G) * cross)) \
        / np.abs(col[:, 2:3]) ** 2
    jac_var = np.maximum(jac_var, 0.0)
    out = DatasetGammas(data.name, data.freqs_hz, res["u"].smallest, res["z"].smallest,
                        res["u"].consistent, res["z"].consistent, res["u"].kappa, res["z"].kappa,
                        gssv["u"], gssv["z"], data.n_periods, fac * np.sqrt(var), G,
                        fac * np.sqrt(jac_var))
    dk = g.Ne[:, 2]
    points = DataPoints(data.freqs_hz, G, ds.column / dk[:, None])
    return out, res, g, diff, points


def _envelope(per: Mapping[str, DatasetGammas]) -> Envelope:
    f_all = np.concatenate([d.freqs_hz for d in per.values()])
    key = np.round(f_all * 1e6).astype(np.int64)
    uniq, inv = np.unique(key, return_inverse=True)
    fields = ("gamma_u", "gamma_z", "gamma_u_consistent", "gamma_z_consistent")
    vals = {}
    for name in fields:
        v = np.concatenate([getattr(d, name) for d in per.values()])
        env = np.full(uniq.size, -np.inf)
        np.maximum.at(env, inv, v)
        vals[name] = env
    freqs = np.zeros(uniq.size)
    np.maximum.at(freqs, inv, f_all)
    return Envelope(freqs, vals["gamma_u"], vals["gamma_z"], vals["gamma_u_consistent"],
                    vals["gamma_z_consistent"])


def _joint_envelope(env: Envelope, exact: Mapping[str, Mapping[str, GammaResult]],
                    opt: ValidationOptions) -> Envelope:
    """Replace the envelope's consistent gammas by the data sets' joint consistent gamma.

    The sets of :attr:`ValidationOptions.amplitude_sets` (another excitation level) are not
    intersected: their own consistent gamma enters by the maximum at their lines.
    """
    levels = [n for n in opt.amplitude_sets if n in exact["u"]]
    joint = {}
    for block in ("u", "z"):
        same = {n: g for n, g in exact[block].items() if n not in levels}
        j = joint_consistent(same, opt.probability, simultaneous=opt.simultaneous)
        if j.freqs_hz.shape != env.freqs_hz.shape or not np.allclose(j.freqs_hz, env.freqs_hz,
                                                                    rtol=0, atol=1e-6):
            raise AssertionError("joint consistent grid differs from the envelope grid "
                                 "(an amplitude set needs lines the other data sets have)")
        g = j.gamma.copy()
        for name in levels:
            lv = exact[block][name]
            idx, _hit = _line_index(env.freqs_hz, lv.freqs_hz)  # all hit: the grids are equal
            g[idx] = np.maximum(g[idx], lv.consistent)
        joint[block] = g
    return Envelope(env.freqs_hz, env.gamma_u, env.gamma_z, joint["u"], joint["z"])


def _between_lines(dy: DualYoula, freqs_hz: FArray, opt: ValidationOptions) -> BetweenLines:
    """Factors ``F`` of the peaks between lines near the identified model's light modes."""
    if opt.between_lines_zeta_safety <= 0:
        return BetweenLines(freqs_hz, np.ones(freqs_hz.size), (), 0.0)
    modes = model_resonances(dy.plant, f_min_hz=float(freqs_hz.min()),
                             f_max_hz=float(freqs_hz.max()))
    return between_line_factor(freqs_hz, modes, zeta_safety=opt.between_lines_zeta_safety)


def _line_index(grid_hz: FArray, f_hz: FArray) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
    """Index of each frequency in a sorted grid of lines (to 1 uHz), and whether it is one."""
    key = np.round(grid_hz * 1e6).astype(np.int64)
    want = np.round(f_hz * 1e6).astype(np.int64)
    idx = np.clip(np.searchsorted(key, want), 0, key.size - 1)
    return idx, key[idx] == want


def _factor_at(between: BetweenLines, f_hz: FArray) -> FArray:
    """``F`` at frequencies that are lines of the envelope (1 at any other)."""
    idx, hit = _line_index(between.freqs_hz, f_hz)
    return np.where(hit, between.factor[idx], 1.0)


def _tightness_against(ob: Overbound, w: FArray, gamma: FArray, target: float) -> Overbound:
    """Return the overbound with its tightness measured against ``gamma`` itself (not ``F gamma``)."""
    pos = gamma > 0
    rat = ob.magnitude(w[pos]) / gamma[pos]
    med = float(np.median(rat))
    return dataclasses.replace(ob, tightness_median=med, tightness_p90=float(np.percentile(rat, 90)),
                               met_target=bool(med <= target))


def subdivided_grid_hz(freqs_hz: NDArray[np.float64], factor: int) -> NDArray[np.float64]:
    """Return the lines ``freqs_hz`` with every interval between two lines cut into ``factor``.

    The truth check (issue 16, item 4) must see what happens *between* the lines of every data
    set together, also where the dense fifth set makes them 0.05 Hz apart: a grid ``factor``
    times finer than the local line spacing, not than the first data set's.

    Parameters
    ----------
    freqs_hz : ndarray
        Excited lines in Hz (any order; duplicates ignored).
    factor : int
        Sub-intervals per interval (``>= 1``).

    Returns
    -------
    ndarray
        Sorted grid in Hz that contains every line.

    Examples
    --------
    >>> subdivided_grid_hz(np.array([1.0, 2.0, 2.5]), 2).tolist()
    [1.0, 1.5, 2.0, 2.25, 2.5]
    """
    f = np.unique(np.asarray(freqs_hz, dtype=float))
    if f.size < 2:
        return f
    t = np.arange(int(factor)) / int(factor)
    inner = (f[:-1, None] + np.diff(f)[:, None] * t[None, :]).ravel()
    return np.append(inner, f[-1])


def _truth(dy: DualYoula, truth: TruthFrf, env: Envelope, per: Mapping[str, DatasetGammas],
           obu: Overbound, obz: Overbound, opt: ValidationOptions) -> TruthCheck:
    w_env = 2 * np.pi * env.freqs_hz
    d_env = true_deltas(dy, truth, w_env)
    du, dz = np.abs(d_env.delta_u), np.abs(d_env.delta_z)
    f_fine = subdivided_grid_hz(env.freqs_hz, opt.fine_factor)
    d_fine = true_deltas(dy, truth, 2 * np.pi * f_fine)
    fu, fz = np.abs(d_fine.delta_u), np.abs(d_fine.delta_z)
    wu = obu.magnitude(2 * np.pi * f_fine)
    wz = obz.magnitude(2 * np.pi * f_fine)
    checks = {"gamma_u": (env.freqs_hz, du, env.gamma_u), "gamma_z": (env.freqs_hz, dz, env.gamma_z),
              "gamma_u_consistent": (env.freqs_hz, du, env.gamma_u_consistent),
              "gamma_z_consistent": (env.freqs_hz, dz, env.gamma_z_consistent),
              "overbound_u": (f_fine, fu, wu), "overbound_z": (f_fine, fz, wz)}
    cov = {k: coverage(t, b) for k, (_, t, b) in checks.items()}
    outside = {k: outside_bands(f, t, b) for k, (f, t, b) in checks.items()}
    per_ds = {}
    for name, d in per.items():
        dd = true_deltas(dy, truth, 2 * np.pi * d.freqs_hz)
        tu, tz = np.abs(dd.delta_u), np.abs(dd.delta_z)
        per_ds[name] = {"gamma_u": coverage(tu, d.gamma_u), "gamma_z": coverage(tz, d.gamma_z),
                        "gamma_u_consistent": coverage(tu, d.gamma_u_consistent),
                        "gamma_z_consistent": coverage(tz, d.gamma_z_consistent)}
    return TruthCheck(env.freqs_hz, du, dz, f_fine, fu, fz, cov, per_ds, outside)


def _fit_overbound_task(args: tuple[FArray, FArray, float, FArray, FArray, OverboundOptions]
                        ) -> Overbound:
    """:func:`fit_overbound` of one perturbation (module level: it may run in a worker process)."""
    w_all, gamma, ts, w_env, gamma_env, options = args
    return fit_overbound(w_all, gamma, ts, envelope_omega_rad_s=w_env, envelope_gamma=gamma_env,
                         options=options)


def validate_model(dy: DualYoula, datasets: Mapping[str, ValidationData], *,
                   options: ValidationOptions | None = None,
                   truth: TruthFrf | None = None) -> ValidationResult:
    """Validate the model set of ``dy`` against periodic closed-loop data sets (thesis Ch. 6).

    Parameters
    ----------
    dy : DualYoula
        The parametrization around the identified model (:func:`dual_youla_identified`).
    datasets : mapping of str to ValidationData
        The data sets in physical coordinates (e.g. :func:`datasets_from_experiments` of the
        four experiments of Sec. 6.2.2), each on its own grid.
    options : ValidationOptions, optional
        Probability level, selected bound, overbound orders.
    truth : callable, optional
        Exact FRF of the plant, ``truth(omega_rad_s) -> FrequencyResponse`` (2x1, physical),
        e.g. ``twin.frf``; enables :attr:`ValidationResult.truth`.

    Returns
    -------
    ValidationResult

    Raises
    ------
    DataError
        No data sets, an unknown ``bound``, or bad data (see the data-set constructors).

    Examples
    --------
    A closed-form model ``G = [5(s+3); 10] / ((s+1)(s+10))`` (Tustin, 1 kHz) in the loop with
    ``K = 2(s+2)/(s(0.05 s+1))``; the "plant" is the model with 10 % more gain, and the data
    set is its exact closed-loop column ``[z; y; u] / r_u = [Gz; Gy; 1] / (1 + K Gy)`` with a
    disturbance of standard deviation ``1e-4``.  The reference is the disturbance model's
    statement (Def. 6.2): the consistent set contains the true perturbation at every frequency:

    >>> import control
    >>> import numpy as np
    >>> from inferctl.design import Weights
    >>> from inferctl.design.problems import shaped_controller
    >>> from inferctl.lti.frd import FrequencyResponse
    >>> from inferctl.validate import (ValidationData, ValidationOptions, dual_youla_identified,
    ...                                validate_model)
    >>> def beam(gain):                                   # u -> [z, y]
    ...     sys = control.ss([[0, 1], [-10, -11]], [[0], [1]], [[15 * gain, 5 * gain], [10 * gain, 0]],
    ...                      [[0], [0]])
    ...     return control.c2d(sys, 1e-3, "tustin")
    >>> model, truth = beam(1.0), beam(1.1)
    >>> K = control.c2d(control.ss(control.tf([2, 4], [0.05, 1, 0])), 1e-3, "tustin")
    >>> w = Weights(w1=control.tf([1.0], [1.0]), alpha=2.0)
    >>> dy = dual_youla_identified(model, shaped_controller(K, w), w)
    >>> om = 2 * np.pi * np.geomspace(0.1, 200.0, 60)
    >>> Gt = FrequencyResponse.from_system(truth, om).data[:, :, 0]
    >>> S = 1 / (1 + FrequencyResponse.from_system(K, om).data[:, 0, 0] * Gt[:, 1])
    >>> col = np.stack([Gt[:, 0] * S, Gt[:, 1] * S, S], axis=1)
    >>> cov = np.broadcast_to(1e-8 * np.eye(3), (om.size, 3, 3)).astype(complex)
    >>> data = {"exact": ValidationData("exact", om, col, cov, 10)}
    >>> res = validate_model(dy, data, options=ValidationOptions(max_order_u=2, max_order_z=2),
    ...                      truth=lambda w: FrequencyResponse.from_system(truth, w))
    >>> res.truth.coverage["gamma_u_consistent"], res.truth.coverage["gamma_z_consistent"]
    (1.0, 1.0)
    """
    opt = options or ValidationOptions()
    if opt.bound not in ("consistent", "smallest"):
        raise DataError(f"bound must be 'consistent' or 'smallest', got {opt.bound!r}")
    if opt.combine not in ("intersection", "envelope"):
        raise DataError(f"combine must be 'intersection' or 'envelope', got {opt.combine!r}")
    if not datasets:
        raise DataError("validate_model needs at least one data set")
    t0 = time.perf_counter()
    per, grids_bez, diffs, points = {}, [], {"u": 0.0, "z": 0.0}, {}
    exact: dict[str, dict[str, GammaResult]] = {"u": {}, "z": {}}
    for name, data in datasets.items():
        d, res, g, diff, pts = _per_dataset(dy, data, opt)
        per[name], points[name] = d, pts
        exact["u"][name], exact["z"][name] = res["u"], res["z"]
        grids_bez.append(g.bezout_max)
        for k, v in diff.items():
            diffs[k] = max(diffs[k], v)
    t1 = time.perf_counter()
    env = _envelope(per)
    joint = opt.bound == "consistent" and opt.combine == "intersection"
    if joint:
        env = _joint_envelope(env, exact, opt)
    gu_sel, gz_sel = env.selected(opt.bound)
    ts = float(dy.dt)
    w_env = 2 * np.pi * env.freqs_hz
    if joint:
        # the set is the intersection: W covers its gamma per line (not every data set's)
        w_all, gu_all, gz_all = w_env, gu_sel, gz_sel
    else:
        w_all = np.concatenate([2 * np.pi * d.freqs_hz for d in per.values()])
        sel_u = "gamma_u" if opt.bound == "smallest" else "gamma_u_consistent"
        sel_z = "gamma_z" if opt.bound == "smallest" else "gamma_z_consistent"
        gu_all = np.concatenate([getattr(d, sel_u) for d in per.values()])
        gz_all = np.concatenate([getattr(d, sel_z) for d in per.values()])
    between = _between_lines(dy, env.freqs_hz, opt)
    # the fit covers F gamma (the peaks between the lines near light modes); F = 1 elsewhere
    f_all = _factor_at(between, w_all / (2 * np.pi))
    # the two fits are independent: W_z's in a worker process beside W_u's (inferctl._parallel)
    def fit_options(max_order: int) -> OverboundOptions:
        return OverboundOptions(max_order, opt.tightness_target, warp=opt.overbound_warp,
                                slack_margin=opt.overbound_slack_margin)

    fit_u, fit_z = map_tasks(_fit_overbound_task, [
        (w_all, gu_all * f_all, ts, w_env, gu_sel * between.factor, fit_options(opt.max_order_u)),
        (w_all, gz_all * f_all, ts, w_env, gz_sel * between.factor, fit_options(opt.max_order_z))])
    obu = _tightness_against(fit_u, w_env, gu_sel, opt.tightness_target)
    obz = _tightness_against(fit_z, w_env, gz_sel, opt.tightness_target)
    t2 = time.perf_counter()
    bands = model_set_bands(youla_grid(dy, w_env), gu_sel, gz_sel)
    first = next(iter(per.values())).freqs_hz
    step = float(np.median(np.diff(first))) / opt.fine_factor
    f_fine = np.arange(env.freqs_hz.min(), env.freqs_hz.max() + step / 2, step)
    w_fine = 2 * np.pi * f_fine
    bands_par = model_set_bands(youla_grid(dy, w_fine), obu.magnitude(w_fine), obz.magnitude(w_fine))
    tc = None if truth is None else _truth(dy, truth, env, per, obu, obz, opt)
    t3 = time.perf_counter()
    return ValidationResult(
        opt.probability, opt.bound, tuple(datasets), per, env, obu, obz, bands, bands_par, points,
        tc, diffs, float(max(grids_bez)),
        {"gammas": t1 - t0, "overbounds": t2 - t1, "bands_truth": t3 - t2, "total": t3 - t0},
        between)


def validate_identified(model: object, shaped_controller: object, weights: Weights,
                        experiments: Mapping[str, ExperimentResult], *,
                        options: ValidationOptions | None = None,
                        truth: TruthFrf | None = None) -> ValidationResult:
    """Validate an identified model in the coordinates of its identification (pipeline helper).

    Parameters
    ----------
    model : control.StateSpace
        Identified physical model ``u -> [z, y]`` (``IdentificationStage.model``).
    shaped_controller : control.StateSpace
        ``Ks = W1^{-1} K_exp`` (``IdentificationStage.Ks_exp``).
    weights : Weights
        The identification weights.
    experiments : mapping of str to ExperimentResult
        The validation experiments (``run_validation_experiments``), any number.
    options : ValidationOptions, optional
        See :class:`ValidationOptions`.
    truth : callable, optional
        Exact FRF of the physical plant (``twin.frf``); None for recorded data.

    Returns
    -------
    ValidationResult

    Raises
    ------
    AssumptionError
        ``"K_exp stabilizes the model"`` if Thm 6.1's premise fails.
    """
    dy = dual_youla_identified(model, shaped_controller, weights)
    return validate_model(dy, datasets_from_experiments(experiments), options=options, truth=truth)
