"""Report sections of the nominal controllers (FEM model: Sec. 4.5.2; identified model: Ch. 5)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from inferctl.report.common import COLORS, NAMES, STYLES, THESIS, fmt, step_height_m, step_time_s
from inferctl.report.document import Section, Table
from inferctl.report.figures import ClosedLoopFigure, ControllerFigure, StepFigure
from inferctl.report.plots import Curve, bode, step_plot

__all__ = ["fem_section", "nominal_section"]


def _controller_fig(d: Mapping[str, Any]) -> Figure:
    """Bode curves of the controllers at the twin's rate (K9 as its two columns)."""
    fig = ControllerFigure.from_json(d)
    f, out = fig.freqs_hz, []
    for name in NAMES:
        K = fig.responses.get(name)
        if isinstance(K, tuple):
            out.append(Curve(f"{name} K1 (r_z)", f, K[0], STYLES[name]))
            out.append(Curve(f"{name} K2 (e_y)", f, K[1], COLORS[name] + ":"))
        elif K is not None:
            out.append(Curve(name, f, K, STYLES[name]))
    return bode(out, ylabel="magnitude [dB re 1 A/m]")


def _closed_loop_fig(d: Mapping[str, Any], stable: Mapping[str, bool]) -> Figure:
    """Draw the closed loops on the model and, for loops stable on the twin, on its exact FRF."""
    fig = ClosedLoopFigure.from_json(d)
    f, curves = fig.freqs_hz, []
    for name in NAMES:
        curves.append(Curve(f"{name}: r_z -> z (model)", f, fig.model[name][0], STYLES[name]))
        if stable.get(name, False):
            curves.append(Curve(f"{name}: r_z -> z (twin truth)", f, fig.truth_mag[name],
                                COLORS[name] + ":"))
    return bode(curves, phase=False, ylabel="magnitude [dB re 1 m/m]")


def _runs(d: Mapping[str, Any], where: str) -> dict[str, tuple[Any, Any]]:
    """``{name: (z, y)}`` of the runs ``where`` (``"model"`` or ``"twin"``) in a steps figure."""
    runs = StepFigure.from_json(d).on(where)
    return {k: runs[k] for k in NAMES if k in runs}


def _steps_fig(r: Mapping[str, Any], d: Mapping[str, Any], on: str, *, twin_main: bool,
               overlay: bool) -> Figure:
    """Step responses on the model (or the twin) with the other dotted."""
    title = f"Step of {1e3 * step_height_m(r):.3g} mm in r_z on {on}"
    t = d["t_s"]
    ref = np.where(t >= step_time_s(r) - 1e-12, step_height_m(r), 0.0)
    main, other = _runs(d, "model"), _runs(d, "twin")
    if twin_main:
        main, other = other, main
    if twin_main:
        other = {k: v for k, v in other.items() if k in main}
    return step_plot(t, main, reference=ref, title=title, styles=STYLES,
                     overlay=(other or None) if overlay else None,
                     overlay_label="model" if twin_main else "twin")


def _jtable(n: Mapping[str, Any], caption: str, thesis: bool) -> Table:
    rows = []
    for name in NAMES:
        jm, jt = n["J_model"].get(name, {}), n["J_truth"].get(name, {})
        stable = bool(n["stable_on_twin"].get(name))
        truth = [fmt(jt.get("J4")), fmt(jt.get("J9"))] if stable else ["unstable", "unstable"]
        row = [name, fmt(jm.get("J4")), fmt(jm.get("J9")), *truth, "yes" if stable else "NO"]
        if thesis:
            t4, t9 = THESIS["table51"].get(name, (None, None))
            row += [fmt(t4), fmt(t9)]
        rows.append(tuple(row))
    head = ["controller", "J4 model", "J9 model", "J4 truth", "J9 truth", "stable on twin"]
    if thesis:
        head += ["J4 thesis", "J9 thesis"]
    return Table(caption, tuple(head), tuple(rows),
                 note="J4 = ||F_l(P4, Ks)||inf (eq. 3.5), J9 = ||W F_l(P9, Ks) V||inf (eq. 3.14), "
                      "Ks = W1^-1 K; 'truth' evaluates the same criteria on the twin's exact FRF "
                      "(2000 log-spaced frequencies, refined near the peaks); a loop that is "
                      "unstable on the twin has no J there ('unstable').")


def _step_cells(m: Mapping[str, Any] | None) -> list[str]:
    if m is None:
        return ["unstable", "-"]
    return [fmt(m["overshoot_pct"], "{:.1f}"), fmt(m["settling_time_s"], "{:.3f}")]


def _step_table(n: Mapping[str, Any], caption: str, rms: Mapping[str, Any] | None = None) -> Table:
    rows = []
    sm = n.get("step_metrics") or {}
    for name in NAMES:
        row: list[str] = [name]
        for src in (n["steps_model"][name], n["steps_twin"][name]):
            row += _step_cells(src["z"]) + _step_cells(src["y"])
        for where in ("model", "twin"):  # design.step_metrics: final value of z over the step
            m = (sm.get(where) or {}).get(name)
            row.append("unstable" if m is None and where in sm else
                       "-" if m is None else fmt(m.get("final_ratio"), "{:.3f}"))
        if rms is not None:
            rr = rms.get(name) or {}
            row += [fmt(rr.get("z"), "{:.3g}"), fmt(rr.get("y"), "{:.3g}")]
        rows.append(tuple(row))
    head = ["controller", "model z OS %", "model z ts [s]", "model y OS %", "model y ts [s]",
            "twin z OS %", "twin z ts [s]", "twin y OS %", "twin y ts [s]",
            "model z final/step", "twin z final/step"]
    if rms is not None:
        head += ["RMS(z model - z twin)/step", "RMS(y model - y twin)/step"]
    return Table(caption, tuple(head), tuple(rows),
                 note="OS: overshoot relative to the step; ts: 2 % settling time after the step "
                      "(inf: not settled within the simulated time).")


def fem_section(r: Mapping[str, Any]) -> Section:
    """Render the controllers designed on the engineer's FEM model (Fig. 4.9-4.11).

    Parameters
    ----------
    r : Mapping
        Results with ``fem_design`` and ``figures.fig4_9`` .. ``fig4_11``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("Nominal controllers on the engineer's FEM model (Sec. 4.5.2, Fig. 4.9-4.11)")
    figs, d = r["figures"], r["fem_design"]
    s.figure("Fig. 4.9", "Controllers designed on the FEM model: K_exp, the standard optimal "
             "K4_NP (four-block) and the inferential K9_NP (nine-block, columns K1 for r_z and K2 "
             "for e_y).", _controller_fig(figs["fig4_9"]))
    s.figure("Fig. 4.10", "Closed-loop r_z -> z on the FEM model (and, dotted, with the twin's "
             "exact FRF, for the loops that are stable on the twin).",
             _closed_loop_fig(figs["fig4_10"], d["stable_on_twin"]))
    s.figure("Fig. 4.11", "Step responses on the FEM model (solid/dashed) and on the twin "
             "(dotted, only for controllers that are stable on the twin).",
             _steps_fig(r, figs["fig4_11"], "the FEM model", twin_main=False,
                        overlay=True))
    s.table(_jtable(d, f"J table for the FEM design (gamma4 = {d['gamma4']:.4g}, "
                       f"gamma9 = {d['gamma9']:.4g})", thesis=False))
    s.table(_step_table(d, "Step-response figures, FEM design"))
    unstable = [k for k, v in d["stable_on_twin"].items() if not v]
    s.text(f"J9(K4_NP)/J9(K9_NP) on the FEM model: {d['ratio_model']:.3g}. "
           + ("" if all(d["stable_on_twin"].values()) else
              "No J on the twin's truth for the loops that are unstable on it ('unstable' in the "
              "table): a J of an unstable loop is the norm of a response that does not exist. ")
           + (f"Unstable on the twin: {', '.join(unstable)}: the FEM model lacks the twin's "
              "computational delay, zero-order hold, rotational modes and aliased high modes, and "
              "a 60 Hz-bandwidth design on it does not survive them. This is why the method "
              "identifies a control-relevant model from data." if unstable else
              "All three controllers are stable on the twin."))
    return s


def _nominal_text(n: Mapping[str, Any]) -> tuple[str, str]:
    best = (f" Best achievable J9 on the truth (nine-block synthesis on the twin's full linear "
            f"model): {fmt(n.get('best_achievable_J9_truth'), '{:.4g}')}; J9(truth, K9_NP) is "
            f"{fmt(n.get('J9_truth_K9_NP_over_best'), '{:.3g}')} times that.")
    ratio = (f"J9(K4_NP)/J9(K9_NP): {n['ratio_model']:.3g} on the identified model, "
             f"{fmt(n['ratio_truth'])} on the twin's exact FRF (thesis, on its identified model: "
             f"{THESIS['ratio_nominal']}).{best}")
    dc = (f"K9_NP_dc = [c K1, K2] with c = {n['dc_prefilter']:.3g}: the nine-block criterion (3.14) "
          "does not force z to track r_z at DC (its r_z column at DC, [beta2 beta1 (rho - 1); "
          "beta1 rho; 0] with rho = K1(0)/K2(0), is smallest at rho = beta2^2/(1 + beta2^2) and the "
          "H-infinity optimum, whose peak lies elsewhere, leaves rho free), so K9_NP settles short "
          "of the step; the static prefilter c gives z = r_z at DC on the model, at the price of "
          f"J9 = {fmt(n['J_model']['K9_NP_dc']['J9'])} instead of "
          f"{fmt(n['J_model']['K9_NP']['J9'])}. "
          f"J9(K4_NP)/J9(K9_NP_dc) = {n['ratio_model_dc']:.3g} on the model, "
          f"{fmt(n['ratio_truth_dc'])} on the truth.")
    return ratio, dc


def nominal_section(r: Mapping[str, Any]) -> Section:
    """Render the controllers designed on the identified model (Table 5.1, Fig. 5.1-5.5).

    Parameters
    ----------
    r : Mapping
        Results with ``nominal`` and ``figures.fig5_1``, ``fig5_2``, ``fig5_4_5_5``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("Nominal controllers for the identified model (Ch. 5, Table 5.1, Fig. 5.1-5.5)")
    n, figs = r["nominal"], r["figures"]
    s.table(_jtable(n, f"Table 5.1: criteria (gamma4 = {n['gamma4']:.4g}, gamma9 = "
                       f"{n['gamma9']:.4g})", thesis=True))
    for text in _nominal_text(n):
        s.text(text)
    s.figure("Fig. 5.1", "Controllers for the identified model.", _controller_fig(figs["fig5_1"]))
    s.figure("Fig. 5.2", "Closed-loop r_z -> z with the identified model (and dotted with the "
             "twin's exact FRF).", _closed_loop_fig(figs["fig5_2"], n["stable_on_twin"]))
    steps = figs["fig5_4_5_5"]
    s.figure("Fig. 5.4", "Simulated step responses on the identified model.",
             _steps_fig(r, steps, "the identified model", twin_main=False,
                        overlay=False))
    if _runs(steps, "twin"):
        s.figure("Fig. 5.5", "Step responses measured on the twin (noise, quantization and the "
                 "nonlinearity included), with the model's prediction dotted.",
                 _steps_fig(r, steps, "the twin", twin_main=True, overlay=True))
    s.table(_step_table(n, "Step-response figures on the model and the twin",
                        rms=n.get("rms_model_vs_twin_rel_step")))
    return s
