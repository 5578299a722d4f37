"""Contracts of the actuator comparison (issue 20 item 6): spec, options, results, JSON, table.

The comparison itself is :func:`inferctl.robust.mimo_compare.compare_configurations`; this module
holds its frozen inputs and outputs, the JSON form (``to_json``/``from_json``: strict JSON,
non-finite floats as the strings ``"inf"``, ``"-inf"``, ``"nan"`` so that the round trip is
exact) and the markdown table of the README (:func:`comparison_markdown`).

The common figure of merit (docs/mimo.md, "What an extra actuator buys"): the nine-block criteria
of configurations with different numbers of channels are different criteria (more ``r_u``, ``y``,
``u`` channels), so they are reported but not compared across configurations. What is the same in
all of them is the ``r_z -> e_z`` entry of eq. (3.13)::

    J_z = beta1 beta2 alpha || T_{r_z z} - Tr ||_inf        (the same Tr, beta1, beta2, alpha)

graded on the twin's exact linear model for the controller with its static DC prefilter
``[c K1, K2]``, ``c = 1 / T_{r_z z}(0)`` on the design model (as the SISO ``K9_NP_dc``), and the
``z`` step metrics of that controller on the truth.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from inferctl.errors import DataError

__all__ = ["ActuatorComparison", "CompareOptions", "CompareSpec", "ConfigurationResult",
           "DesignFigures", "ScanPoint", "comparison_markdown"]

PRESETS = ("siso", "a1_a3", "over_actuated")


@dataclass(frozen=True)
class CompareSpec:
    """The common ``z`` performance specification (Hz at this surface).

    Attributes
    ----------
    bandwidth_hz : float
        Target crossover of every loop (``|w_i (Gy D)_ii| = 1`` there; thesis: 60 Hz).
    tr_fb_hz : float
        Corner of ``Tr`` on ``z`` (Sec. 4.5.2).
    alpha, beta1, beta2 : float
        Weights of the nine-block criterion (eq. 3.13-3.14, 4.20).
    step_m : float
        Height of the ``r_z`` step (m).
    t_step_s, t_end_s : float
        Step time and end of the record (s); ``z(t_end)`` is reported as a fraction of the step.
    scan_hz : tuple of float
        Crossover targets of the bandwidth scan (Hz).
    """

    bandwidth_hz: float = 60.0
    tr_fb_hz: float = 60.0
    alpha: float = 1.0
    beta1: float = 1.25
    beta2: float = 1.25
    step_m: float = 5e-5
    t_step_s: float = 0.1
    t_end_s: float = 1.0
    scan_hz: tuple[float, ...] = (40.0, 60.0, 80.0, 100.0, 120.0, 140.0)

    def __post_init__(self) -> None:
        for f in ("bandwidth_hz", "tr_fb_hz", "alpha", "beta1", "beta2", "step_m", "t_end_s"):
            v = getattr(self, f)
            if not (math.isfinite(v) and v > 0):
                raise DataError(f"{f} must be a positive number, got {v}")
        if not 0 <= self.t_step_s < self.t_end_s:
            raise DataError(f"t_step_s must lie in [0, t_end_s), got {self.t_step_s}")
        if any(not (math.isfinite(f) and f > 0) for f in self.scan_hz):
            raise DataError(f"scan_hz must be positive frequencies, got {self.scan_hz}")


@dataclass(frozen=True)
class CompareOptions:
    """How each configuration is identified, validated and designed (short-record defaults).

    Attributes
    ----------
    orders : tuple of (str, int)
        Model order per configuration (``m nu``; the scans of docs/mimo.md: 18 for ``a1_a3``,
        21 for ``over_actuated``; the SISO default run's 13 for ``siso``).
    ident_period_s : float
        Period of the identification multisine (1 s: 1 Hz lines, needed by the static
        decoupling below the 4.5 Hz mode).
    ident_f_max_hz : float
        Highest identification line (Hz).
    n_periods, n_transient : int
        Identification periods and the dropped ones.
    n_lawson : int
        Lawson iterations of the fit.
    val_period_s : float
        Period of the validation multisine (0.25 s: 4 Hz lines, the analysis grid).
    val_periods : int
        Validation periods per experiment (2 more are dropped). 32: with 8 the over-actuated
        set is so large that ``K9_NP`` is not robustly stable (mu of the uncertainty channels
        1.055 at 216 Hz), with 32 its ``J_WC`` is finite; the same length for every
        configuration (an orthogonal design runs ``m`` experiments).
    probability : float
        Probability of the consistent ellipsoids (Hotelling quantile).
    robust : bool
        Run the skewed-mu D-K ``K9_RP`` (else only ``J_WC`` of the nominal designs).
    four_rp : bool
        Also ``K4_RP``.
    dk_iter, dk_stride, dk_max_order : int
        D-K iterations, grid subsampling, D-fit order.
    gamma_rel_tol : float
        Bisection tolerance of the nominal syntheses.
    clean_nyquist_poles : bool
        Remove spurious Nyquist poles of the identified model before synthesis, and of every
        controller before grading (:func:`inferctl.lti.spurious.remove_nyquist_poles`).
    seed : int
        Base seed (experiments use ``seed``, ``seed + 1``, ...).
    scan_dk : bool
        In the bandwidth scan, run a D-K ``K9_RP`` where ``K9_NP`` is not robustly stable (up to
        the first target where the D-K fails too; 1-3 min each).
    """

    orders: tuple[tuple[str, int], ...] = (("siso", 13), ("a1_a3", 18), ("over_actuated", 21))
    ident_period_s: float = 1.0
    ident_f_max_hz: float = 499.0
    n_periods: int = 6
    n_transient: int = 2
    n_lawson: int = 8
    val_period_s: float = 0.25
    val_periods: int = 32
    probability: float = 0.99
    robust: bool = True
    four_rp: bool = True
    dk_iter: int = 2
    dk_stride: int = 4
    dk_max_order: int = 4
    gamma_rel_tol: float = 1e-2
    clean_nyquist_poles: bool = True
    seed: int = 1
    scan_dk: bool = False

    def __post_init__(self) -> None:
        for f in ("ident_period_s", "ident_f_max_hz", "val_period_s", "gamma_rel_tol"):
            v = getattr(self, f)
            if not (math.isfinite(v) and v > 0):
                raise DataError(f"{f} must be a positive number, got {v}")
        for f in ("n_periods", "n_lawson", "val_periods", "dk_iter", "dk_stride", "dk_max_order"):
            if int(getattr(self, f)) < 1:
                raise DataError(f"{f} must be >= 1, got {getattr(self, f)}")
        if not 0 <= self.n_transient < self.n_periods:
            raise DataError(f"n_transient must lie in [0, n_periods), got {self.n_transient}")
        if not 0 < self.probability < 1:
            raise DataError(f"probability must lie in (0, 1), got {self.probability}")
        if any(int(o) < 1 for _, o in self.orders):
            raise DataError(f"orders must be positive, got {self.orders}")

    def order_of(self, name: str) -> int:
        """Model order of configuration ``name``.

        Parameters
        ----------
        name : str
            Preset name.

        Returns
        -------
        int
            The order.

        Raises
        ------
        DataError
            If no order is given for ``name``.
        """
        for n, o in self.orders:
            if n == name:
                return int(o)
        raise DataError(f"no model order given for configuration {name!r} (options.orders)")


def _enc(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, dict):
        return {k: _enc(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_enc(v) for v in x]
    return x


def _dec_float(x: Any) -> float:
    return float(x)  # float("inf"), float("nan") parse the strings


@dataclass(frozen=True)
class DesignFigures:
    """One controller of one configuration, graded on the twin's exact linear model.

    Attributes
    ----------
    name : str
        ``"best"`` (``K9`` on the twin's own model), ``"K9_NP"``, ``"K4_NP"``, ``"K9_RP"``, ...
    J_model : float
        Its own criterion (``J9``; ``J4`` for ``K4_*``) on the design model.
    J_truth : float
        The same criterion on the truth (state space, exact H-infinity norm).
    J_z : float
        Common figure of merit on the truth (module docstring), with the DC prefilter.
    J_wc : float
        ``J_WC`` upper bound on the validated set (``nan``: not graded; ``inf``: not robustly
        stable).
    J_wc_lower : float
        Lower bound of ``J_WC``.
    guarantee : bool or None
        ``J(truth) <= J_WC`` on the analysis grid (``None`` when ``J_WC`` is not finite): the
        guarantee the grid analysis certifies.
    guarantee_exact : bool or None
        ``J_truth`` (exact norm, all frequencies) ``<= J_WC``: not certified by the grid
        analysis between and outside the lines, reported to show where it matters.
    dc_prefilter : float
        ``c`` of ``[c K1, K2]``.
    z_end_raw : float
        ``z(t_end) / step`` without the prefilter (the thesis criterion's DC error).
    z_end, final_ratio, overshoot_pct, rise_time_s, settling_time_s : float
        Step metrics of ``z`` with the prefilter (2 % band, 10-90 % rise).
    u_peak_a, u_rms_a : tuple of float
        Peak and rms of each actuator current ``a1, a2, a3`` over the record (A; 0 for an
        unused actuator).
    stability_margin : float
        ``1 - max |eig|`` of the truth's closed loop (discrete).
    dominant_pole : tuple of float
        ``(Re, Im)`` of that largest-modulus closed-loop eigenvalue (near ``-1``: a Nyquist
        pole; near ``+1``: a slow mode).
    """

    name: str
    J_model: float
    J_truth: float
    J_z: float
    J_wc: float
    J_wc_lower: float
    guarantee: bool | None
    guarantee_exact: bool | None
    dc_prefilter: float
    z_end_raw: float
    z_end: float
    final_ratio: float
    overshoot_pct: float
    rise_time_s: float
    settling_time_s: float
    u_peak_a: tuple[float, float, float]
    u_rms_a: tuple[float, float, float]
    stability_margin: float
    dominant_pole: tuple[float, float]


@dataclass(frozen=True)
class ScanPoint:
    """One crossover target of the bandwidth scan.

    Attributes
    ----------
    bandwidth_hz : float
        Target crossover (Hz).
    gamma_model : float
        ``K9_NP`` synthesis level on the identified model (``inf``: no feasible gamma).
    J_truth : float
        ``J9`` of that ``K9_NP`` on the truth (``inf``: truth loop unstable).
    J_wc : float
        ``J_WC(K9_NP)`` on the validated set (``inf``: not robustly stable).
    J_wc_rp : float
        ``J_WC`` of a D-K ``K9_RP`` at this target (``nan``: not run; run only with
        ``CompareOptions.scan_dk`` where ``J_wc`` is infinite).
    """

    bandwidth_hz: float
    gamma_model: float
    J_truth: float
    J_wc: float
    J_wc_rp: float = math.nan


@dataclass(frozen=True)
class ConfigurationResult:
    """One configuration of the comparison.

    Attributes
    ----------
    name : str
        Preset (``siso``, ``a1_a3``, ``over_actuated``).
    inputs, measured, performance : tuple of str
        Channel names.
    model_order : int
        Identified order (after the Nyquist-pole cleanup).
    removed_poles : tuple of float
        Real parts of removed spurious poles (all real here; complex ones are listed by real
        part too).
    truth_states : int
        States of the twin's exact linear model.
    designs : tuple of DesignFigures
        ``best``, ``K9_NP``, ``K4_NP``, ``K9_RP`` (if run), ...
    scan : tuple of ScanPoint
        The bandwidth scan.
    max_robust_bandwidth_hz : float
        Highest scanned crossover up to which every scanned target (from the lowest) has a
        finite ``J_WC`` of ``K9_NP`` or of the scan's D-K ``K9_RP`` (``nan`` if the lowest has
        none).
    truth_in_set : float
        Fraction of the analysis lines where the truth lies inside both overbounds.
    time_s : float
        Wall time of this configuration (s).
    controller_poles_removed : tuple of (str, int)
        Spurious Nyquist poles removed from each controller before grading.
    """

    name: str
    inputs: tuple[str, ...]
    measured: tuple[str, ...]
    performance: tuple[str, ...]
    model_order: int
    removed_poles: tuple[float, ...]
    truth_states: int
    designs: tuple[DesignFigures, ...]
    scan: tuple[ScanPoint, ...]
    max_robust_bandwidth_hz: float
    truth_in_set: float
    time_s: float
    controller_poles_removed: tuple[tuple[str, int], ...] = ()

    def design(self, name: str) -> DesignFigures:
        """Return the figures of controller ``name``.

        Parameters
        ----------
        name : str
            ``"best"``, ``"K9_NP"``, ...

        Returns
        -------
        DesignFigures

        Raises
        ------
        DataError
            If there is no such design.
        """
        for d in self.designs:
            if d.name == name:
                return d
        raise DataError(f"configuration {self.name!r} has no design {name!r}")


@dataclass(frozen=True)
class ActuatorComparison:
    """Result of :func:`~inferctl.robust.mimo_compare.compare_configurations`.

    Attributes
    ----------
    spec : CompareSpec
    configurations : tuple of ConfigurationResult
    figure_of_merit : str
        The definition of ``J_z`` (module docstring), for the report.
    """

    spec: CompareSpec
    configurations: tuple[ConfigurationResult, ...]
    figure_of_merit: str = field(default=(
        "J_z = beta1 beta2 alpha ||T_rz->z - Tr||_inf on the truth, controller with the DC "
        "prefilter [c K1, K2], c = 1/T_rz->z(0) on its design model"))

    def configuration(self, name: str) -> ConfigurationResult:
        """Return the result of configuration ``name``.

        Parameters
        ----------
        name : str
            Preset name.

        Returns
        -------
        ConfigurationResult

        Raises
        ------
        DataError
            If it was not compared.
        """
        for c in self.configurations:
            if c.name == name:
                return c
        raise DataError(f"configuration {name!r} was not compared")

    def to_json(self) -> str:
        """Strict JSON text (non-finite floats as strings).

        Returns
        -------
        str
            The JSON.
        """
        return json.dumps(_enc(asdict(self)), indent=1, allow_nan=False)

    @classmethod
    def from_json(cls, text: str) -> ActuatorComparison:
        """Inverse of :meth:`to_json`.

        Parameters
        ----------
        text : str
            JSON from :meth:`to_json`.

        Returns
        -------
        ActuatorComparison

        Raises
        ------
        DataError
            If the JSON does not have the fields of this class.
        """
        try:
            d = json.loads(text)
            spec = _build(CompareSpec, d["spec"])
            confs = tuple(_config(c) for c in d["configurations"])
            return cls(spec, confs, str(d["figure_of_merit"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise DataError(f"not an actuator comparison JSON: {exc}") from exc


def _build(kls: Any, d: dict[str, Any]) -> Any:
    kw: dict[str, Any] = {}
    for f in fields(kls):
        v = d[f.name]
        t = str(f.type)
        if t == "float":
            v = _dec_float(v)
        elif t.startswith("tuple[float"):
            v = tuple(_dec_float(x) for x in v)
        elif t.startswith("tuple[str"):
            v = tuple(str(x) for x in v)
        elif t.startswith("tuple[tuple[str, int]"):
            v = tuple((str(a), int(b)) for a, b in v)
        kw[f.name] = v
    return kls(**kw)


def _config(d: dict[str, Any]) -> ConfigurationResult:
    base = {k: v for k, v in d.items() if k not in ("designs", "scan")}
    base["designs"], base["scan"] = (), ()
    c = _build(ConfigurationResult, base)
    designs = tuple(_build(DesignFigures, x) for x in d["designs"])
    scan = tuple(_build(ScanPoint, x) for x in d["scan"])
    return ConfigurationResult(**{**{f.name: getattr(c, f.name) for f in fields(c)},
                                  "designs": designs, "scan": scan})


def _g(x: float, spec: str = "{:.3g}") -> str:
    if math.isnan(x):
        return "-"
    return "inf" if math.isinf(x) else spec.format(x)


_LABEL = {"siso": "(a) SISO: a1 = a3 / (s1 + s3)/2", "a1_a3": "(b) a1, a3 / s1, s3",
          "over_actuated": "(c) a1, a2, a3 / s1, s3"}


def comparison_rows(comp: ActuatorComparison) -> tuple[tuple[str, ...], list[tuple[str, ...]]]:
    """Header and rows of the comparison table (one row per configuration and design).

    Parameters
    ----------
    comp : ActuatorComparison
        The comparison.

    Returns
    -------
    (tuple of str, list of tuple of str)
        Header and formatted rows.
    """
    head = ("configuration", "design", "J (own) model / truth", "J_z truth", "J_WC",
            "z(1 s) raw / dc", "overshoot %", "rise / settle ms", "peak |a| A (a1, a2, a3)",
            "rms a A (a1, a2, a3)")
    rows: list[tuple[str, ...]] = [
        (_LABEL.get(c.name, c.name), d.name, f"{_g(d.J_model)} / {_g(d.J_truth)}",
         _g(d.J_z), _g(d.J_wc) + ("" if d.guarantee in (None, True) else " (!)")
         + ("" if d.guarantee_exact in (None, True) else " *"),
         f"{_g(d.z_end_raw)} / {_g(d.z_end)}", _g(d.overshoot_pct, "{:.0f}"),
         f"{_g(1e3 * d.rise_time_s, '{:.1f}')} / {_g(1e3 * d.settling_time_s, '{:.0f}')}",
         ", ".join(_g(v, "{:.2f}") for v in d.u_peak_a),
         ", ".join(_g(v, "{:.3f}") for v in d.u_rms_a))
        for c in comp.configurations for d in c.designs]
    return head, rows


def comparison_markdown(comp: ActuatorComparison) -> str:
    """Render the comparison as a markdown table (README), plus one line per configuration's scan.

    Parameters
    ----------
    comp : ActuatorComparison
        The comparison.

    Returns
    -------
    str
        Markdown text.
    """
    head, rows = comparison_rows(comp)
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    out.append("")
    out.append("J_WC: (!) = J(truth) > J_WC on the analysis grid (the guarantee fails); * = the "
               "exact J(truth), all frequencies, exceeds the grid J_WC (not certified between "
               "and outside the lines).")
    out.append("")
    out.append("| configuration | model order (removed poles) | controller Nyquist poles removed "
               "| truth in set | bandwidth scan: f_c Hz: J_WC(K9_NP) | highest f_c with finite "
               "J_WC |")
    out.append("|---|---|---|---|---|---|")
    for c in comp.configurations:
        scan = ", ".join(f"{p.bandwidth_hz:g}: {_g(p.J_wc)}"
                         + ("" if math.isnan(p.J_wc_rp) else f" (K9_RP {_g(p.J_wc_rp)})")
                         for p in c.scan)
        rem = ", ".join(f"{z:.7f}" for z in c.removed_poles) or "none"
        kp = ", ".join(f"{n} {k}" for n, k in c.controller_poles_removed if k) or "none"
        out.append(f"| {_LABEL.get(c.name, c.name)} | {c.model_order} ({rem}) | {kp} | "
                   f"{100 * c.truth_in_set:.1f} % | {scan} | {_g(c.max_robust_bandwidth_hz)} |")
    return "\n".join(out) + "\n"
