"""Report sections of a run on recorded data (no truth): plant, FRF, margins, controllers.

They read only ``results.json`` data, like every section, and say what is left out: the
twin's exact FRF, its runs of new controllers and the best achievable design have no
counterpart on recorded data, so those figures and rows are omitted, not approximated.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from inferctl.report.common import NAMES, STYLES, fmt, model_curves
from inferctl.report.document import Section, Table
from inferctl.report.figures import ClosedLoopFigure, ControllerFigure, StepFigure
from inferctl.report.plots import Curve, bode, lines, step_plot

__all__: list[str] = []

NO_TRUTH_NOTE = ("Recorded data: the plant's exact frequency response is unknown and new "
                 "controllers cannot be run on it, so the comparisons with the truth, the runs on "
                 "the plant and the best achievable design of a twin run are left out.")


def recorded_plant_section(r: Mapping[str, Any]) -> Section:
    """Render the records, their consistency checks and the periodicity figure.

    Parameters
    ----------
    r : Mapping
        Results with ``plant_source`` and ``figures.periodicity``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("The plant: recorded experiments")
    src = r["plant_source"]
    s.text(f"Plant: {src['kind']}, sampling time {src['ts_s']:g} s. {NO_TRUTH_NOTE}")
    recs = src.get("records", {})
    rows = tuple((n, v.get("file", "-"), v.get("n_samples", "-"),
                  fmt(v.get("controller_residual_a"), "{:.3g}"),
                  fmt(v.get("controller_tolerance_a"), "{:.3g}"),
                  fmt(v.get("periodicity_y_max"), "{:.3g}")) for n, v in recs.items())
    if rows:
        s.table(Table("Records and their consistency checks (u = K(r_y - y) + r_u on the "
                      "steady-state periods; periodicity of y)",
                      ("experiment", "file", "samples", "max |u - r_u - K e| [A]",
                       "tolerance [A]", "max period deviation / rms (y)"), rows))
    per = r.get("figures", {}).get("periodicity", {})
    if per:
        series = [(f"{n}: y", np.arange(np.asarray(d["y"]).size), d["y"], "-") for n, d in per.items()]
        s.figure("Periodicity", "Rms deviation of each period of y from the mean of the "
                 "steady-state periods, over the rms of that mean (the transient periods are "
                 "high; a periodic record stays at the noise-to-signal ratio).",
                 lines(series, xlabel="period", ylabel="deviation / rms", logy=True))
    return s


def recorded_experiment_section(r: Mapping[str, Any]) -> Section:
    """Render the measured plant FRF, its confidence band and the FEM model (Fig. 2.3, 2.5).

    Parameters
    ----------
    r : Mapping
        Results with ``experiment``, ``frf``, ``plant_source`` and ``figures.fig2_3``, ``fig2_5``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("The identification experiment: plant FRF (Sec. 2.2, Fig. 2.3, 2.5)")
    d, fem = r["figures"]["fig2_3"], r["figures"]["fig2_5"]
    f = d["freqs_hz"]
    s.figure("Fig. 2.3", f"Plant FRF from the recorded closed-loop experiment "
             f"({r['experiment']['n_periods']} periods) with 3-sigma bands.",
             bode([Curve("Gy FRF", f, d["Gy"]), Curve("Gy 3 sigma", f, 3 * np.asarray(d["Gy_std"]), ":"),
                   Curve("Gz FRF", f, d["Gz"]), Curve("Gz 3 sigma", f, 3 * np.asarray(d["Gz_std"]), ":")],
                  phase=False))
    s.figure("Fig. 2.5", "Engineer's FEM model against the measured FRF.",
             bode([Curve("Gy FRF (1 Hz lines)", f, d["Gy"], "C0-"),
                   Curve("Gz FRF (1 Hz lines)", f, d["Gz"], "C2-"),
                   *model_curves(fem, "_fem", "FEM model", f)]))
    src = r["plant_source"]
    s.text(f"Output SNR of the record: y {src['snr_y_db']:.1f} dB, z {src['snr_z_db']:.1f} dB. "
           "Fig. 2.3b (error against the truth) is left out: there is no truth.")
    return s


def recorded_margins_section(r: Mapping[str, Any]) -> Section:
    """Render the margins of ``K_exp`` on the measured FRF and the FEM model (Table 4.1, Fig. 4.6).

    Parameters
    ----------
    r : Mapping
        Results with ``kexp`` and ``figures.fig4_6``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("The experimental controller K_exp (Sec. 4.5.2, Table 4.1, Fig. 4.6)")
    k = r["kexp"]
    keys = ("crossover_hz", "gain_margin_db", "phase_margin_deg", "modulus_margin_db")
    s.table(Table("Margins of K_exp (the twin's truth column is left out)",
                  ("margin", "measured FRF", "FEM model"),
                  tuple((key, fmt(k["margins"].get(key), "{:.4g}"),
                         fmt(k["margins_fem_model"].get(key), "{:.4g}")) for key in keys)))
    d = r["figures"]["fig4_6"]
    f = d["freqs_hz"]
    s.figure("Fig. 4.6", "Loop Gy K_exp and sensitivity on the measured FRF and the FEM model.",
             bode([Curve("L measured", f, d["L"]), Curve("S measured", f, d["S"], "--"),
                   Curve("L FEM model", f, d["L_fem"], ":")]))
    return s


def model_controller_section(r: Mapping[str, Any], name: str, title: str,
                             fig_ids: tuple[str, str, str]) -> Section:
    """Render controllers designed and graded on a model: J table, responses, predicted steps.

    Parameters
    ----------
    r : Mapping
        Results with ``r[name]`` and the three figures.
    name : str
        ``fem_design`` or ``nominal``.
    title : str
        Section title.
    fig_ids : tuple of str
        Controllers, closed loops and steps figure ids.

    Returns
    -------
    Section
        The section.
    """
    s = Section(title)
    n, figs = r[name], r["figures"]
    rows = tuple((k, fmt(n["J_model"].get(k, {}).get("J4"), "{:.4g}"),
                  fmt(n["J_model"].get(k, {}).get("J9"), "{:.4g}"),
                  n["controller_orders"].get(k, "-")) for k in NAMES if k in n["J_model"])
    s.table(Table(f"Criteria on the model (gamma4 = {n['gamma4']:.4g}, gamma9 = {n['gamma9']:.4g})",
                  ("controller", "J4 model", "J9 model", "order"), rows,
                  note="Columns on the twin's truth are left out: recorded data has no truth."))
    s.text(f"J9(K4_NP) / J9(K9_NP) on the model: {n['ratio_model']:.3g}.")
    c = ControllerFigure.from_json(figs[fig_ids[0]])
    f = c.freqs_hz
    curves = []
    for k in NAMES:
        K = c.responses.get(k)
        if isinstance(K, tuple):
            curves += [Curve(f"{k} K1 (r_z)", f, K[0], STYLES[k]),
                       Curve(f"{k} K2 (e_y)", f, K[1], STYLES[k])]
        elif K is not None:
            curves.append(Curve(k, f, K, STYLES[k]))
    s.figure(fig_ids[0], "Controllers at the plant's rate.", bode(curves))
    cl = ClosedLoopFigure.from_json(figs[fig_ids[1]])
    s.figure(fig_ids[1], "Closed-loop r_z -> z on the model.",
             bode([Curve(k, f, cl.model[k][0], STYLES[k]) for k in NAMES if k in cl.model],
                  phase=False))
    st = StepFigure.from_json(figs[fig_ids[2]])
    t = st.t_s
    model = st.on("model")
    runs = {k: model[k] for k in NAMES if k in model}
    s.figure(fig_ids[2], "Step responses predicted on the model (a recorded plant cannot run "
             "a new controller).", step_plot(t, runs, title="predicted on the model",
                                             styles=STYLES))
    return s
