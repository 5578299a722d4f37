"""Typed schema of the run configuration: types, ranges and cross-field rules.

Own validator rather than pydantic/msgspec: the configuration is one small nested TOML table,
and one table of :class:`Key` records drives three things at once: the strict type and range
checks, the cross-field rules (which need the twin's sampling time and the excitation grid),
and the comment of each key in ``inferctl config``.  A library model would duplicate the
descriptions and still need the cross-field code; no runtime dependency is added.

Every message reads ``key = value: rule; fix: what to write instead``.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inferctl.errors import DataError
from inferctl.experiment.schedule import periods_per_realization
from inferctl.plant.channels import channels_from_mapping
from inferctl.plant.twin import TwinParams
from inferctl.plant.twin_config import TWIN_PARAM_SPECS, twin_param_docs, twin_params_from_mapping

__all__: list[str] = []

#: Periods used for the FRF covariance below which a warning is given: with fewer, the
#: sample covariance of the periods is too noisy to weight the fit (2 periods gave an FRF
#: error of 0.40 against the truth, Sec. 2.2.3 used 1190).
MIN_USEFUL_PERIODS = 10
#: Values of ``plant.kind``.
PLANT_KINDS = ("twin", "recorded")


@dataclass(frozen=True)
class Key:
    """Schema of one configuration key.

    Attributes
    ----------
    kind : str
        ``"int"``, ``"float"``, ``"bool"``, ``"choice"``, ``"order"`` (integer or ``"auto"``),
        ``"int_pair"`` (``[lo, hi]`` or ``[]``) or ``"path"`` (a string naming a folder).
    unit : str
        Unit shown in ``inferctl config`` (``"Hz"``, ``"s"``, ``"-"``, ...).
    meaning : str
        One line.
    lo, hi : float or None
        Bounds; ``lo_open``/``hi_open`` make them strict.
    choices : tuple of str
        Allowed strings of a ``"choice"`` key.
    """

    kind: str
    unit: str
    meaning: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()

    def range_text(self) -> str:
        """Return the allowed range as text, e.g. ``"> 0"`` or ``">= 0 and <= 1"``."""
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return " | ".join(f'"{c}"' for c in self.choices)
        if self.kind == "path":
            return "a string (a folder path)"
        if self.kind == "channels":
            return "a preset name or a table (plant.channels.channels_from_mapping)"
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {_num(self.lo)}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {_num(self.hi)}")
        text = " and ".join(parts) or "any"
        if self.kind == "order":
            return f'"auto" or an integer {text}'
        if self.kind == "int_pair":
            return f"[lo, hi] of integers {text}, lo <= hi"
        return ("an integer " if self.kind == "int" else "a finite number ") + text


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e16 else f"{x:g}"


KEYS: dict[str, Key] = {
    "seed": Key("int", "-", "master seed; same seed, same results", lo=0, hi=2**32 - 1),
    "twin.noise": Key("bool", "-", "sensor noise, quantization and drift of the twin on/off"),
    "twin.nonlinearity": Key("bool", "-", "hardening bracket spring of the twin on/off"),
    "experiment.period_s": Key("float", "s", "multisine period (frequency resolution 1/period)",
                               lo=0.0, lo_open=True, hi=3600.0),
    "experiment.duration_s": Key("float", "s", "identification experiment length, an integer "
                                 "number of periods", lo=0.0, lo_open=True, hi=1e6),
    "experiment.n_transient_periods": Key("int", "periods", "leading periods dropped as transient",
                                          lo=0, hi=10**5),
    "experiment.f_min_hz": Key("float", "Hz", "lowest excited harmonic", lo=0.0, lo_open=True),
    "experiment.f_max_hz": Key("float", "Hz", "highest excited harmonic, below Nyquist",
                               lo=0.0, lo_open=True),
    "experiment.rms_a": Key("float", "A", "rms of the excitation of r_u", lo=0.0, lo_open=True, hi=100.0),
    "experiment.phases": Key("choice", "-", "multisine phases",
                             choices=("random", "schroeder", "crest")),
    "experiment.n_realizations": Key("int", "-", "random-phase realizations the experiment is split "
                                     "into, averaged to the BLA (1: the thesis's one realization)",
                                     lo=1, hi=1000),
    "experiment.detection_duration_s": Key("float", "s", "nonlinear-distortion detection experiment "
                                           "before the identification (n_realizations random-phase "
                                           "realizations); 0: none, no shaping", lo=0.0, hi=1e6),
    "experiment.distortion_ratio_max": Key("float", "-", "lines whose predicted (noise + distortion) / "
                                           "noise variance ratio exceeds this get a lower amplitude; "
                                           "0: off", lo=0.0, hi=1e6),
    "experiment.min_amplitude_scale": Key("float", "-", "smallest amplitude factor of a shaped line",
                                          lo=0.0, lo_open=True, hi=1.0),
    "experiment.frf_error_f_max_hz": Key("float", "Hz", "upper frequency of the FRF error vs the "
                                         "twin's truth (report only)", lo=0.0, lo_open=True),
    "kexp.fz_hz": Key("float", "Hz", "K_exp lead zero (eq. 4.19)", lo=0.0, lo_open=True),
    "kexp.fp_hz": Key("float", "Hz", "K_exp lead pole (eq. 4.19)", lo=0.0, lo_open=True),
    "kexp.fi_hz": Key("float", "Hz", "K_exp integrator zero (eq. 4.19)", lo=0.0, lo_open=True),
    "kexp.fr_hz": Key("float", "Hz", "K_exp roll-off pole (eq. 4.19)", lo=0.0, lo_open=True),
    "kexp.crossover_hz": Key("float", "Hz", "first crossover of |Gy K_exp| (Sec. 4.5.2)",
                             lo=0.0, lo_open=True),
    "kexp.min_gain_margin_db": Key("float", "dB", "smallest accepted gain margin of K_exp",
                                   lo=0.0, hi=60.0),
    "kexp.min_phase_margin_deg": Key("float", "deg", "smallest accepted phase margin of K_exp",
                                     lo=0.0, hi=90.0),
    "kexp.max_sensitivity_db": Key("float", "dB", "largest accepted max |S| (the modulus margin)",
                                   lo=0.0, lo_open=True, hi=60.0),
    "kexp.pilot_assumed_delay_samples": Key("float", "samples", "extra delay assumed on the FEM "
                                            "model for the pilot gain", lo=0.0, hi=1000.0),
    "kexp.pilot_min_gain_margin_db": Key("float", "dB", "gain margin of the pilot on the delayed "
                                         "FEM model", lo=0.0, hi=60.0),
    "kexp.min_crossover_ratio": Key("float", "-", "lowest accepted crossover, fraction of "
                                    "crossover_hz", lo=0.0, lo_open=True, hi=1.0),
    "kexp.pilot_max_abs_u": Key("float", "A", "a pilot run beyond this |u| is unbounded",
                                lo=0.0, lo_open=True),
    "kexp.pilot_periodicity_tol": Key("float", "-", "rms(last - previous period) / rms(last period) "
                                      "of a periodic pilot", lo=0.0, lo_open=True),
    "kexp.max_pilot_attempts": Key("int", "-", "pilots tried; each failed one halves the gain",
                                   lo=1, hi=100),
    "weights.w1_fz_hz": Key("float", "Hz", "W1 lead zero (Sec. 4.5.2)", lo=0.0, lo_open=True),
    "weights.w1_fp_hz": Key("float", "Hz", "W1 lead pole", lo=0.0, lo_open=True),
    "weights.w1_fi_hz": Key("float", "Hz", "W1 integrator zero", lo=0.0, lo_open=True),
    "weights.w1_fr_hz": Key("float", "Hz", "W1 roll-off pole", lo=0.0, lo_open=True),
    "weights.w1_bandwidth_hz": Key("float", "Hz", "crossover the W1 gain is set for", lo=0.0, lo_open=True),
    "weights.alpha": Key("float", "-", "scaling of the r_y channel (eq. 3.14)", lo=0.0, lo_open=True),
    "weights.tr_fb_hz": Key("float", "Hz", "bandwidth of the reference filter Tr", lo=0.0, lo_open=True),
    "weights.beta1": Key("float", "-", "W scaling beta1 (Sec. 4.5.2)", lo=0.0, lo_open=True),
    "weights.beta2": Key("float", "-", "V scaling beta2 (Sec. 4.5.2)", lo=0.0, lo_open=True),
    "weights.criterion": Key("choice", "-", 'nine-block criterion: "tracking" forces z to track r_z '
                             'at DC in the synthesis (docs/tracking.md); "thesis": eq. (3.14) as '
                             "printed, for one-to-one comparison with Tables 5.1/7.1",
                             choices=("tracking", "thesis")),
    "weights.tracking_corner_hz": Key("float", "Hz", "corner of the reference weight W_r of the "
                                      "tracking criterion (|W_r| = 1 above it)", lo=0.0, lo_open=True),
    "weights.tracking_dc_gain": Key("float", "-", "DC gain of W_r: bounds the static z error by "
                                    "J/(beta1 g0 sqrt(alpha^2 beta2^2 + kappa^2))", lo=1.0,
                                    lo_open=True, hi=1e6),
    "synthesis.gamma_rel_tol": Key("float", "-", "relative tolerance of the gamma bisection",
                                   lo=0.0, lo_open=True, hi=0.1),
    "identification.order": Key("order", "-", 'model order (thesis: 9) or "auto" (order scan)', lo=1),
    "identification.n_lawson": Key("int", "iterations", "Lawson iterations of the final fit "
                                   "(eq. 4.10)", lo=1, hi=10000),
    "identification.order_range": Key("int_pair", "-", 'orders of the scan for order = "auto"', lo=1),
    "step.step_m": Key("float", "m", "reference step in r_z (Fig. 5.4)", lo=0.0, lo_open=True, hi=1.0),
    "step.t_step_s": Key("float", "s", "time of the step", lo=0.0),
    "step.t_end_s": Key("float", "s", "end of the step simulation", lo=0.0, lo_open=True, hi=100.0),
    "validation.probability": Key("float", "-", "probability level of the disturbance model "
                                  "(eq. 6.32; thesis 0.99)", lo=0.0, hi=1.0, lo_open=True, hi_open=True),
    "validation.bound": Key("choice", "-", "gamma the overbounds cover: the largest consistent "
                            "|Delta| or the thesis's smallest (Prop. 6.1)",
                            choices=("consistent", "smallest")),
    "validation.combine": Key("choice", "-", "how the data sets' consistent sets combine at a "
                              "shared line: their intersection at the Bonferroni level, or the "
                              "maximum over them (before issue 16)",
                              choices=("intersection", "envelope")),
    "validation.between_lines_zeta_safety": Key(
        "float", "-", "the overbounds cover a peak between two lines near each light mode of "
        "the identified model (Lorentzian bound) with the model's damping times this; 0: off "
        "(the default)",
        lo=0.0, hi=1.0),
    "validation.disturbance_variance": Key("choice", "-", "variance the disturbance model of the "
                                           "single-realization data sets bounds: the noise (thesis), "
                                           "or noise plus the detection's nonlinear distortion",
                                           choices=("noise", "noise+distortion")),
    "validation.n_periods": Key("int", "periods", "periods per validation data set (Sec. 6.2.2)",
                                lo=2, hi=10**6),
    "validation.max_order_u": Key("int", "-", "order of the overbound W_u (thesis: 8; lower only if no fit)",
                                  lo=1, hi=40),
    "validation.max_order_z": Key("int", "-", "order of the overbound W_z (thesis: 15; lower only if no fit)",
                                  lo=1, hi=40),
    "validation.dense_period_s": Key("float", "s", "period of the fifth data set, dense lines every "
                                     "1/T Hz at low frequency (0: no fifth set; issue 16)", lo=0.0,
                                     hi=1000.0),
    "validation.dense_f_max_hz": Key("float", "Hz", "highest line of the dense fifth data set",
                                     lo=0.0, lo_open=True, hi=1e5),
    "validation.low_amplitude": Key("float", "-", "amplitude of a sixth data set, the identification "
                                    "input scaled by this (0: none; the set then covers the plant at "
                                    "that level too; issue 16)", lo=0.0, hi=1.0, hi_open=True),
    "validation.overbound_warp": Key("float", "-", "warp a of the overbound fits' variable, "
                                     "theta' = arg((z - a)/(1 - a z)) (0: none; 0.5 with margin "
                                     "1e-7 made W_z the same on two BLAS kernels; docs/overbound.md)",
                                     lo=0.0, hi=1.0, hi_open=True),
    "validation.overbound_slack_margin": Key("float", "-", "relative slack a cap of the overbound "
                                             "LPs needs to count as feasible (0: positive)",
                                             lo=0.0, hi=1e-3),
    "validation.tightness_target": Key("float", "-", "median |W|/gamma reported as met "
                                       "(met_target)", lo=1.0, lo_open=True, hi=100.0),
    # [robust] (thesis Ch. 7; stage robust)
    "robust.dk_max_iter": Key("int", "iterations", "bound on D-K iterations per design (eq. 7.6)",
                              lo=1, hi=30),
    "robust.dscale_max_order": Key("int", "-", "highest order of a fitted D-scale", lo=0, hi=8),
    "robust.dk_rel_tol": Key("float", "-", "D-K stops when the best peak improves by less",
                             lo=0.0, lo_open=True, hi=1.0, hi_open=True),
    "robust.dk_max_stall": Key("int", "iterations", "D-K stops after this many without improvement",
                               lo=1, hi=30),
    "robust.kstep_gamma_rel_tol": Key("float", "-", "gamma bisection tolerance of each K-step",
                                      lo=0.0, lo_open=True, hi=0.1),
    "robust.kstep_suboptimal": Key("float", "-", "each K-step's controller at this factor times "
                                   "its gamma bracket's upper end (1 = the edge)", lo=1.0, hi=2.0),
    "robust.dscale_fit_loss_tol": Key("float", "-", "D-step: lowest D-scale order whose fitted-D "
                                      "peak is within this of the optimal D's", lo=0.0,
                                      lo_open=True, hi=0.1),
    "robust.certify": Key("bool", "-", "certify J_WC over all frequencies ([lower, upper])"),
    "robust.n_freq": Key("int", "-", "analysis grid (0.1 Hz to Nyquist, log-spaced)", lo=20, hi=2000),
    "robust.dc_tracking": Key("bool", "-", "also grade K9_RP_dc = [c K1, K2]"),
    "robust.reduce": Key("bool", "-", "reduce K4_RP, K9_RP (coprime balanced truncation)"),
    "robust.reduce_rel_tol": Key("float", "-", "reduced J_WC within this of the full (issue 9: 0.02)",
                                 lo=0.0, lo_open=True, hi=1.0, hi_open=True),
    # [plant] (issue 10: the twin or a real setup's records; CLI --plant/--data override it)
    "plant.kind": Key("choice", "-", "the plant of the run: the digital twin or recorded data",
                      choices=PLANT_KINDS),
    "plant.data_dir": Key("path", "-", 'plan folder of "inferctl plan" with records/ (kind = '
                          '"recorded"), relative to the config file\'s folder'),
    # [plant] channels and [mimo] (issue 20: the MIMO graph, pipeline/mimo_graph.py)
    "plant.channels": Key("channels", "-", 'inputs, measured outputs, performance: "siso" (the '
                          'thesis loop), "a1_a3", "over_actuated" or a [plant.channels] table'),
    "mimo.period_s": Key("float", "s", "MIMO multisine period", lo=0.0, lo_open=True, hi=3600.0),
    "mimo.f_min_hz": Key("float", "Hz", "lowest excited MIMO line", lo=0.0, lo_open=True),
    "mimo.f_max_hz": Key("float", "Hz", "highest excited MIMO line, below Nyquist", lo=0.0,
                         lo_open=True),
    "mimo.rms_a": Key("float", "A", "rms of each input's excitation", lo=0.0, lo_open=True, hi=100.0),
    "mimo.matrix": Key("choice", "-", "orthogonal design across the experiments",
                       choices=("dft", "hadamard")),
    "mimo.n_periods": Key("int", "periods", "periods per identification experiment", lo=2, hi=10**5),
    "mimo.n_transient_periods": Key("int", "periods", "leading periods dropped per experiment",
                                    lo=0, hi=10**5),
    "mimo.validation_n_periods": Key("int", "periods", "periods per validation experiment", lo=2,
                                     hi=10**5),
    "mimo.nu_range": Key("int_pair", "-", "column degrees [lo, hi] of the order scan (orders m * nu)",
                         lo=1, hi=100),
    "mimo.n_lawson": Key("int", "iterations", "Lawson iterations per MIMO fit (eq. 4.10)", lo=1,
                         hi=10000),
    "mimo.max_gn": Key("int", "iterations", "Levenberg-Marquardt iterations per Lawson step", lo=0,
                       hi=1000),
    "mimo.bandwidth_hz": Key("float", "Hz", "crossover of each decoupled loop's weight", lo=0.0,
                             lo_open=True),
    "mimo.null_scale": Key("float", "-", "static weight of the null directions (over-actuation)",
                           lo=0.0, lo_open=True, hi=1e6),
    "mimo.gamma_rel_tol": Key("float", "-", "gamma bisection tolerance of K4_NP, K9_NP", lo=0.0,
                              lo_open=True, hi=0.1),
    "mimo.probability": Key("float", "-", "probability of the consistent ellipsoids", lo=0.0,
                            hi=1.0, lo_open=True, hi_open=True),
    "mimo.quantile": Key("choice", "-", "ellipsoid radius: estimated (hotelling) or known (chi2) "
                         "covariance", choices=("hotelling", "chi2")),
    "mimo.overbound_max_order": Key("int", "-", "order cap of the scalar overbounds", lo=1, hi=40),
    "mimo.column_scaling": Key("bool", "-", "static column scaling of Delta_u before its overbound"),
    "mimo.dk_max_iter": Key("int", "iterations", "D-K iterations per MIMO robust design", lo=1,
                            hi=30),
    "mimo.dk_max_order": Key("int", "-", "highest order of a fitted D-scale", lo=0, hi=8),
    "mimo.dk_stride": Key("int", "-", "D-K on every dk_stride-th validation line", lo=1, hi=100),
    "mimo.robust_problems": Key("choice", "-", "robust designs: K9_RP and K4_RP, or one of them",
                                choices=("both", "nine", "four")),
    "mimo.compare": Key("bool", "-", "also compare SISO / a1_a3 / over_actuated under one z "
                        "specification on the twin's truth (issue 20 item 6; ~6 min)"),
}


def twin_default(key: str) -> Any:
    """Return the default of a ``[twin.params]`` key (dotted for ``material``/``geometry``).

    Parameters
    ----------
    key : str
        E.g. ``"zeta_flexible"`` or ``"material.density_kg_m3"``.

    Returns
    -------
    object
        The :class:`~inferctl.plant.twin.TwinParams` default (a list for a tuple).
    """
    obj: Any = TwinParams()
    for part in key.split("."):
        obj = getattr(obj, part)
    return list(obj) if isinstance(obj, tuple) else obj


def describe_key(full: str) -> list[str]:
    """Comment lines for one key of ``inferctl config`` (unit, meaning, allowed range).

    Parameters
    ----------
    full : str
        Dotted key, e.g. ``"experiment.f_max_hz"``; ``"twin.params"`` gives the commented-out
        list of the twin's scalar parameters.

    Returns
    -------
    list of str
        TOML comment lines (empty for a key without a schema entry).
    """
    if full == "twin.params":
        out = ["# Every parameter of the twin (TwinParams), with its default (uncomment to change):"]
        for key, doc in twin_param_docs().items():
            out.append(f"# {key} = {_show(twin_default(key))}    # {doc}")
        return out
    k = KEYS.get(full)
    if k is None:
        return []
    return [f"# {full.rsplit('.', 1)[-1]}: {k.meaning} [{k.unit}]; allowed: {k.range_text()}"]


def _show(val: Any) -> str:
    if isinstance(val, list):
        return "[" + ", ".join(_show(x) for x in val) + "]"
    if isinstance(val, bool):
        return "true" if val else "false"
    if isinstance(val, str):
        return f'"{val}"'
    if isinstance(val, float) and not math.isfinite(val):
        return {math.inf: "inf", -math.inf: "-inf"}.get(val, "nan")
    if isinstance(val, dict):
        return "a table"
    return repr(val)


def _type_name(v: Any) -> str:
    names = {bool: "a boolean", str: "a string", float: "a float", list: "a list", dict: "a table"}
    return names.get(type(v), type(v).__name__)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return (isinstance(v, (int, float)) and not isinstance(v, bool)
            and math.isfinite(v) and abs(v) < 1e300)


def _in_range(k: Key, v: float) -> bool:
    if k.lo is not None and (v <= k.lo if k.lo_open else v < k.lo):
        return False
    return not (k.hi is not None and (v >= k.hi if k.hi_open else v > k.hi))


def _check_key(full: str, k: Key, v: Any, default: Any) -> tuple[Any, str | None]:
    """Return ``(converted value, problem or None)``."""
    bad = f"{full} = {_show(v)}: must be {k.range_text()}"
    fix = f"; fix: e.g. {full} = {_show(default)}"
    if k.kind == "bool":
        return (v, None) if isinstance(v, bool) else (v, bad + fix)
    if k.kind == "choice":
        return (v, None) if isinstance(v, str) and v in k.choices else (v, bad + fix)
    if k.kind == "path":
        return (v, None) if isinstance(v, str) else (v, f"{bad} (got {_type_name(v)}){fix}")
    if k.kind == "order":
        if v == "auto":
            return v, None
        if not _is_int(v):
            return v, f"{bad} (got {_type_name(v)}){fix}"
        return (v, None) if _in_range(k, v) else (v, bad + fix)
    if k.kind == "int_pair":
        if not isinstance(v, list) or (v and (len(v) != 2 or not all(_is_int(x) for x in v))):
            return v, f"{bad}{fix}"
        if v and not (_in_range(k, v[0]) and v[0] <= v[1]):
            lo, hi = v
            return v, f"{bad} (order_range must be ascending); fix: {full} = [{min(lo, hi)}, {max(lo, hi)}]"
        return v, None
    if k.kind == "int":
        if not _is_int(v):
            if isinstance(v, float):
                hint = " (got a float; it would be truncated)" if math.isfinite(v) else ""
            else:
                hint = f" (got {_type_name(v)})"
            return v, bad + hint + fix
        return (v, None) if _in_range(k, v) else (v, bad + fix)
    # float: integers accepted and converted
    if not _is_num(v):
        return v, bad + fix
    return (float(v), None) if _in_range(k, float(v)) else (v, bad + fix)


def _generic(full: str, v: Any, default: Any) -> tuple[Any, str | None]:
    """Check a key without a schema entry: same type as its default, finite numbers."""
    fix = f"; fix: e.g. {full} = {_show(default)}"
    if isinstance(default, bool):
        return (v, None) if isinstance(v, bool) else (v, f"{full} = {_show(v)}: must be true or false{fix}")
    if _is_int(default):
        return (v, None) if _is_int(v) else (v, f"{full} = {_show(v)}: must be an integer{fix}")
    if isinstance(default, float):
        return ((float(v), None) if _is_num(v)
                else (v, f"{full} = {_show(v)}: must be a finite number{fix}"))
    if isinstance(default, str):
        return (v, None) if isinstance(v, str) else (v, f"{full} = {_show(v)}: must be a string{fix}")
    if isinstance(default, list):
        return (v, None) if isinstance(v, list) else (v, f"{full} = {_show(v)}: must be a list{fix}")
    return v, None


def _check_twin_params(params: dict[str, Any], errors: list[str]) -> dict[str, Any]:
    """Check ``[twin.params]`` against :data:`~inferctl.plant.twin_config.TWIN_PARAM_SPECS`."""
    flat: dict[str, Any] = {}
    for k, v in params.items():
        if k in ("material", "geometry") and isinstance(v, dict):
            flat.update({f"{k}.{k2}": v2 for k2, v2 in v.items()})
        else:
            flat[k] = v
    n_before = len(errors)
    for key, v in flat.items():
        full = f"twin.params.{key}"
        spec = TWIN_PARAM_SPECS.get(key)
        if spec is None:
            errors.append(f"{full} is not a parameter of the twin (value {_show(v)}); fix: use one of "
                          f"{sorted(TWIN_PARAM_SPECS)} (listed by 'inferctl config')")
            continue
        default = twin_default(key)
        if spec.kind == "floats":
            n = spec.length
            ok = (isinstance(v, list) and (n is None or len(v) == n)
                  and all(_is_num(x) and spec.lo <= x <= spec.hi for x in v))
            if not ok:
                errors.append(f"{full} = {_show(v)}: must be a list of {n or 'any number of'} finite numbers "
                              f"in [{_num(spec.lo)}, {_num(spec.hi)}] ({spec.doc}); fix: e.g. {full} = "
                              f"{_show(default)}")
            continue
        key_spec = Key("int" if spec.kind == "int" else "float", "-", spec.doc, lo=spec.lo, hi=spec.hi)
        _, problem = _check_key(full, key_spec, v, default)
        if problem:
            errors.append(problem)
    if len(errors) == n_before:
        try:
            twin_params_from_mapping(params)
        except DataError as exc:
            errors.append(f"{exc}; fix: see the [twin.params] list of 'inferctl config'")
    return params


def _check_channels(v: Any, errors: list[str]) -> Any:
    """Check ``plant.channels``: a preset or a table (``plant.channels.channels_from_mapping``)."""
    if not isinstance(v, (str, dict)):
        errors.append(f"plant.channels = {_show(v)}: must be a preset name or a [plant.channels] "
                      'table; fix: plant.channels = "siso" (or "a1_a3", "over_actuated")')
        return v
    try:
        channels_from_mapping(v)
    except DataError as exc:
        errors.append(f"plant.channels = {_show(v) if isinstance(v, str) else 'a table'}: {exc}; "
                      'fix: a preset ("siso", "a1_a3", "over_actuated") or a table of inputs, '
                      "outputs, performance")
    return v


def _walk(cfg: dict[str, Any], base: dict[str, Any], errors: list[str], path: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, v in cfg.items():
        full = f"{path}.{key}" if path else key
        default = base.get(key)
        if full == "twin.params":
            out[key] = _check_twin_params(v, errors)
        elif full == "plant.channels":
            out[key] = _check_channels(v, errors)
        elif isinstance(default, dict):
            out[key] = _walk(v, default, errors, full)
        else:
            spec = KEYS.get(full)
            conv, problem = _check_key(full, spec, v, default) if spec else _generic(full, v, default)
            if problem:
                errors.append(problem)
            out[key] = conv
    return out


def _nyquist_hz(cfg: dict[str, Any]) -> float:
    ts = cfg["twin"].get("params", {}).get("ts_s", TwinParams().ts_s)
    return 0.5 / float(ts)


def _cross_experiment(cfg: dict[str, Any], nyq: float, errors: list[str], warnings: list[str]) -> None:
    ex = cfg["experiment"]
    per, dur, ntr = ex["period_s"], ex["duration_s"], ex["n_transient_periods"]
    ts = 0.5 / nyq
    spp = per / ts
    if abs(spp - round(spp)) > 1e-6 * max(1.0, spp):
        errors.append(f"experiment.period_s = {per!r}: must be a whole number of samples of "
                      f"{ts:g} s; fix: e.g. experiment.period_s = {max(round(spp), 2) * ts:g}")
    n = dur / per
    if abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) < 1:
        errors.append(f"experiment.duration_s = {dur!r}: must be an integer number of periods of "
                      f"experiment.period_s = {per!r} ({n:.6g} periods); fix: e.g. "
                      f"experiment.duration_s = {max(round(n), 1) * per:g}")
        return
    n_real = int(ex.get("n_realizations", 1))
    det = float(ex.get("detection_duration_s", 0.0))
    if det > 0 and n_real < 2:
        errors.append(f"experiment.detection_duration_s = {det!r} needs experiment.n_realizations >= 2 "
                      f"(got {n_real}); fix: experiment.n_realizations = 8, or "
                      f"experiment.detection_duration_s = 0")
    rmax = float(ex.get("distortion_ratio_max", 0.0))
    if 0 < rmax <= 1:
        errors.append(f"experiment.distortion_ratio_max = {rmax!r}: must be 0 (off) or > 1; fix: "
                      f"experiment.distortion_ratio_max = 4")
    n_det = periods_per_realization(det, per, n_real)
    if det > 0 and n_det - ntr < 2:
        errors.append(f"experiment.detection_duration_s = {det!r}: {n_det} "
                      f"periods per realization, fewer than {ntr} transient + 2; fix: "
                      f"experiment.detection_duration_s >= {(ntr + 2) * n_real * per:g}")
    k = max(n_real, 1)
    per_real = periods_per_realization(dur, per, n_real)
    n_cov = per_real - ntr
    what = (f"{round(n)} periods" if k == 1 else
            f"{per_real} periods per realization (experiment.n_realizations = {k})")
    also = "" if k == 1 else " or fewer experiment.n_realizations"
    if n_cov < 2:
        need = (ntr + 2) * per * k
        errors.append(f"experiment.duration_s = {dur!r}: gives {what}, {n_cov} after the "
                      f"{ntr} transient periods; the FRF covariance needs at least 2; fix: "
                      f"experiment.duration_s >= {need:g} (or fewer experiment.n_transient_periods"
                      f"{also})")
    elif n_cov < MIN_USEFUL_PERIODS:
        warnings.append(f"experiment.duration_s = {dur!r}: only {n_cov} periods for the FRF covariance "
                        f"(fewer than {MIN_USEFUL_PERIODS}: noisy weights, large FRF error); consider "
                        f"experiment.duration_s >= {(ntr + MIN_USEFUL_PERIODS) * per * k:g}")
    fmin, fmax = ex["f_min_hz"], ex["f_max_hz"]
    if fmax >= nyq:
        errors.append(f"experiment.f_max_hz = {fmax!r}: must be below the Nyquist frequency {nyq:g} Hz "
                      f"(sampling {2 * nyq:g} Hz); fix: experiment.f_max_hz = {nyq - 1 / per:g}")
    if fmin >= fmax:
        errors.append(f"experiment.f_min_hz = {fmin!r}: must be below experiment.f_max_hz = {fmax!r}; "
                      f"fix: e.g. experiment.f_min_hz = {1 / per:g}")
    elif math.floor(min(fmax, nyq) * per + 1e-9) < math.ceil(fmin * per - 1e-9):
        errors.append(f"experiment.f_min_hz = {fmin!r}: no harmonic of 1/period_s = {1 / per:g} Hz lies "
                      f"in [{fmin:g}, {fmax:g}] Hz; fix: widen the band or lengthen experiment.period_s")


def _grid(ex: dict[str, Any], nyq: float) -> tuple[float, float, int]:
    """First and last excited harmonic (Hz) and their number."""
    per = ex["period_s"]
    lo = max(math.ceil(ex["f_min_hz"] * per - 1e-9), 1)
    hi = math.floor(min(ex["f_max_hz"], nyq * (1 - 1e-12)) * per + 1e-9)
    if 2 * hi >= round(2 * nyq * per):
        hi -= 1
    return lo / per, hi / per, max(hi - lo + 1, 0)


def _cross_frequencies(cfg: dict[str, Any], nyq: float, errors: list[str]) -> None:
    for sec, keys in {"kexp": ("fz_hz", "fp_hz", "fi_hz", "fr_hz"),
                      "weights": ("w1_fz_hz", "w1_fp_hz", "w1_fi_hz", "w1_fr_hz", "w1_bandwidth_hz",
                                  "tr_fb_hz")}.items():
        for k in keys:
            v = cfg[sec][k]
            if v >= nyq:
                errors.append(f"{sec}.{k} = {v!r}: must be below the Nyquist frequency {nyq:g} Hz; "
                              f"fix: choose a frequency below {nyq:g} Hz")
    ex = cfg["experiment"]
    f_lo, f_hi, _ = _grid(ex, nyq)
    fc = cfg["kexp"]["crossover_hz"]
    if fc >= nyq:
        errors.append(f"kexp.crossover_hz = {fc!r}: must be below the Nyquist frequency {nyq:g} Hz and "
                      f"inside the excited grid {f_lo:g}..{f_hi:g} Hz; fix: e.g. kexp.crossover_hz = 11")
    elif not f_lo <= fc <= f_hi:
        errors.append(f"kexp.crossover_hz = {fc!r}: must lie inside the excited FRF grid {f_lo:g}..{f_hi:g} "
                      f"Hz (experiment.f_min_hz..f_max_hz); fix: a crossover in that band, e.g. 11")
    fe = ex["frf_error_f_max_hz"]
    if fe > ex["f_max_hz"]:
        errors.append(f"experiment.frf_error_f_max_hz = {fe!r}: must be at most experiment.f_max_hz = "
                      f"{ex['f_max_hz']!r}; fix: experiment.frf_error_f_max_hz = {ex['f_max_hz']!r}")


def _cross_identification(cfg: dict[str, Any], nyq: float, errors: list[str]) -> None:
    ident = cfg["identification"]
    _, _, n_f = _grid(cfg["experiment"], nyq)
    max_order = max(n_f // 2, 1)
    order, rng = ident["order"], ident["order_range"]
    if _is_int(order) and order > max_order:
        errors.append(f"identification.order = {order!r}: must be at most {max_order}, half the {n_f} "
                      f"excited frequencies (the fit must stay overdetermined); fix: "
                      f"identification.order = 9 (the thesis's) or \"auto\"")
    if order == "auto" and not rng:
        errors.append('identification.order_range = []: order = "auto" needs a range [lo, hi]; fix: '
                      "identification.order_range = [5, 14]")
    if isinstance(rng, list) and len(rng) == 2 and all(_is_int(x) for x in rng) and rng[1] > max_order:
        errors.append(f"identification.order_range = {rng!r}: the highest order must be at most "
                      f"{max_order}, half the {n_f} excited frequencies; fix: identification."
                      f"order_range = [{min(rng[0], max_order)}, {max_order}]")


def _cross_validation(cfg: dict[str, Any], errors: list[str]) -> None:
    v, n_tr = cfg["validation"], cfg["experiment"]["n_transient_periods"]
    if v["n_periods"] < n_tr + 2:
        errors.append(f"validation.n_periods = {v['n_periods']!r}: must be at least experiment."
                      f"n_transient_periods + 2 = {n_tr + 2} (two periods for a covariance, eq. 6.30); "
                      f"fix: validation.n_periods = {max(n_tr + 2, 120)}")
    t_d, t_1 = float(v["dense_period_s"]), float(cfg["experiment"]["period_s"])
    if t_d > 0 and abs(t_d / t_1 - round(t_d / t_1)) > 1e-9 * (t_d / t_1):
        errors.append(f"validation.dense_period_s = {t_d!r}: must be a whole multiple of experiment."
                      f"period_s = {t_1!r} (or 0: no dense data set); fix: validation.dense_period_s"
                      f" = {max(1, round(t_d / t_1)) * t_1!r}")


def _cross_step(cfg: dict[str, Any], errors: list[str]) -> None:
    st = cfg["step"]
    if st["t_step_s"] >= st["t_end_s"]:
        errors.append(f"step.t_step_s = {st['t_step_s']!r}: must be before step.t_end_s = "
                      f"{st['t_end_s']!r}; fix: e.g. step.t_step_s = 0.1, step.t_end_s = 1.0")


def check_config(cfg: dict[str, Any], base: dict[str, Any]) -> tuple[dict[str, Any], list[str], list[str]]:
    """Check a merged configuration against the schema and the cross-field rules.

    Parameters
    ----------
    cfg : dict
        The merged configuration (user file over the defaults; keys known).
    base : dict
        The defaults (give the type of keys without a schema entry).

    Returns
    -------
    tuple
        ``(data, errors, warnings)``: the configuration with float keys converted to float,
        the problems (each naming key, value, rule and a fix) and the warnings.
    """
    errors: list[str] = []
    warnings: list[str] = []
    data = _walk(copy.deepcopy(cfg), base, errors)
    if errors:
        return data, errors, warnings
    nyq = _nyquist_hz(data)
    _cross_experiment(data, nyq, errors, warnings)
    if not errors:
        _cross_frequencies(data, nyq, errors)
        _cross_identification(data, nyq, errors)
    _cross_step(data, errors)
    _cross_validation(data, errors)
    _cross_plant(data, errors)
    _cross_mimo(data, nyq, errors)
    return data, errors, warnings


# [plant] (issue 10)
def _cross_plant(cfg: dict[str, Any], errors: list[str]) -> None:
    pl = cfg["plant"]
    if pl["kind"] == "recorded" and not pl["data_dir"]:
        errors.append('plant.data_dir = "": must name the plan folder with the records when '
                      'plant.kind = "recorded"; fix: e.g. plant.data_dir = "plan" (or --data DIR)')


def _cross_mimo(cfg: dict[str, Any], nyq: float, errors: list[str]) -> None:
    """``[mimo]`` against the channels (issue 20): grid, periods, column degrees, Hadamard size."""
    mi, ch = cfg["mimo"], cfg["plant"]["channels"]
    rng = mi["nu_range"]
    if len(rng) != 2:
        errors.append(f"mimo.nu_range = {_show(rng)}: must be [lo, hi] (column degrees of the order "
                      "scan; orders m * nu); fix: mimo.nu_range = [6, 7]")
        return
    if ch == "siso":
        return
    per, ts = mi["period_s"], 0.5 / nyq
    spp = per / ts
    if abs(spp - round(spp)) > 1e-6 * max(1.0, spp):
        errors.append(f"mimo.period_s = {per!r}: must be a whole number of samples of {ts:g} s; "
                      f"fix: mimo.period_s = {max(round(spp), 2) * ts:g}")
    if mi["f_max_hz"] >= nyq:
        errors.append(f"mimo.f_max_hz = {mi['f_max_hz']!r}: must be below the Nyquist frequency "
                      f"{nyq:g} Hz; fix: mimo.f_max_hz = {nyq - 1 / per:g}")
    if mi["f_min_hz"] >= mi["f_max_hz"]:
        errors.append(f"mimo.f_min_hz = {mi['f_min_hz']!r}: must be below mimo.f_max_hz = "
                      f"{mi['f_max_hz']!r}; fix: e.g. mimo.f_min_hz = {1 / per:g}")
    n_tr = mi["n_transient_periods"]
    errors.extend(f"mimo.{k} = {mi[k]!r}: must be at least mimo.n_transient_periods + 2 = "
                  f"{n_tr + 2} (two periods for a covariance); fix: mimo.{k} = {n_tr + 4}"
                  for k in ("n_periods", "validation_n_periods") if mi[k] < n_tr + 2)
    try:
        m = channels_from_mapping(ch).n_inputs
    except DataError:
        return  # reported by _check_channels
    if mi["matrix"] == "hadamard" and m & (m - 1):
        errors.append(f'mimo.matrix = "hadamard": needs a power-of-two number of inputs, the '
                      f'channels have {m}; fix: mimo.matrix = "dft"')
    n_lines = math.floor(mi["f_max_hz"] * per + 1e-9) - math.ceil(mi["f_min_hz"] * per - 1e-9) + 1
    if rng[1] * m > max(n_lines, 0):
        errors.append(f"mimo.nu_range = {_show(rng)}: order {rng[1] * m} (m = {m}) exceeds "
                      f"the {n_lines} excited lines; fix: smaller column degrees or more lines")


def resolve_plant_dir(data: dict[str, Any], config_dir: Path | None) -> list[str]:
    """Make ``plant.data_dir`` absolute (relative to the config file's folder) and check it.

    Parameters
    ----------
    data : dict
        A checked configuration (:func:`check_config`); ``data["plant"]["data_dir"]`` is
        replaced by the absolute path in place.
    config_dir : Path or None
        Folder of the configuration file (``None``: the current folder).

    Returns
    -------
    list of str
        One problem naming the key if ``plant.kind = "recorded"`` and the folder does not exist.
    """
    pl = data["plant"]
    if not pl["data_dir"]:
        return []
    given = Path(pl["data_dir"]).expanduser()
    path = (given if given.is_absolute() else (config_dir or Path.cwd()) / given).resolve()
    pl["data_dir"] = str(path)
    if pl["kind"] == "recorded" and not path.is_dir():
        where = "the config file's folder" if config_dir is not None else "the current folder"
        return [(f"plant.data_dir = {_show(str(given))}: the folder {path} does not exist (a "
                 f"relative path is taken from {where}); fix: name the plan folder of 'inferctl "
                 "plan' that holds records/")]
    return []
