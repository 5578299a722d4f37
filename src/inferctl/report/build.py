"""The run report: the thesis's figures and tables for the twin, with the numbers of the run.

Every figure's data also goes to ``results["figures"][fig_id]`` (frequencies in Hz).
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.criteria import closed_loop_rz
from inferctl.lti.frd import FrequencyResponse
from inferctl.report.document import Section, Table, build_html
from inferctl.report.plots import Curve, bode, lines, step_plot

#: Thesis values for comparison (Fig. 2.3, Table 4.1, Table 5.1, Sec. 4.5.3).
THESIS: dict[str, Any] = {
    "modes_hz": "4-5, 10, 35, ~100, 185, ~330, 430",
    "margins": {"gain_margin_db": 11.0, "gain_margin_hz": 184.0, "phase_margin_deg": 22.9,
                "phase_margin_hz": 37.2, "modulus_margin_db": 8.64, "modulus_margin_hz": 38.0},
    "table51": {"K_exp": (123.01, 196.82), "K4_NP": (3.12, 32.44), "K9_NP": (None, 7.80)},
    "ratio_nominal": 4.16,
    "order": 9,
}

_COLORS = {"K_exp": "C0", "K4_NP": "C1", "K9_NP": "C2", "K9_NP_dc": "C3"}
_STYLES = {"K_exp": "C0-.", "K4_NP": "C1--", "K9_NP": "C2-", "K9_NP_dc": "C3-"}
_NAMES = ("K_exp", "K4_NP", "K9_NP", "K9_NP_dc")


def _resp(sys: control.LTI, omega: NDArray[np.float64], out: int = 0, inp: int = 0) -> NDArray:
    return FrequencyResponse.from_system(sys, omega).data[:, out, inp]


def _fmt(x: Any, spec: str = "{:.3g}") -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not np.isfinite(x):
        return "inf"
    return spec.format(x) if isinstance(x, (int, float)) else str(x)


class _Figures:
    """Collects the data of every figure for results.json."""

    def __init__(self) -> None:
        self.data: dict[str, Any] = {}

    def add(self, fig_id: str, **arrays: Any) -> None:
        self.data[fig_id] = arrays


def build_report(cfg: Any, results: dict[str, Any], **st: Any) -> str:
    """Build the HTML report; adds ``results["figures"]`` (the data of every figure)."""
    figs = _Figures()
    sections = [
        _summary(results),
        _plant_section(results, st, figs),
        _kexp_section(results, st, figs),
        _fem_section(results, st, figs),
        _ident_section(results, st, figs),
        _nominal_section(results, st, figs),
        _run_section(results),
    ]
    results["figures"] = figs.data
    return build_html(
        "inferctl: identification for robust inferential control on the beam twin",
        sections,
        meta=f"Seed {cfg.seed}. Method of Grassens (2010), TU/e. Frequencies in Hz.",
    )


# ----------------------------------------------------------------------------- summary
def _summary(r: dict[str, Any]) -> Section:
    s = Section("Summary: the thesis's headline figures on the twin")
    nom, fd = r["nominal"], r["fem_design"]
    rows = (
        ("identified model order", THESIS["order"], r["identification"]["order"]),
        ("J9(K4_NP)/J9(K9_NP), identified model", THESIS["ratio_nominal"], nom["ratio_model"]),
        ("J9(K4_NP)/J9(K9_NP), twin's exact FRF", "-", nom["ratio_truth"]),
        ("J9(K4_NP)/J9(K9_NP), FEM model", "-", fd["ratio_model"]),
        ("J9(truth, K9_NP) / best achievable", "-", nom.get("J9_truth_K9_NP_over_best")),
        ("K_exp phase margin [deg]", THESIS["margins"]["phase_margin_deg"],
         r["kexp"]["margins"]["phase_margin_deg"]),
        ("FRF max rel. error vs truth (<= 400 Hz)", "-", r["frf"]["max_rel_error_vs_truth"]),
    )
    s.table(Table("Headline figures", ("quantity", "thesis", "this run"),
                  tuple((a, _fmt(b), _fmt(c, "{:.4g}")) for a, b, c in rows)))
    s.text(
        "Ratios carry over from the thesis's beam to the twin; absolute values do not (the twin's "
        "units, damping and noise differ). The twin's exact FRF is the truth the thesis never had: "
        "every controller is graded on it as well as on the model it was designed for."
    )
    return s


# ----------------------------------------------------------------------------- Ch. 2
def _plant_section(r: dict[str, Any], st: dict[str, Any], figs: _Figures) -> Section:
    s = Section("The plant: digital twin and engineer's model (Ch. 2)")
    twin, fem, exp = st["twin"], st["fem"], st["exp"]
    modes = r["twin"]["modes_hz"]
    kinds = r["twin"].get("mode_kinds") or [""] * len(modes)
    rows = tuple((k + 1, f"{f:.2f}", kinds[k] if k < len(kinds) else "")
                 for k, f in enumerate(modes) if f < 1000)
    s.table(Table("Eigenfrequencies of the twin below 1 kHz (thesis Fig. 2.3: "
                  f"{THESIS['modes_hz']} Hz)", ("mode", "frequency [Hz]", "kind"), rows))
    s.text("Engineer's FEM model (Sec. 2.3, symmetric, no delay, few modes): "
           + ", ".join(f"{f:.1f}" for f in r["engineer_model"]["modes_hz"]) + " Hz.")
    plant = exp.frf.plant
    f = plant.freqs_hz
    std = plant.std()
    curves = []
    for k, name in enumerate(("z", "y")):
        g = plant.response(name, 0)
        band = (np.maximum(np.abs(g) - 3 * std[:, k, 0], 1e-30), np.abs(g) + 3 * std[:, k, 0])
        curves.append(Curve(f"G{name} estimate (3 sigma band)", f, g, "-", band))
    s.figure("Fig. 2.3", "Plant FRF from u = a1 = a3 to z = s2 and y = (s1+s3)/2, from the "
             f"closed-loop experiment ({r['experiment']['n_periods']} periods, process sensitivity "
             "over sensitivity), with 3-sigma confidence bands from the period-to-period variation.",
             bode(curves))
    figs.add("fig2_3", freqs_hz=f, Gz=plant.response("z", 0), Gy=plant.response("y", 0),
             Gz_std=std[:, 0, 0], Gy_std=std[:, 1, 0])
    acc = r["frf"]
    errs = [("|Gy est - Gy true| / |Gy true|", f,
             np.abs(plant.response("y", 0) - exp.truth.response("y", 0))
             / np.abs(exp.truth.response("y", 0)), "-"),
            ("|Gz est - Gz true| / |Gz true|", f,
             np.abs(plant.response("z", 0) - exp.truth.response("z", 0))
             / np.abs(exp.truth.response("z", 0)), "-"),
            ("estimated rel. std of Gy", f, std[:, 1, 0] / np.abs(plant.response("y", 0)), ":")]
    s.figure("Fig. 2.3b", "Estimate against the twin's exact linear FRF (the truth). "
             f"Max relative error up to {acc['f_max_hz']:.0f} Hz where the estimated relative std "
             f"is below {acc['rel_std_limit']}: {acc['max_rel_error_vs_truth']:.3g} "
             f"({acc['n_freqs_used']} of {acc['n_freqs']} frequencies); median "
             f"{acc['median_rel_error']:.3g}. The largest errors sit near anti-resonances and where "
             "the weak bracket nonlinearity distorts the response (the truth is the small-signal "
             "linearization).", lines(errs, xlabel="frequency [Hz]", ylabel="relative error",
                                     logx=True, logy=True))
    x = np.linspace(0, 0.5, 201)
    shapes = twin.mode_shapes(x)
    beam_kinds = r["twin"].get("mode_kinds") or []
    series = []
    for k in range(min(7, shapes.shape[0])):
        kind = beam_kinds[k] if k < len(beam_kinds) else ""
        sh = shapes[k] / np.max(np.abs(shapes[k]))
        series.append((f"mode {k + 1} ({modes[k]:.1f} Hz{', ' + kind if kind else ''})", 1e3 * x,
                       sh, "--" if kind == "rotation" else "-"))
    s.figure("Fig. 2.4", "Mode shapes of the twin (normalized); actuators a1, a3 and sensors s1, "
             "s3 at 50 and 450 mm, s2 at 250 mm (dotted lines).",
             _with_vlines(lines(series, xlabel="position [mm]", ylabel="deflection [-]",
                                size=(8.0, 4.2)), (50, 250, 450)))
    figs.add("fig2_4", x_mm=1e3 * x, shapes=shapes[:7])
    om = plant.omega_rad_s
    fem_f = FrequencyResponse.from_system(fem.sys, om)
    s.figure("Fig. 2.5", "Engineer's FEM model against the measured FRF: rotational modes, "
             "aliasing, delay and the nonlinearity are what the FEM model lacks.",
             bode([Curve("Gy FRF", f, plant.response("y", 0)),
                   Curve("Gy FEM model", f, fem_f.response("y", 0), "--"),
                   Curve("Gz FRF", f, plant.response("z", 0)),
                   Curve("Gz FEM model", f, fem_f.response("z", 0), "--")]))
    figs.add("fig2_5", freqs_hz=f, Gy_fem=fem_f.response("y", 0), Gz_fem=fem_f.response("z", 0))
    s.text(f"Output SNR of the raw record: y {r['twin']['snr_y_db']:.1f} dB, z "
           f"{r['twin']['snr_z_db']:.1f} dB (thesis: about 50 dB).")
    return s


def _with_vlines(fig: Any, xs: tuple[float, ...]) -> Any:
    for ax in fig.axes:
        for x in xs:
            ax.axvline(x, color="0.5", ls=":", lw=0.8)
    return fig


# ----------------------------------------------------------------------------- Sec. 4.5.2
def _kexp_section(r: dict[str, Any], st: dict[str, Any], figs: _Figures) -> Section:
    s = Section("Experimental controller K_exp (Sec. 4.5.2, eq. 4.19, Table 4.1)")
    kx, exp, fem = st["kexp"], st["exp"], st["fem"]
    plant = exp.frf.plant
    f, om = plant.freqs_hz, plant.omega_rad_s
    K = _resp(kx.kexp.K_discrete, om)
    L = plant.response("y", 0) * K
    Lt = exp.truth.response("y", 0) * K
    Lf = FrequencyResponse.from_system(fem.sys, om).response("y", 0) * _resp(kx.kexp.K_continuous, om)
    fig = bode([Curve("Gy K_exp (FRF)", f, L), Curve("Gy K_exp (FEM model)", f, Lf, "--"),
                Curve("S = 1/(1 + Gy K_exp) (FRF)", f, 1 / (1 + L), "-"),
                Curve("S (twin truth)", f, 1 / (1 + Lt), ":")], phase=True,
               marks_hz=(r["kexp"]["margins"]["crossover_hz"],))
    s.figure("Fig. 4.6", f"Loop shape and sensitivity with K_exp (gain {kx.kexp.k:.4g} A/m, first "
             f"crossover {r['kexp']['margins']['crossover_hz']:.2f} Hz).", fig)
    figs.add("fig4_6", freqs_hz=f, L=L, S=1 / (1 + L), L_fem=Lf)
    th = THESIS["margins"]
    rows = []
    for key, label, unit in (("gain_margin", "gain margin", "dB"),
                             ("phase_margin", "phase margin", "deg"),
                             ("modulus_margin", "modulus margin (max|S|)", "dB")):
        vk = f"{key}_{unit.lower()}"
        hk = f"{key}_hz"
        rows.append((label,
                     f"{th[vk]:.3g} {unit} at {th[hk]:.3g} Hz",
                     *(f"{r['kexp'][src][vk]:.3g} {unit} at {r['kexp'][src][hk]:.3g} Hz"
                       for src in ("margins", "margins_truth", "margins_fem_model"))))
    s.table(Table("Table 4.1: minimum stability margins of K_exp",
                  ("margin", "thesis", "measured FRF", "twin truth", "FEM model"), tuple(rows)))
    s.text("K_exp was first tuned on the FEM model (gain "
           f"{r['kexp']['gain_from_fem_model']:.4g}), run in a {r['kexp']['pilot_periods']}-period "
           "pilot experiment, and re-tuned on the pilot FRF; the FEM model's margins are optimistic "
           "because it lacks the delay and the higher modes.")
    return s


# ----------------------------------------------------------------------------- controllers
def _controller_curves(stage: Any, om: NDArray, f: NDArray) -> list[Curve]:
    """Bode curves of the controllers at the twin's rate (K9 as its two columns)."""
    out = []
    for name, Kd in stage.controllers_discrete.items():
        if Kd.ninputs == 2:
            out.append(Curve(f"{name} K1 (r_z)", f, _resp(Kd, om, 0, 0), _STYLES[name]))
            out.append(Curve(f"{name} K2 (e_y)", f, _resp(Kd, om, 0, 1), _COLORS[name] + ":"))
        else:
            out.append(Curve(name, f, _resp(Kd, om), _STYLES[name]))
    return out


def _jtable(stage: Any, caption: str, thesis: bool) -> Table:
    rows = []
    for name in _NAMES:
        jm = stage.J_model.get(name, {})
        jt = stage.J_truth.get(name, {})
        row = [name, _fmt(jm.get("J4")), _fmt(jm.get("J9")), _fmt(jt.get("J4")), _fmt(jt.get("J9")),
               "yes" if stage.stable_on_twin.get(name) else "NO"]
        if thesis:
            t4, t9 = THESIS["table51"].get(name, (None, None))
            row += [_fmt(t4), _fmt(t9)]
        rows.append(tuple(row))
    head = ["controller", "J4 model", "J9 model", "J4 truth", "J9 truth", "stable on twin"]
    if thesis:
        head += ["J4 thesis", "J9 thesis"]
    return Table(caption, tuple(head), tuple(rows),
                 note="J4 = ||F_l(P4, Ks)||inf (eq. 3.5), J9 = ||W F_l(P9, Ks) V||inf (eq. 3.14), "
                      "Ks = W1^-1 K; 'truth' evaluates the same criteria on the twin's exact FRF "
                      "(2000 log-spaced frequencies, refined near the peaks); J on the truth is "
                      "meaningful only for controllers that are stable on the twin.")


def _closed_loop_fig(stage: Any, G_model: Any, truth: FrequencyResponse, om: NDArray,
                     f: NDArray) -> tuple[Any, dict[str, Any]]:
    curves, data = [], {"freqs_hz": f}
    for name in _NAMES:
        Kd = stage.controllers_discrete[name]
        cl_t = closed_loop_rz(truth, Kd)
        cl_m = FrequencyResponse.from_system(closed_loop_rz(G_model, stage.controllers_model[name]), om)
        curves.append(Curve(f"{name}: r_z -> z (model)", f, cl_m.response(0, 0), _STYLES[name]))
        tr = np.interp(np.log(om), np.log(truth.omega_rad_s), np.abs(cl_t.response(0, 0)))
        curves.append(Curve(f"{name}: r_z -> z (twin truth)", f, tr, _COLORS[name] + ":"))
        data[f"{name}_rz_z_model"] = cl_m.response(0, 0)
        data[f"{name}_rz_y_model"] = cl_m.response(1, 0)
    return bode(curves, phase=False), data


def _steps(stage: Any, step_m: float, title: str, twin: bool,
           render: bool = True) -> tuple[Any, dict[str, Any]]:
    resp = {k: (v.z, v.y) for k, v in stage.steps_model.items()}
    t = next(iter(stage.steps_model.values())).t_s
    overlay = None
    if twin:
        overlay = {k: (v.z, v.y) for k, v in stage.steps_twin.items() if v.stable
                   and v.z.size == t.size}
    ref = np.where(t >= 0.1 - 1e-12, step_m, 0.0)
    fig = (step_plot(t, resp, reference=ref, title=title, styles=_STYLES, overlay=overlay)
           if render else None)
    data = {"t_s": t, **{f"{k}_z_model": v[0] for k, v in resp.items()},
            **{f"{k}_y_model": v[1] for k, v in resp.items()}}
    if overlay:
        data.update({f"{k}_z_twin": v[0] for k, v in overlay.items()})
        data.update({f"{k}_y_twin": v[1] for k, v in overlay.items()})
    return fig, data


def _step_table(stage: Any, caption: str, rms: dict[str, Any] | None = None) -> Table:
    rows = []
    for name in _NAMES:
        sm, stw = stage.steps_model[name], stage.steps_twin[name]
        row = [name]
        for s_ in (sm, stw):
            for m in (s_.metrics_z, s_.metrics_y):
                row += ([_fmt(m.overshoot_pct, "{:.1f}"), _fmt(m.settling_time_s, "{:.3f}")]
                        if m is not None else ["unstable", "-"])
        if rms is not None:
            rr = rms.get(name) or {}
            row += [_fmt(rr.get("z"), "{:.3g}"), _fmt(rr.get("y"), "{:.3g}")]
        rows.append(tuple(row))
    head = ["controller", "model z OS %", "model z ts [s]", "model y OS %", "model y ts [s]",
            "twin z OS %", "twin z ts [s]", "twin y OS %", "twin y ts [s]"]
    if rms is not None:
        head += ["RMS(z model - z twin)/step", "RMS(y model - y twin)/step"]
    return Table(caption, tuple(head), tuple(rows),
                 note="OS: overshoot relative to the 0.05 mm step; ts: 2 % settling time after the "
                      "step at 0.1 s (inf: not settled within the simulated time).")


def _fem_section(r: dict[str, Any], st: dict[str, Any], figs: _Figures) -> Section:
    s = Section("Nominal controllers on the engineer's FEM model (Sec. 4.5.2, Fig. 4.9-4.11)")
    stage, fem, truth = st["fem_stage"], st["fem"], st["truth_dense"]
    om = st["exp"].frf.plant.omega_rad_s
    f = om / (2 * np.pi)
    fig = bode(_controller_curves(stage, om, f))
    s.figure("Fig. 4.9", "Controllers designed on the FEM model: K_exp, the standard optimal "
             "K4_NP (four-block) and the inferential K9_NP (nine-block, columns K1 for r_z and K2 "
             "for e_y).", fig)
    fig, data = _closed_loop_fig(stage, fem.sys, truth, om, f)
    s.figure("Fig. 4.10", "Closed-loop r_z -> z on the FEM model (and, dotted, with the twin's "
             "exact FRF: meaningful only where the loop is stable on the twin).", fig)
    figs.add("fig4_10", **data)
    fig, data = _steps(stage, st_step(r), "Step of 0.05 mm in r_z on the FEM model", twin=True)
    s.figure("Fig. 4.11", "Step responses on the FEM model (solid/dashed) and on the twin "
             "(dotted, only for controllers that are stable on the twin).", fig)
    figs.add("fig4_11", **data)
    d = r["fem_design"]
    s.table(_jtable(stage, f"J table for the FEM design (gamma4 = {d['gamma4']:.4g}, "
                           f"gamma9 = {d['gamma9']:.4g})", thesis=False))
    s.table(_step_table(stage, "Step-response figures, FEM design"))
    unstable = [k for k, v in d["stable_on_twin"].items() if not v]
    s.text(f"J9(K4_NP)/J9(K9_NP) on the FEM model: {d['ratio_model']:.3g}. "
           + (f"Unstable on the twin: {', '.join(unstable)}: the FEM model lacks the twin's "
              "computational delay, zero-order hold, rotational modes and aliased high modes, and "
              "a 60 Hz-bandwidth design on it does not survive them. This is why the method "
              "identifies a control-relevant model from data." if unstable else
              "All three controllers are stable on the twin."))
    return s


def st_step(r: dict[str, Any]) -> float:
    """Step height (m) from the configuration stored in the results."""
    return float(r["config"]["step"]["step_m"])


# ----------------------------------------------------------------------------- Ch. 4
def _ident_section(r: dict[str, Any], st: dict[str, Any], figs: _Figures) -> Section:
    s = Section("Control-relevant identification (Ch. 4, Fig. 4.13-4.17)")
    ident, exp = st["ident"], st["exp"]
    fit = ident.fit
    F, M = ident.factors.data, fit.factors_model_
    f = F.freqs_hz
    curves = []
    for k, name in enumerate(("N_z", "N_y", "D")):
        curves.append(Curve(f"{name} data", f, F.data[:, k, 0], "-"))
        curves.append(Curve(f"{name} model", f, M.data[:, k, 0], "--"))
    s.figure("Fig. 4.13", "Control-relevant coprime factors [N_z; N_y; D] of the data (eq. 4.8, "
             "from the closed-loop FRF, shaped coordinates) and of the identified order-"
             f"{fit.order_} model.", bode(curves, phase=False))
    figs.add("fig4_13", freqs_hz=f, data=F.data[:, :, 0], model=M.data[:, :, 0])
    it = np.arange(1, len(fit.criterion_per_iteration_) + 1)
    s.figure("Fig. 4.14", "Convergence of Lawson's iteration: the weighted criterion (4.10) and "
             "the H-infinity fit error max_i sigma(eps_i).",
             lines([("weighted criterion (4.10)", it, fit.criterion_per_iteration_, "-"),
                    ("H-infinity fit error", it, fit.hinf_per_iteration_, "--")],
                   xlabel="Lawson iteration", ylabel="criterion", logy=True))
    figs.add("fig4_14", iteration=it, criterion=fit.criterion_per_iteration_,
             hinf=fit.hinf_per_iteration_)
    snaps_w = fit.lawson_weights_
    its = ", ".join(str(k) for k in sorted(k for k in snaps_w if isinstance(k, int)))
    s.figure("Fig. 4.15", f"Lawson weights w_i after iterations {its} (thesis: 4, 5, 15, 50; a "
             "snapshot beyond the last iteration holds the final weights).",
             lines([(f"iteration {k}", f, v, "-") for k, v in sorted(snaps_w.items())
                    if isinstance(k, int)], xlabel="frequency [Hz]", ylabel="w_i", logx=True,
                   logy=True))
    figs.add("fig4_15", freqs_hz=f, **{f"it{k}": v for k, v in snaps_w.items()})
    snaps = fit.error_sigma_
    eq = fit.equiripple_points_
    s.figure("Fig. 4.16", f"Maximum singular value of the error eps_i per frequency; circles: the "
             f"{len(eq)} largest local maxima ({fit.n_equiripple_1pct_} within 1 % of the maximum; "
             f"n_par = {fit.n_par_}).",
             lines([(f"iteration {k}", f, v, "-") for k, v in sorted(snaps.items())
                    if isinstance(k, int)],
                   xlabel="frequency [Hz]", ylabel="sigma_max(eps)", logx=True, logy=True,
                   markers=[(f[eq], fit.sigma_[eq], "equi-ripple points")]))
    figs.add("fig4_16", freqs_hz=f, final=fit.sigma_, equiripple_freqs_hz=f[eq],
             **{f"it{k}": v for k, v in snaps.items()})
    pm = ident.plant_model_frf
    plant = exp.frf.plant
    s.figure("Fig. 4.17", "Measured FRF, identified plant and the twin's truth.",
             bode([Curve("Gy FRF", f, plant.response("y", 0)),
                   Curve("Gy identified", f, pm.response("y", 0), "--"),
                   Curve("Gz FRF", f, plant.response("z", 0)),
                   Curve("Gz identified", f, pm.response("z", 0), "--"),
                   Curve("Gy truth", f, exp.truth.response("y", 0), ":")]))
    figs.add("fig4_17", freqs_hz=f, Gy_model=pm.response("y", 0), Gz_model=pm.response("z", 0))
    s.figure("Order selection", f"H-infinity fit error against model order (20 Lawson "
             f"iterations each): {ident.order_reason}. Order used: {fit.order_} (configuration: "
             f"{r['config']['identification']['order']}).",
             lines([("fit error", ident.orders, ident.order_errors, "o-")], xlabel="order",
                   ylabel="H-infinity fit error", logy=True))
    figs.add("order_selection", orders=ident.orders, hinf_fit_error=ident.order_errors)
    idr = r["identification"]
    s.table(Table("Identification figures", ("quantity", "value"), (
        ("model order (thesis: 9)", idr["order"]),
        ("real parameters n_par", idr["n_par"]),
        ("Lawson iterations (best at)", f"{idr['lawson_iterations']} ({idr['best_iteration']})"),
        ("H-infinity fit error (at)", f"{idr['hinf_fit_error']:.4g} ({idr['hinf_fit_freq_hz']:.1f} Hz)"),
        ("condition number of the regression", f"{idr['condition_number']:.3g}"),
        ("stabilized by K_exp", idr["stable_under_K_exp"]),
    )))
    return s


# ----------------------------------------------------------------------------- Ch. 5
def _nominal_section(r: dict[str, Any], st: dict[str, Any], figs: _Figures) -> Section:
    s = Section("Nominal controllers for the identified model (Ch. 5, Table 5.1, Fig. 5.1-5.5)")
    stage, ident, truth = st["nominal"], st["ident"], st["truth_dense"]
    om = st["exp"].frf.plant.omega_rad_s
    f = om / (2 * np.pi)
    n = r["nominal"]
    s.table(_jtable(stage, f"Table 5.1: criteria (gamma4 = {n['gamma4']:.4g}, gamma9 = "
                           f"{n['gamma9']:.4g})", thesis=True))
    s.text(f"J9(K4_NP)/J9(K9_NP): {n['ratio_model']:.3g} on the identified model, "
           f"{n['ratio_truth']:.3g} on the twin's exact FRF (thesis, on its identified model: "
           f"{THESIS['ratio_nominal']}). Best achievable J9 on the truth (nine-block synthesis on "
           f"the twin's full linear model): {_fmt(n['best_achievable_J9_truth'], '{:.4g}')}; "
           f"J9(truth, K9_NP) is {_fmt(n['J9_truth_K9_NP_over_best'], '{:.3g}')} times that.")
    s.text(f"K9_NP_dc = [c K1, K2] with c = {n['dc_prefilter']:.3g}: the nine-block criterion (3.14) "
           "does not force z to track r_z at DC (its r_z column at DC, [beta2 beta1 (rho - 1); "
           "beta1 rho; 0] with rho = K1(0)/K2(0), is smallest at rho = beta2^2/(1 + beta2^2) and the "
           "H-infinity optimum, whose peak lies elsewhere, leaves rho free), so K9_NP settles short "
           "of the step; the static prefilter c gives z = r_z at DC on the model, at the price of "
           f"J9 = {_fmt(n['J_model']['K9_NP_dc']['J9'])} instead of {_fmt(n['J_model']['K9_NP']['J9'])}. "
           f"J9(K4_NP)/J9(K9_NP_dc) = {n['ratio_model_dc']:.3g} on the model, "
           f"{n['ratio_truth_dc']:.3g} on the truth.")
    s.figure("Fig. 5.1", "Controllers for the identified model.",
             bode(_controller_curves(stage, om, f)))
    fig, data = _closed_loop_fig(stage, ident.model, truth, om, f)
    s.figure("Fig. 5.2", "Closed-loop r_z -> z with the identified model (and dotted with the "
             "twin's exact FRF).", fig)
    figs.add("fig5_2", **data)
    fig, _ = _steps(stage, st_step(r), "Step of 0.05 mm in r_z on the identified model",
                    twin=False)
    s.figure("Fig. 5.4", "Simulated step responses on the identified model.", fig)
    _, data = _steps(stage, st_step(r), "", twin=True, render=False)
    twin_resp = {k: (v.z, v.y) for k, v in stage.steps_twin.items() if v.stable}
    if twin_resp:
        t = next(v.t_s for v in stage.steps_twin.values() if v.stable)
        ref = np.where(t >= 0.1 - 1e-12, st_step(r), 0.0)
        s.figure("Fig. 5.5", "Step responses measured on the twin (noise, quantization and the "
                 "nonlinearity included), with the model's prediction dotted.",
                 step_plot(t, twin_resp, reference=ref, styles=_STYLES,
                           title="Step of 0.05 mm in r_z on the twin",
                           overlay={k: (v.z, v.y) for k, v in stage.steps_model.items()
                                    if k in twin_resp},
                           overlay_label="model"))
    figs.add("fig5_4_5_5", **data)
    s.table(_step_table(stage, "Step-response figures on the model and the twin",
                        rms=n.get("rms_model_vs_twin_rel_step")))
    return s


def _run_section(r: dict[str, Any]) -> Section:
    s = Section("Run")
    run = r.get("run", {})
    rows = tuple((k, f"{v:.2f}") for k, v in run.get("timings_s", {}).items())
    s.table(Table("Stage timings [s]", ("stage", "time"), rows))
    s.text(f"Cache hits: {', '.join(run.get('cache_hits', [])) or 'none'}; recomputed: "
           f"{', '.join(run.get('cache_misses', [])) or 'none'}. inferctl {run.get('version', '')}, "
           f"Python {run.get('python', '')} on {run.get('machine', '')}.")
    return s
