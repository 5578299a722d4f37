"""Report section of the model validation (thesis Ch. 6, App. B; Fig. 6.5, 6.6, 6.9-6.12).

Reads only ``results["validation"]`` and ``results["figures"]["fig6_*"]`` (frequencies in
Hz); the twin's true perturbation is drawn in Fig. 6.9, which the thesis could not do.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from inferctl.report.common import fmt
from inferctl.report.document import Section, Table
from inferctl.report.plots import db

__all__ = ["validation_section"]

FArray = NDArray[np.float64]

#: Style per data set (thesis Fig. 6.5: identification blue dotted, same input green, new phases
#: red, offset grid cyan).
_DS_STYLE = {"identification": ("C0", ":"), "new_noise": ("C2", "-"), "new_phases": ("C3", "-"),
             "offset_grid": ("C9", "-"), "dense_low": ("C1", "-"), "low_amplitude": ("C4", "--")}
_DS_LABEL = {"identification": "identification", "new_noise": "same input, new noise",
             "new_phases": "new phases", "offset_grid": "0.5 Hz offset grid (2 s)",
             "dense_low": "dense low-frequency lines",
             "low_amplitude": "same input at a lower amplitude"}
_BAND = "#7fd3e6"   # cyan area of Fig. 6.10-6.12
_THESIS_ORDERS = {"u": 8, "z": 15}


def _f(x: Any) -> FArray:
    """Float array (``None`` from strict JSON becomes NaN)."""
    if isinstance(x, np.ndarray):
        return np.asarray(x, dtype=float)
    return np.array([np.nan if v is None else v for v in x], dtype=float)


def _c(x: Any) -> NDArray[np.complex128]:
    """Complex array (also from the ``{"real", "imag"}`` form of ``results.json``)."""
    if isinstance(x, Mapping):
        return np.asarray(x["real"], dtype=float) + 1j * np.asarray(x["imag"], dtype=float)
    return np.asarray(x, dtype=complex)


def _dbm(x: ArrayLike) -> FArray:
    """Return the dB of a magnitude, NaN where it is zero, negative or infinite (gaps, not -6000 dB)."""
    a = np.asarray(x, dtype=float)
    out = np.full(a.shape, np.nan)
    ok = np.isfinite(a) & (a > 0)
    out[ok] = db(a[ok])
    return out


def _style(ax: Axes, ylabel: str, *, legend: bool = True, xlabel: bool = True) -> None:
    ax.set_xscale("log")
    ax.set_xlim(1.0, 500.0)
    ax.grid(True, which="both", alpha=0.3)
    ax.set_ylabel(ylabel)
    if xlabel:
        ax.set_xlabel("frequency [Hz]")
    if legend:
        ax.legend(fontsize=8, loc="best")


def _layout(fig: Figure) -> None:
    """Set a fixed inner spacing (the PNG is cropped to its content; cheaper than ``tight_layout``)."""
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.08, top=0.95, hspace=0.12, wspace=0.28)


def _fig6_5(d: Mapping[str, Any]) -> Figure:
    fig = Figure(figsize=(8.0, 7.2))
    axes = fig.subplots(3, 1, sharex=True)
    rows = (("z", "z / r_u [dB re 1 m/A]"), ("y", "y / r_u [dB re 1 m/A]"),
            ("u", "u / r_u [dB re 1 A/A]"))
    for ax, (row, label) in zip(axes, rows, strict=True):
        for name, v in d.items():
            col, ls = _DS_STYLE.get(name, ("k", "-"))
            ax.plot(_f(v["freqs_hz"]), _dbm(_f(v[row])), ls, color=col, lw=0.8,
                    label=_DS_LABEL.get(name, name))
        _style(ax, label, legend=row == "z", xlabel=row == "u")
    _layout(fig)
    return fig


def _fig6_6(d: Mapping[str, Any], probability: float) -> Figure:
    fig = Figure(figsize=(8.0, 5.6))
    axes = fig.subplots(2, 1, sharex=True)
    f = _f(d["freqs_hz"])
    for ax, name in zip(axes, ("Gz", "Gy"), strict=True):
        g, r = np.abs(_c(d[name])), _f(d[f"{name}_radius"])
        ax.fill_between(f, _dbm(np.maximum(g - r, 1e-3 * g)), _dbm(g + r), color="gold", alpha=0.6,
                        lw=0, label=f"{100 * probability:g} % interval of the disturbance model")
        ax.plot(f, _dbm(g), "C0-", lw=1.0, label=f"{name} data ({d['dataset']})")
        ax.plot(f, _dbm(np.abs(_c(d[f"{name}_model"]))), "C2--", lw=1.0, label=f"{name} identified model")
        _style(ax, f"|{name}| [dB re 1 m/A]", legend=name == "Gz", xlabel=name == "Gy")
    _layout(fig)
    return fig


def _fig6_9(v: Mapping[str, Any], d: Mapping[str, Any]) -> Figure:
    fig = Figure(figsize=(8.0, 6.4))
    axes = fig.subplots(2, 1, sharex=True)
    sel = "consistent" if v["bound"] == "consistent" else "smallest"
    for ax, blk in zip(axes, ("u", "z"), strict=True):
        lows, highs = [], []
        for k, ds in enumerate(v["per_dataset"].values()):
            f = _f(ds["freqs_hz"])
            gs, gc = _f(ds[f"gamma_{blk}"]), _f(ds[f"gamma_{blk}_consistent"])
            ax.plot(f, _dbm(gs), ".", color="0.55", ms=2.0,
                    label="smallest gamma, all data sets (thesis)" if k == 0 else None)
            ax.plot(f, _dbm(gc), ".", color="C0", ms=2.0,
                    label="largest consistent gamma, all data sets" if k == 0 else None)
            lows.append(np.nanpercentile(_dbm(gc), 1))
            highs.append(np.nanmax(_dbm(gc)))
        env = v["envelope"]
        key = f"gamma_{blk}_consistent" if sel == "consistent" else f"gamma_{blk}"
        ax.plot(_f(env["freqs_hz"]), _dbm(_f(env[key])), "--", color="C0", lw=0.8,
                label=f"envelope over the data sets ({sel})")
        ob = v[f"overbound_{blk}"]
        ax.plot(_f(d["fine_freqs_hz"]), _dbm(_f(d[f"overbound_{blk}"])), "C2-", lw=1.4,
                label=f"overbound |W_{blk}|, order {ob['order']}")
        if "truth_delta_" + blk in d:
            t = _dbm(_f(d[f"truth_delta_{blk}"]))
            ax.plot(_f(d["truth_freqs_hz"]), t, "k-", lw=0.7, label=f"twin's true |Delta_{blk}|")
            lows.append(np.nanmin(t))
        top = max(*highs, float(np.nanmax(_dbm(_f(d[f"overbound_{blk}"])))))
        ax.set_ylim(min(lows) - 10.0, top + 6.0)
        _style(ax, f"gamma_{blk}, |Delta_{blk}| [dB re 1]", legend=True, xlabel=blk == "z")
    _layout(fig)
    return fig


def _nearest(f_data: FArray, f: FArray) -> NDArray[np.intp]:
    """Index of the grid point of ``f`` (sorted) nearest to each of ``f_data``."""
    k = np.clip(np.searchsorted(f, f_data), 1, f.size - 1)
    return np.where(np.abs(f[k - 1] - f_data) <= np.abs(f[k] - f_data), k - 1, k)


def _rel_db(x: Any, nom_abs: FArray) -> FArray:
    return _dbm(_f(x) / nom_abs)


def _band_column(axes: Any, f: FArray, band: Mapping[str, Any], outline: Mapping[str, Any] | None,
                 label: str, data: Mapping[str, Any], name: str, *, phase: bool) -> None:
    """One column: |G| with the band; the band relative to the nominal (dB); phase deviation.

    The absolute magnitude spans 150 dB, so the set is drawn relative to the nominal too
    (``|G| / |G_nominal|`` and ``arg G - arg G_nominal``), where its width can be read.
    """
    nom = _c(band["nominal"])
    na = np.abs(nom)
    ax_a, ax_r = axes[0], axes[1]
    # a set that reaches the origin has no lower magnitude and no phase bound: fill to the edge
    lo_abs, hi_abs = _f(band["mag_min"]), _f(band["mag_max"])
    lo_rel = np.where(lo_abs > 0, _rel_db(lo_abs, na), -400.0)
    hi_rel = np.where(np.isfinite(hi_abs), _rel_db(hi_abs, na), 400.0)
    ax_a.fill_between(f, db(na) + lo_rel, db(na) + hi_rel, color=_BAND, lw=0, label=label)
    ax_r.fill_between(f, lo_rel, hi_rel, color=_BAND, lw=0, label=label)
    if outline is not None:
        for k in ("mag_min", "mag_max"):
            ax_r.plot(f, _rel_db(outline[k], na), "--", color="C9", lw=0.7,
                      label="App. B bounds (B.19-B.37)" if k == "mag_min" else None)
    ref = np.degrees(np.unwrap(np.angle(nom)))
    if phase:
        ax_p = axes[2]
        pmin, pmax = _f(band["phase_min_deg"]) - ref, _f(band["phase_max_deg"]) - ref
        ax_p.fill_between(f, np.where(np.isnan(pmin), -180.0, pmin),
                          np.where(np.isnan(pmax), 180.0, pmax), color=_BAND, lw=0)
        if outline is not None:
            for k in ("phase_min_deg", "phase_max_deg"):
                ax_p.plot(f, _f(outline[k]) - ref, "--", color="C9", lw=0.7)
        ax_p.axhline(0.0, color="r", ls="--", lw=1.0)
    ax_a.plot(f, _dbm(na), "r--", lw=1.0, label="nominal model")
    ax_r.axhline(0.0, color="r", ls="--", lw=1.0)
    rel_lo, rel_hi = [], []
    for i, p in enumerate(data.values()):
        fd, g = _f(p["freqs_hz"]), _c(p[name])
        gn = nom[_nearest(fd, f)]
        lab = "data, four data sets" if i == 0 else None
        ax_a.plot(fd, _dbm(np.abs(g)), ".", color="C0", ms=1.0, alpha=0.7, label=lab)
        rel = _dbm(np.abs(g) / np.abs(gn))
        ax_r.plot(fd, rel, ".", color="C0", ms=1.0, alpha=0.7, label=lab)
        rel_lo.append(np.nanpercentile(rel, 0.5))
        rel_hi.append(np.nanpercentile(rel, 99.5))
        if phase:
            axes[2].plot(fd, np.degrees(np.angle(g / gn)), ".", color="C0", ms=1.0, alpha=0.7)
    hi = max(*rel_hi, float(np.nanpercentile(_rel_db(band["mag_max"], na), 99)))
    lo = min(*rel_lo, float(np.nanpercentile(_rel_db(band["mag_min"], na), 1)))
    ax_r.set_ylim(max(lo, -40.0) - 2.0, min(hi, 40.0) + 2.0)
    ax_a.set_ylim(float(np.nanmin(db(na))) - 15.0, float(np.nanmax(db(na))) + 10.0)
    if phase:
        axes[2].set_ylim(-90.0, 90.0)


def _fig6_10(d: Mapping[str, Any]) -> Figure:
    fig = Figure(figsize=(10.0, 7.6))
    axes = fig.subplots(3, 2, sharex=True)
    f = _f(d["freqs_hz"])
    for row, name in enumerate(("Nz", "Ny", "D")):
        _band_column(axes[row], f, d[name], None, "perturbed factor, eq. (6.52)", d["data"], name,
                     phase=False)
        last = name == "D"
        _style(axes[row, 0], f"|{name}| [dB re 1]", legend=row == 0, xlabel=last)
        _style(axes[row, 1], f"|{name}| / |{name} nominal| [dB]", legend=False, xlabel=last)
    axes[0, 0].set_title("coprime factors (shaped coordinates)", fontsize=10)
    axes[0, 1].set_title("relative to the nominal factor", fontsize=10)
    _layout(fig)
    return fig


def _fig_plants(d: Mapping[str, Any], data: Mapping[str, Any], band_label: str) -> Figure:
    fig = Figure(figsize=(10.0, 8.4))
    axes = fig.subplots(3, 2, sharex=True)
    f = _f(d["freqs_hz"])
    for col, name in enumerate(("Gz", "Gy")):
        _band_column(axes[:, col], f, d["exact"][name], d["appendix_b"][name], band_label, data,
                     name, phase=True)
        axes[0, col].set_title(f"({'ab'[col]}) {name}", fontsize=10)
        _style(axes[0, col], f"|{name}| [dB re 1 m/A]", legend=col == 0, xlabel=False)
        _style(axes[1, col], f"|{name}| / |{name} nominal| [dB]", legend=col == 0, xlabel=False)
        _style(axes[2, col], f"arg {name} - arg {name} nominal [deg]", legend=False)
    _layout(fig)
    return fig


def _fig6_9_ratio(v: Mapping[str, Any], d: Mapping[str, Any]) -> Figure:
    """Draw the true |Delta| over the bounds (dB): above 0 dB the truth is outside."""
    fig = Figure(figsize=(8.0, 5.6))
    axes = fig.subplots(2, 1, sharex=True)
    env = v["envelope"]
    fe = _f(env["freqs_hz"])
    for ax, blk in zip(axes, ("u", "z"), strict=True):
        ax.plot(_f(d["truth_freqs_hz"]),
                _dbm(_f(d[f"truth_delta_{blk}"]) / _f(d[f"overbound_{blk}"])),
                "C2-", lw=1.0, label=f"|Delta_{blk} true| / |W_{blk}| (10x finer grid)")
        ax.plot(fe, _dbm(_f(d[f"truth_envelope_delta_{blk}"]) / _f(env[f"gamma_{blk}_consistent"])),
                ".", color="C0", ms=2.5, label=f"|Delta_{blk} true| / consistent gamma_{blk} (envelope)")
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_ylim(-30.0, 25.0)
        _style(ax, f"ratio {blk} [dB re 1]", legend=True, xlabel=blk == "z")
    _layout(fig)
    return fig


#: Known causes of the truth falling outside a bound on the twin, keyed by a short tag.
_CAUSES = {
    "bracket": "the weak nonlinear bracket (its ~134 Hz spring mode couples to mode 5 near 182 Hz): "
               "its cubic force is periodic under a periodic input, so it looks like signal, "
               "biases the data's best linear approximation away from the small-signal truth, "
               "and no period-to-period covariance can see it",
    "harmonics": "third harmonics of the bracket's response (~143 Hz) land on mode 7 (~430 Hz), "
                 "the same bias",
    "between lines": "the truth peaks between two validation lines, where no data constrain the "
                     "overbound (the fine grid has ten points per line)",
    "isolated": "at the probability level p, a fraction of about 1 - p of the "
                "frequencies is expected outside",
}


def _cause(key: str, lo: float, hi: float) -> str:
    """Tag of the cause of an exception in ``[lo, hi]`` Hz (see :data:`_CAUSES`)."""
    if hi >= 120.0 and lo <= 200.0:
        return "bracket"
    if hi >= 400.0 and lo <= 450.0:
        return "harmonics"
    return "between lines" if key.startswith("overbound") else "isolated"


def _outside_text(v: Mapping[str, Any]) -> list[str]:
    """One line per bound listing where the truth is outside, then the causes."""
    out: list[str] = []
    used: set[str] = set()
    if "coverage_truth" not in v:  # recorded data: no truth, nothing to say about it
        return out
    names = {"gamma_u_consistent": "consistent gamma_u", "gamma_z_consistent": "consistent gamma_z",
             "overbound_u": "overbound W_u (10x finer grid)",
             "overbound_z": "overbound W_z (10x finer grid)"}
    for key, what in names.items():
        bands = v.get("truth_outside_hz", {}).get(key, [])
        if not bands:
            out.append(f"The twin's true |Delta| is inside the {what} everywhere.")
            continue
        parts = []
        for b in bands:
            tag = _cause(key, b["f_lo_hz"], b["f_hi_hz"])
            used.add(tag)
            where = (f"{b['f_lo_hz']:.1f} Hz" if b["f_lo_hz"] == b["f_hi_hz"]
                     else f"{b['f_lo_hz']:.1f}-{b['f_hi_hz']:.1f} Hz")
            parts.append(f"{where} ({b['n_points']} pt, up to {fmt(b['max_ratio'], '{:.2f}')}x, "
                         f"{tag})")
        out.append(f"True |Delta| outside the {what}: " + "; ".join(parts) + ".")
    if used:
        out.append("Causes (Fig. 6.9, ratio): " + "; ".join(
            f"{tag}: {_CAUSES[tag]}" for tag in _CAUSES if tag in used) + ".")
    return out


def _pct(x: Any) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def _coverage_outside(v: Mapping[str, Any], d: Mapping[str, Any], blk: str,
                      lo_hz: float = 120.0, hi_hz: float = 200.0) -> str:
    """Coverage of the consistent gamma by the truth away from the bracket's band (Hz)."""
    key = f"truth_envelope_delta_{blk}"
    if key not in d:
        return "-"
    env = v["envelope"]
    f = _f(env["freqs_hz"])
    keep = (f < lo_hz) | (f > hi_hz)
    inside = _f(d[key])[keep] <= _f(env[f"gamma_{blk}_consistent"])[keep] * (1 + 1e-9)
    return _pct(float(np.mean(inside)))


def _table(v: Mapping[str, Any], fig69: Mapping[str, Any]) -> Table:
    cov = v.get("coverage_truth", {})
    ou, oz = v["overbound_u"], v["overbound_z"]
    per = v["per_dataset"]
    n_freq = ", ".join(f"{n}: {len(d['freqs_hz'])}" for n, d in per.items())
    n_inc = sum(d["n_inconsistent_u"] + d["n_inconsistent_z"] for d in per.values())
    timings = v.get("stage_timings_s", {})

    def ob_row(blk: str, ob: Mapping[str, Any]) -> tuple[Any, ...]:
        return (f"overbound W_{blk}: order / median / p90 of |W|/gamma / min ratio",
                f"{_THESIS_ORDERS[blk]} (by hand) / - / - / -",
                (f"{ob['order']} / {ob['tightness_median']:.3g} / {ob['tightness_p90']:.3g} / "
                 f"{ob['min_ratio']:.4f}"))

    rows: list[tuple[Any, ...]] = [
        ("data sets (frequencies)", "4 (Sec. 6.2.2)", f"{len(per)} ({n_freq})"),
        ("periods per data set", "-", ", ".join(f"{k}: {p}" for k, p in v.get("n_periods", {}).items())),
        ("probability level", "99 %", f"{100 * v['probability']:g} %"),
        ("bound used by the overbounds", "smallest (Prop. 6.1)", v["bound"]),
        ob_row("u", ou),
        ob_row("z", oz),
        ("truth inside the smallest gamma (u, z)", "- (no truth)",
         f"{_pct(cov.get('gamma_u'))}, {_pct(cov.get('gamma_z'))}"),
        ("truth inside the consistent gamma (u, z)", "-",
         f"{_pct(cov.get('gamma_u_consistent'))}, {_pct(cov.get('gamma_z_consistent'))}"),
        ("truth inside the consistent gamma away from the bracket, 120-200 Hz left out (u, z)", "-",
         f"{_coverage_outside(v, fig69, 'u')}, {_coverage_outside(v, fig69, 'z')}"),
        ("truth inside the overbound, 10x finer grid (u, z)", "-",
         f"{_pct(cov.get('overbound_u'))}, {_pct(cov.get('overbound_z'))}"),
        ("frequencies where the data contradict the disturbance model (kappa > 1)", "-", str(n_inc)),
        ("GSSV bisection vs exact smallest gamma, max / disc size (u, z)", "-",
         (f"{fmt(v['gssv_max_abs_diff'].get('u'), '{:.2g}')}, "
          f"{fmt(v['gssv_max_abs_diff'].get('z'), '{:.2g}')}")),
        ("Bezout residual (6.8), max over all grids", "-", f"{v['bezout_max']:.2g}"),
        ("time: 3 experiments / validation [s]", "-",
         f"{fmt(timings.get('experiments'), '{:.1f}')} / {fmt(timings.get('validation'), '{:.1f}')}"),
    ]
    col = "twin" if "coverage_truth" in v else "this run (recorded data)"
    if "coverage_truth" not in v:  # recorded data: no rows on the truth
        rows = [row for row in rows if not str(row[0]).startswith("truth inside")]
    return Table("Model validation against the thesis (Ch. 6)", ("quantity", "thesis", col),
                 tuple(rows), note="Overbounds: " + str(ou.get("method", "")))


def validation_section(r: Mapping[str, Any]) -> Section:
    """Disturbance model, gammas, overbounds and model-set bands (Fig. 6.5, 6.6, 6.9-6.12).

    Parameters
    ----------
    r : Mapping
        Results with ``validation`` and ``figures.fig6_5`` .. ``fig6_12``.

    Returns
    -------
    Section
        The section.
    """
    v, figs = r["validation"], r["figures"]
    p = float(v["probability"])
    s = Section("Model validation (Ch. 6)")
    s.text(f"Four periodic closed-loop data sets with K_exp (Sec. 6.2.2): the identification "
           f"experiment itself, the same input with new noise, new random phases, and lines on a "
           f"0.5 Hz offset grid (2 s period). Per data set and frequency: the disturbance model "
           f"at {100 * p:g} % (eq. 6.29-6.34), and for each dual-Youla block (eq. 6.25) the "
           f"smallest |Delta| that does not invalidate the model (the thesis's gamma, Prop. 6.1, "
           f"checked by the generalized structured singular value) and the largest |Delta| "
           f"consistent with the data (beyond the thesis: the truth lies below it at the stated "
           f"probability). The overbounds W_u(z), W_z(z) (discrete time, 1 kHz) are fitted "
           f"automatically on the '{v['bound']}' gamma of every data point.")
    s.figure("Fig. 6.5", f"Bounds of the disturbance model at {100 * p:g} % per row of the "
             f"closed-loop column [z; y; u] / r_u, for each of the {len(figs['fig6_5'])} data "
             "sets.", _fig6_5(figs["fig6_5"]))
    d6 = figs["fig6_6"]
    s.figure("Fig. 6.6", f"Measured plant FRF ({d6['dataset']} data set) with the {100 * p:g} % "
             "interval of its disturbance model, and the identified model.", _fig6_6(d6, p))
    truth = ("the twin's true |Delta| on a 10x finer grid (black; the thesis could not draw it)"
             if "truth_delta_u" in figs["fig6_9"] else "no truth (recorded data)")
    s.figure("Fig. 6.9", "Per data set and frequency: the smallest gamma that does not invalidate "
             "the model (grey, thesis) and the largest consistent gamma (blue dots); the envelope "
             f"over the data sets (dashed), the automatic overbound |W| (green) and {truth}. "
             "Smallest gammas of 0 (model not invalidated by any perturbation) are off the axis.",
             _fig6_9(v, figs["fig6_9"]))
    if "truth_envelope_delta_u" in figs["fig6_9"]:
        s.figure("Fig. 6.9 (ratio)", "The twin's true |Delta| over the bounds: over the "
                 "consistent gamma on the validation frequencies (dots) and over the overbound "
                 "|W| on the 10x finer grid (green); above 0 dB the truth is outside the set.",
                 _fig6_9_ratio(v, figs["fig6_9"]))
    s.figure("Fig. 6.10", "The nonparametric perturbations of Fig. 6.9 (selected bound) on the "
             "coprime factors of the model (eq. 6.52, shaped coordinates): nominal (red dashed), "
             "perturbed set (cyan) and the data's factors (blue).", _fig6_10(figs["fig6_10"]))
    s.figure("Fig. 6.11", "Model set with the nonparametric gammas (eq. 6.25), exact bands (cyan: "
             "the image of a disc is a disc) and App. B's bounds (dashed), nominal model (red "
             "dashed), data of the four data sets (blue); phase bands are missing where the set "
             "surrounds the origin.",
             _fig_plants(figs["fig6_11"], figs["fig6_11"]["data"], "model set, exact"))
    s.figure("Fig. 6.12", "Model set with the parametric overbounds |W_u|, |W_z| on a 10x finer "
             "grid (cyan exact, dashed App. B), nominal model and data.",
             _fig_plants(figs["fig6_12"], figs["fig6_11"]["data"], "model set (overbounds), exact"))
    for line in _outside_text(v):
        s.text(line)
    s.table(_table(v, figs["fig6_9"]))
    return s
