"""Report sections of the plant (Ch. 2), the experiment (Sec. 2.2) and ``K_exp`` (Sec. 4.5.2)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from inferctl.report.common import THESIS, model_curves
from inferctl.report.document import Section, Table
from inferctl.report.plots import Curve, bode, lines

__all__ = ["experiment_section", "kexp_section", "plant_section"]


def _with_vlines(fig: Figure, xs: tuple[float, ...]) -> Figure:
    for ax in fig.axes:
        for x in xs:
            ax.axvline(x, color="0.5", ls=":", lw=0.8)
    return fig


def plant_section(r: Mapping[str, Any]) -> Section:
    """Render the twin's modes, the engineer's model and the mode shapes (Fig. 2.3 table, Fig. 2.4).

    Parameters
    ----------
    r : Mapping
        Results with ``twin``, ``engineer_model`` and ``figures.fig2_4``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("The plant: digital twin and engineer's model (Ch. 2)")
    modes = r["twin"]["modes_hz"]
    kinds = r["twin"].get("mode_kinds") or [""] * len(modes)
    rows = tuple((k + 1, f"{f:.2f}", kinds[k] if k < len(kinds) else "")
                 for k, f in enumerate(modes) if f < 1000)
    s.table(Table("Eigenfrequencies of the twin below 1 kHz (thesis Fig. 2.3: "
                  f"{THESIS['modes_hz']} Hz)", ("mode", "frequency [Hz]", "kind"), rows))
    s.text("Engineer's FEM model (Sec. 2.3, symmetric, no delay, few modes): "
           + ", ".join(f"{f:.1f}" for f in r["engineer_model"]["modes_hz"]) + " Hz.")
    d = r["figures"]["fig2_4"]
    series = []
    for k, sh in enumerate(d["shapes"]):
        kind = kinds[k] if k < len(kinds) else ""
        series.append((f"mode {k + 1} ({modes[k]:.1f} Hz{', ' + kind if kind else ''})", d["x_mm"],
                       sh / np.max(np.abs(sh)), "--" if kind == "rotation" else "-"))
    s.figure("Fig. 2.4", "Mode shapes of the twin (normalized); actuators a1, a3 and sensors s1, "
             "s3 at 50 and 450 mm, s2 at 250 mm (dotted lines).",
             _with_vlines(lines(series, xlabel="position [mm]", ylabel="deflection [-]",
                                size=(8.0, 4.2)), (50, 250, 450)))
    return s


def _fig2_3(r: Mapping[str, Any]) -> Figure:
    d = r["figures"]["fig2_3"]
    curves = []
    for name in ("z", "y"):
        g, std = d[f"G{name}"], d[f"G{name}_std"]
        band = (np.maximum(np.abs(g) - 3 * std, 1e-30), np.abs(g) + 3 * std)
        curves.append(Curve(f"G{name} estimate (3 sigma band)", d["freqs_hz"], g, "-", band))
    return bode(curves, ylabel="magnitude [dB re 1 m/A]")


def experiment_section(r: Mapping[str, Any]) -> Section:
    """Render the measured plant FRF against the truth and the FEM model (Fig. 2.3, 2.5).

    Parameters
    ----------
    r : Mapping
        Results with ``experiment``, ``frf``, ``twin`` and ``figures.fig2_3*``, ``fig2_5``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("The identification experiment: plant FRF (Sec. 2.2, Fig. 2.3, 2.5)")
    s.figure("Fig. 2.3", "Plant FRF from u = a1 = a3 to z = s2 and y = (s1+s3)/2, from the "
             f"closed-loop experiment ({r['experiment']['n_periods']} periods, process sensitivity "
             "over sensitivity), with 3-sigma confidence bands from the period-to-period variation.",
             _fig2_3(r))
    acc, e = r["frf"], r["figures"]["fig2_3b"]
    f = e["freqs_hz"]
    errs = [("|Gy est - Gy true| / |Gy true|", f, e["rel_error_gy"], "-"),
            ("|Gz est - Gz true| / |Gz true|", f, e["rel_error_gz"], "-"),
            ("estimated rel. std of Gy", f, e["rel_std_gy"], ":")]
    s.figure("Fig. 2.3b", "Estimate against the twin's exact linear FRF (the truth). "
             f"Max relative error up to {acc['f_max_hz']:.0f} Hz where the estimated relative std "
             f"is below {acc['rel_std_limit']}: {acc['max_rel_error_vs_truth']:.3g} "
             f"({acc['n_freqs_used']} of {acc['n_freqs']} frequencies); median "
             f"{acc['median_rel_error']:.3g}. The largest errors sit near anti-resonances and where "
             "the weak bracket nonlinearity distorts the response (the truth is the small-signal "
             "linearization).", lines(errs, xlabel="frequency [Hz]", ylabel="relative error",
                                     logx=True, logy=True))
    fem = r["figures"].get("fig2_5")
    if fem is not None:
        s.figure("Fig. 2.5", "Engineer's FEM model against the measured FRF: rotational modes, "
                 "aliasing, delay and the nonlinearity are what the FEM model lacks.",
                 bode([Curve("Gy FRF (1 Hz lines)", f, acc["Gy"], "C0-"),
                       Curve("Gz FRF (1 Hz lines)", f, acc["Gz"], "C2-"),
                       *model_curves(fem, "_fem", "FEM model", f)],
                      ylabel="magnitude [dB re 1 m/A]"))
    s.text(f"Output SNR of the raw record: y {r['twin']['snr_y_db']:.1f} dB, z "
           f"{r['twin']['snr_z_db']:.1f} dB (thesis: about 50 dB).")
    return s


def kexp_section(r: Mapping[str, Any]) -> Section:
    """Render the experimental controller's loop and margins (Fig. 4.6, Table 4.1).

    Parameters
    ----------
    r : Mapping
        Results with ``kexp`` (gains, margins) and ``figures.fig4_6``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("Experimental controller K_exp (Sec. 4.5.2, eq. 4.19, Table 4.1)")
    kx, d = r["kexp"], r["figures"]["fig4_6"]
    f, L = d["freqs_hz"], d["L"]
    fc = kx["margins"]["crossover_hz"]
    fig = bode([Curve("Gy K_exp (FRF)", f, L), Curve("Gy K_exp (FEM model)", f, d["L_fem"], "--"),
                Curve("S = 1/(1 + Gy K_exp) (FRF)", f, d["S"], "-"),
                Curve("S (twin truth)", f, d["S_truth"], ":")], phase=True, marks_hz=(fc,),
               ylabel="magnitude [dB re 1]")
    what = (f"gain {kx['gain']:.4g} A/m" if kx.get("loop_controller") is None
            else f"K_exp = {kx['loop_controller']}")
    s.figure("Fig. 4.6", f"Loop shape and sensitivity with K_exp ({what}, first "
             f"crossover {fc:.2f} Hz).", fig)
    th = THESIS["margins"]
    rows = []
    for key, label, unit in (("gain_margin", "gain margin", "dB"),
                             ("phase_margin", "phase margin", "deg"),
                             ("modulus_margin", "modulus margin (max|S|)", "dB")):
        vk, hk = f"{key}_{unit.lower()}", f"{key}_hz"
        rows.append((label, f"{th[vk]:.3g} {unit} at {th[hk]:.3g} Hz",
                     *(f"{kx[src][vk]:.3g} {unit} at {kx[src][hk]:.3g} Hz"
                       for src in ("margins", "margins_truth", "margins_fem_model"))))
    s.table(Table("Table 4.1: minimum stability margins of K_exp",
                  ("margin", "thesis", "measured FRF", "twin truth", "FEM model"), tuple(rows)))
    if kx.get("loop_controller") is not None:
        s.text(f"The controller in the loop of the experiments is {kx['loop_controller']}: the "
               "controller of the previous step of the iteration of identification and control "
               "(docs/iterate.md), not eq. (4.19); no pilot was run.")
        return s
    s.text("K_exp was first tuned on the FEM model (gain "
           f"{kx['gain_from_fem_model']:.4g}), run in a {kx['pilot_periods']}-period "
           "pilot experiment, and re-tuned on the pilot FRF; the FEM model's margins are optimistic "
           "because it lacks the delay and the higher modes.")
    return s
