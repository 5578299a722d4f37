"""Report section of robust inferential control (thesis Ch. 7: Table 7.1, Fig. 7.1-7.4).

Reads only ``results["robust"]`` and ``results["figures"]["fig7_*"]`` (frequencies in Hz).
Beyond the thesis: the mu curves of every D-K iteration, the worst-case curves, the Hankel
singular values of the reduction and the guarantee ``J(truth, K) <= J_WC(P, K)`` checked
against the twin's exact FRF, with a red line where it fails.  A run without truth (recorded
data, no ``robust.guarantee``) shows the model-based part and says what is left out.
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from inferctl.design.names import ControllerName as Ctrl
from inferctl.report.common import fmt, step_height_m, step_time_s
from inferctl.report.document import Section, Table
from inferctl.report.figures import ClosedLoopFigure, ControllerFigure, StepFigure
from inferctl.report.plots import Curve, bode, db, step_plot

__all__ = ["ROBUST_NAMES", "THESIS_TABLE_7_1", "robust_section"]

FArray = NDArray[np.float64]

#: Thesis Table 7.1: ``J(P4_CR), J(P9_CR), J_WC(P4), J_WC(P9)``.
THESIS_TABLE_7_1: dict[str, tuple[float | None, ...]] = {
    Ctrl.K_EXP: (123.01, 196.82, 125.50, 201.38), Ctrl.K4_NP: (3.12, 32.44, 5.37, 39.30),
    Ctrl.K9_NP: (None, 7.80, None, 70.54), Ctrl.K4_RP: (4.09, 41.18, 4.10, 49.45),
    Ctrl.K9_RP: (None, 9.34, None, 10.88)}
#: Thesis ratios (Sec. 7.2) and conservatism 10.88 / 9.34.
THESIS_RATIOS = {"ratio_wc": 4.55, "ratio_wc_np": 6.48, "conservatism": 1.16}
#: Controllers in table order.
ROBUST_NAMES: tuple[str, ...] = (Ctrl.K_EXP, Ctrl.K4_NP, Ctrl.K9_NP, Ctrl.K4_RP, Ctrl.K9_RP,
                                 Ctrl.K9_RP_DC, Ctrl.K4_RP_RED, Ctrl.K9_RP_RED)
#: Style per controller (thesis Fig. 7.1: K_exp blue -., K4_RP cyan --, K9_RP magenta -).
_STYLES = {Ctrl.K_EXP: "C0-.", Ctrl.K4_NP: "C1--", Ctrl.K9_NP: "C2-", Ctrl.K4_RP: "C9--", Ctrl.K9_RP: "C6-",
           Ctrl.K9_RP_DC: "C3-", Ctrl.K4_RP_RED: "C7--", Ctrl.K9_RP_RED: "C8-"}
_RED = '<p style="color:#c00000;font-weight:bold">{}</p>'


def _color(name: str) -> str:
    st = _STYLES.get(name, "k-")
    return st[:2] if st.startswith("C") else st[0]


def _f(x: Any) -> FArray:
    """Float array (``None`` from strict JSON becomes NaN)."""
    if isinstance(x, np.ndarray):
        return np.asarray(x, dtype=float)
    return np.array([np.nan if v is None else v for v in x], dtype=float)


def _fig7_1(d: Mapping[str, Any]) -> Figure:
    fig = ControllerFigure.from_json(d)
    f, out = fig.freqs_hz, []
    for name in (Ctrl.K_EXP, Ctrl.K4_RP, Ctrl.K9_RP):  # as thesis Fig. 7.1 (the nominal ones: Fig. 5.1)
        K = fig.responses.get(name)
        if isinstance(K, tuple):
            out.append(Curve(f"{name} K1 (r_z)", f, K[0], _STYLES[name]))
            out.append(Curve(f"{name} K2 (e_y)", f, K[1], _color(name) + ":"))
        elif K is not None:
            out.append(Curve(name, f, K, _STYLES[name]))
    return bode(out, ylabel="|K| [dB re 1 A/m]")


def _fig7_2(d: Mapping[str, Any]) -> Figure:
    fig = ClosedLoopFigure.from_json(d)
    f, curves = fig.freqs_hz, []
    for name in (Ctrl.K_EXP, Ctrl.K4_RP, Ctrl.K9_RP, Ctrl.K9_NP):
        if name not in fig.model:
            continue
        z, y = fig.model[name]
        curves.append(Curve(f"{name}: r_z -> z (model)", f, z, _STYLES[name]))
        curves.append(Curve(f"{name}: r_z -> y (model)", f, y, _color(name) + ":"))
    return bode(curves, phase=False, ylabel="|T| [dB re 1 m/m]")


def _runs(d: Mapping[str, Any], where: str, names: tuple[str, ...]) -> dict[str, tuple[Any, Any]]:
    runs = StepFigure.from_json(d).on(where)
    return {k: runs[k] for k in names if k in runs}


def _steps_fig(r: Mapping[str, Any], d: Mapping[str, Any], *, twin: bool) -> Figure:
    names = (Ctrl.K4_RP, Ctrl.K9_RP, Ctrl.K9_RP_DC, Ctrl.K9_NP)
    t = _f(d["t_s"])
    ref = np.where(t >= step_time_s(r) - 1e-12, step_height_m(r), 0.0)
    model = _runs(d, "model", names)
    on = "the twin" if twin else "the identified model"
    title = f"Step of {1e3 * step_height_m(r):.3g} mm in r_z on {on}"
    if twin:
        meas = _runs(d, "twin", names)
        return step_plot(t, meas, reference=ref, title=title, styles=_STYLES,
                         overlay={k: v for k, v in model.items() if k in meas} or None,
                         overlay_label="model")
    return step_plot(t, model, reference=ref, title=title, styles=_STYLES)


def _mu_fig(d: Mapping[str, Any], dk: Mapping[str, Any]) -> Figure:
    fig = Figure(figsize=(8.0, 6.0))
    axes = fig.subplots(2, 1, sharex=True)
    for ax, key in zip(axes, (Ctrl.K4_RP, Ctrl.K9_RP), strict=True):
        if key not in d:
            continue
        f = _f(d[key]["freqs_hz"])
        kept = dk[key]["best_iteration"]
        for i, c in enumerate(d[key]["curves"]):
            best = i == kept
            ax.plot(f, _f(c), "-", lw=1.8 if best else 0.9,
                    color=f"C{i % 10}", label=f"iteration {i}" + (" (kept)" if best else ""))
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_ylabel(f"skewed mu upper bound [-]\n({'four' if key == 'K4_RP' else 'nine'}-block)")
        ax.set_title(f"{key}: D-K iterations", fontsize=10)
        ax.legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("frequency [Hz]")
    fig.tight_layout()
    return fig


def _wc_fig(d: Mapping[str, Any]) -> Figure:
    fig = Figure(figsize=(8.0, 4.2))
    ax = fig.subplots(1, 1)
    for name in ROBUST_NAMES:
        p9 = d.get(name, {}).get("P9")
        if p9 is None or name.endswith("_red"):
            continue
        up = _f(p9["upper"])
        ax.plot(_f(p9["freqs_hz"]), db(np.where(np.isfinite(up), up, np.nan)), _STYLES[name],
                lw=1.2, label=name)
    ax.set_xscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("skewed mu on P9 [dB re 1]")
    ax.legend(fontsize=8, loc="best", ncol=2)
    fig.tight_layout()
    return fig


def _hsv_fig(d: Mapping[str, Any], red: Mapping[str, Any]) -> Figure:
    fig = Figure(figsize=(8.0, 3.8))
    ax = fig.subplots(1, 1)
    for name, r in red.items():
        if name not in d:
            continue
        s = _f(d[name])
        k = np.arange(1, s.size + 1)
        ax.semilogy(k, np.maximum(s, 1e-16), "o-", ms=3, color=_color(name), lw=0.8,
                    label=f"{name} (order {r['full_order']}, kept {r['order']})")
        ax.axvline(r["order"] + 0.5, color=_color(name), ls=":", lw=1.0)
    ax.set_xlabel("state index of [N~ M~] (coprime factors of K_s)")
    ax.set_ylabel("Hankel singular value [-]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


def _table_7_1(rb: Mapping[str, Any]) -> Table:
    truth = "guarantee" in rb  # a run without truth (recorded data) has no truth columns
    rows = []
    for name in ROBUST_NAMES:
        if name not in rb["J"]:
            continue
        j = rb["J"][name]
        jm, jw, jt = j["J_model"], j["J_wc"], j.get("J_truth") or {}
        th = THESIS_TABLE_7_1.get(name, (None,) * 4)
        g4 = "{:.4g}"
        stable = (rb.get("stable_on_twin") or {}).get(name, True)
        cols = ((fmt(jt.get("J4"), g4), fmt(jt.get("J9"), g4)) if stable else ("unstable", "unstable")) \
            if truth else ()
        rows.append((name, fmt(jm.get("J4"), g4), fmt(jm.get("J9"), g4), fmt(jw.get("P4"), g4),
                     fmt(jw.get("P9"), g4), *cols,
                     " / ".join(fmt(x, "{:.2f}") for x in th) if name in THESIS_TABLE_7_1 else "-"))
    head = ("controller", "J(P4_CR)", "J(P9_CR)", "J_WC(P4)", "J_WC(P9)",
            *(("J4 truth", "J9 truth") if truth else ()), "thesis: P4_CR / P9_CR / WC P4 / WC P9")
    where = " and on the twin's exact FRF" if truth else " (no truth: recorded data)"
    return Table("Table 7.1: criteria on the nominal model (P4_CR, P9_CR), worst case over the "
                 f"validated sets (P4, P9){where}", head, tuple(rows),
                 note="J(P4_CR) = J4 (eq. 3.5), J(P9_CR) = J9 (eq. 3.14); J_WC: peak of the "
                      "skewed-mu upper bound over the analysis grid, refined near its three "
                      "largest peaks, with the uncertainty fixed at "
                      "|Delta_u| <= |W_u|, |Delta_z| <= |W_z| (Def. 7.1; inf: not robustly "
                      "stable). '_red': reduced to the lowest order within 2 % of J_WC.")


def _guarantee_table(rb: Mapping[str, Any]) -> Table:
    rows = []
    for name in ROBUST_NAMES:
        g = rb["guarantee"].get(name)
        if not g:
            continue
        for pset, r in (("P9", g), ("P4", g.get("P4"))):
            if not r:
                continue
            verdict = ("no guarantee (J_WC infinite)" if not r["applies"] else
                       "holds" if r["holds"] else "FAILS")
            rel = "-" if r["slack_rel"] is None else f"{r['slack_rel']:.2%}"
            rows.append((name, pset, "yes" if r["stable_on_truth"] else "NO",
                         fmt(r["J_truth"], "{:.5g}") if r["stable_on_truth"] else "unstable",
                         fmt(r["J_wc"], "{:.5g}"), fmt(r["slack"]), rel,
                         verdict))
    return Table("The guarantee on the twin: stable and J(truth, K) <= J_WC(P, K)",
                 ("controller", "set", "stable on twin", "J truth", "J_WC", "slack J_WC - J",
                  "slack rel.", "guarantee"), tuple(rows),
                 note="J truth: the same criterion (J9 for P9, J4 for P4) on the twin's exact FRF "
                      "(2000 frequencies, refined near the peaks). It holds whenever the twin is "
                      "in the validated model set.")


def _dk_table(rb: Mapping[str, Any]) -> Table:
    rows = []
    for key, d in rb["dk"].items():
        peaks = ", ".join(fmt(x, "{:.4g}") for x in d["mu_peak_per_iteration"])
        orders = "; ".join(",".join(str(o) for o in x) or "-" for x in d["dscale_orders"])
        rows.append((key, d["iterations"], d["best_iteration"], peaks, orders,
                     ", ".join(str(o) for o in d["controller_order_per_iteration"]),
                     d["stop_reason"], fmt(d["time_s"], "{:.1f}")))
    head = ("design", "iterations", "kept", "peak mu_s per iteration",
            "D-scale orders per iteration", "controller orders", "stop reason", "time [s]")
    return Table("Skewed-mu D-K iteration (eq. 7.6)", head, tuple(rows),
                 note=f"Analysis grid of the D-K iteration: {rb['dk']['K9_RP']['n_freq']} "
                      "frequencies; the kept controller has the lowest peak.")


def _dk_convergence_table(rb: Mapping[str, Any]) -> Table:
    """D-K per iteration: peak, fit loss of the D-step against the improvement it bought."""
    rows = []
    for key, d in rb["dk"].items():
        if "fit_loss_per_iteration" not in d:
            continue
        imp = d["improvement_per_iteration"]
        for i, peak in enumerate(d["mu_peak_per_iteration"]):
            rows.append((key, i, fmt(peak, "{:.5g}"), fmt(imp[i], "{:+.2%}"),
                         fmt(d["fit_loss_per_iteration"][i], "{:.2e}"),
                         ",".join(str(o) for o in d["dscale_orders"][i]) or "-",
                         ", ".join(fmt(e, "{:.3f}") for e in d["dscale_peak_region_errors_log10"][i])
                         or "-", d["kstep_syntheses_per_iteration"][i],
                         len(d["probe_freqs_hz_per_iteration"][i]),
                         fmt(d["timings_s"]["per_iteration"][i], "{:.1f}")))
    return Table("D-K convergence: peak per iteration, the D-step's fit loss and the improvement",
                 ("design", "iteration", "peak mu_s", "improvement", "fit loss", "D orders",
                  "peak-region |d| error [dec]", "K-step syntheses", "probes", "time [s]"),
                 tuple(rows),
                 note="fit loss: grid peak of sigma_max(D_fit M U D_fit^-1) over that with the "
                      "optimal D, minus 1 (what the fitted D-scales cost the next K-step); "
                      "improvement: decrease of the peak against the previous iteration; "
                      "probes: frequencies added where the scaled loop's continuous peak "
                      "(H-infinity norm) exceeded the grid's.")


def _interval_table(rb: Mapping[str, Any]) -> Table:
    """``J_WC`` in ``[lower, upper]`` over all frequencies, with the gap."""
    rows = []
    for name in ROBUST_NAMES:
        for pset, iv in (rb.get("J_wc_interval", {}).get(name) or {}).items():
            if iv is None:
                continue
            rows.append((name, pset, fmt(iv["J_model"], "{:.5g}"), fmt(iv["lower"], "{:.5g}"),
                         fmt(iv["upper"], "{:.5g}"), fmt(iv["gap_rel"], "{:.2%}"),
                         fmt(iv["grid_upper"], "{:.5g}"), iv["n_probes"], iv["reason"] or "-"))
    return Table("Certified worst case: J_WC in [lower, upper] over all frequencies",
                 ("controller", "set", "J nominal", "lower", "upper", "gap", "grid peak",
                  "probes", "note"), tuple(rows),
                 note="lower: the largest skewed-mu lower bound (a model of the set attains it) "
                      "or the nominal criterion (the nominal model is in the set); upper: a level "
                      "a with ||D F_l(P, K) U_a D^-1||_inf <= a for fitted D-scales, a bound at "
                      "every frequency (docs/robust.md). J_WC in Table 7.1 is the upper value.")


def _red_table(rb: Mapping[str, Any]) -> Table:
    rows = [(name, r["full_order"], r["order"], fmt(r["J_wc_full"], "{:.4g}"),
             fmt(r["J_wc_reduced"], "{:.4g}"), fmt(r["error_bound"], "{:.3g}"),
             ", ".join(f"{int(o)}: {fmt(v, '{:.4g}')}" for o, v in r["tried"]))
            for name, r in rb["reduction"].items()]
    return Table("Controller reduction (coprime balanced truncation)",
                 ("controller", "full order", "reduced order", "J_WC full", "J_WC reduced",
                  "HSV error bound", "orders tried: J_WC"), tuple(rows))


def _summary(rb: Mapping[str, Any]) -> str:
    th = THESIS_RATIOS
    ratios = (f"Worst case on P9: J_WC(K4_RP)/J_WC(K9_RP) = {fmt(rb['ratio_wc'])} (thesis "
              f"{th['ratio_wc']}), J_WC(K9_NP)/J_WC(K9_RP) = {fmt(rb['ratio_wc_np'])} (thesis "
              f"{th['ratio_wc_np']}). ")
    model = fmt(rb.get("conservatism_model"), "{:.4f}")
    if "conservatism" not in rb:
        return (ratios + f"Conservatism J_WC(P9, K9_RP)/J9(P9_CR, K9_RP) against the nominal "
                f"model = {model} (thesis: 10.88/9.34 = {th['conservatism']}); against the truth "
                "it is left out (no truth).")
    return (ratios + f"Conservatism J_WC(P9, K9_RP)/J9(truth, K9_RP) = "
            f"{fmt(rb['conservatism'], '{:.4f}')} (thesis, against its nominal model: 10.88/9.34 = "
            f"{th['conservatism']}; ours against the nominal model: {model}).")


def robust_section(r: Mapping[str, Any]) -> Section:
    """Render Table 7.1, Fig. 7.1-7.4, the D-K diagnostics, the reduction and the guarantee.

    Parameters
    ----------
    r : Mapping
        Results with ``robust`` and ``figures.fig7_*``.

    Returns
    -------
    Section
        The section.
    """
    rb, figs = r["robust"], r["figures"]
    s = Section("Robust control (Ch. 7)")
    s.text("Skewed-mu synthesis (Def. 7.1, eq. 7.6) on the model set validated in Ch. 6: the "
           "identified model with dual-Youla perturbations bounded by the automatic overbounds "
           "W_u, W_z. K4_RP minimizes the worst case of the four-block criterion over P4 (Delta_u "
           "only), K9_RP that of the nine-block inferential criterion over P9 (Delta_z, Delta_u).")
    for w in rb.get("warnings", []):
        s.blocks.append(_RED.format(html.escape(w)))
    truth = "guarantee" in rb
    if not truth:
        s.text(f"Recorded data: the rows on the truth are {rb.get('truth', 'left out')}. "
               f"Step responses: {rb.get('steps', 'predicted on the model')}.")
    elif not rb.get("warnings"):
        s.text("The guarantee holds on the twin for every controller with a finite J_WC: each "
               "is stable on the twin and its criterion on the twin's exact FRF is at most its "
               "worst case.")
    s.table(_table_7_1(rb))
    s.text(_summary(rb))
    if truth:
        s.table(_guarantee_table(rb))
    s.figure("Fig. 7.1", "Controllers: K_exp and the robust K4_RP, K9_RP (K9_RP: columns K1 for "
             "r_z and, dotted, K2 for e_y); the nominal ones are in Fig. 5.1.", _fig7_1(figs["fig7_1"]))
    s.figure("Fig. 7.2", "Closed loops r_z -> z (solid/dashed) and r_z -> y (dotted) on the "
             "identified model.", _fig7_2(figs["fig7_2"]))
    steps = figs["fig7_3_7_4"]
    s.figure("Fig. 7.3", "Simulated step responses on the identified model (K9_NP for "
             "comparison).", _steps_fig(r, steps, twin=False))
    if _runs(steps, "twin", (Ctrl.K4_RP, Ctrl.K9_RP, Ctrl.K9_RP_DC, Ctrl.K9_NP)):
        s.figure("Fig. 7.4", "Step responses measured on the twin (noise, quantization, "
                 "nonlinearity), the model's prediction dotted.", _steps_fig(r, steps, twin=True))
    s.figure("Fig. 7.5 (mu per D-K iteration)", "Skewed-mu upper bound of the closed loop per "
             "D-K iteration (iteration 0: the unscaled H-infinity design); the kept controller "
             "bold.", _mu_fig(figs["fig7_mu"], rb["dk"]))
    s.figure("Fig. 7.6 (worst case)", "Skewed mu on the nine-block set P9 per frequency: its "
             "peak is J_WC(P9, K).", _wc_fig(figs["fig7_wc"]))
    s.table(_dk_table(rb))
    if any("fit_loss_per_iteration" in d for d in rb["dk"].values()):
        s.table(_dk_convergence_table(rb))
    if rb.get("J_wc_interval"):
        s.table(_interval_table(rb))
    if figs.get("fig7_hsv"):
        s.figure("Fig. 7.7 (reduction)", "Hankel singular values of the normalized coprime "
                 "factors [N~ M~] of the robust controllers (from a balanced realization); "
                 "dotted: the kept order, the lowest with J_WC within 2 % of the full controller.",
                 _hsv_fig(figs["fig7_hsv"], rb["reduction"]))
        s.table(_red_table(rb))
        same = [n for n, x in rb["reduction"].items() if x["order"] == x["full_order"]]
        if same:
            s.text(f"Not reduced: {', '.join(same)}. Every lower order tried (bisection on the "
                   "order) gives a controller that is not robustly stable (J_WC = inf), so the "
                   "'_red' rows are the full controllers.")
    t = rb.get("stage_timings_s", {})
    grading = f", grading on the twin {fmt(t.get('grading'), '{:.1f}')} s" if truth else ""
    s.text(f"Stage time: design (D-K, Table 7.1, reduction) {fmt(t.get('design'), '{:.1f}')} s"
           f"{grading}.")
    return s
