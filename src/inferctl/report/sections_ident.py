"""Report section of the control-relevant identification (Ch. 4, Fig. 4.13-4.17)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from inferctl.report.common import model_curves
from inferctl.report.document import Section, Table
from inferctl.report.figures import Snapshots
from inferctl.report.plots import Curve, bode, lines

__all__ = ["identification_section"]


def _iterations(d: Mapping[str, Any]) -> list[tuple[int, Any]]:
    """``[(k, data)]`` of the snapshots of a figure, by iteration."""
    return Snapshots.from_json(d["snapshots"]).items()


def _complex(x: Any) -> Any:
    """Return a response stored as ``{"real", "imag"}`` (``results.json``) or as an array."""
    if isinstance(x, Mapping):
        return np.asarray(x["real"]) + 1j * np.asarray(x["imag"])
    return np.asarray(x)


def _factors_fig(d: Mapping[str, Any]) -> Any:
    f, curves = d["freqs_hz"], []
    for name in d["data"]:
        curves.append(Curve(f"{name} data", f, _complex(d["data"][name]), "-"))
        curves.append(Curve(f"{name} model", f, _complex(d["model"][name]), "--"))
    return bode(curves, phase=False, ylabel="magnitude [dB re 1]")


def _convergence_figs(s: Section, figs: Mapping[str, Any], idr: Mapping[str, Any]) -> None:
    """Fig. 4.14-4.16: Lawson's iteration, its weights and the error per frequency."""
    d14 = figs["fig4_14"]
    s.figure("Fig. 4.14", "Convergence of Lawson's iteration: the weighted criterion (4.10) and "
             "the H-infinity fit error max_i sigma(eps_i).",
             lines([("weighted criterion (4.10)", d14["iteration"], d14["criterion"], "-"),
                    ("H-infinity fit error", d14["iteration"], d14["hinf"], "--")],
                   xlabel="Lawson iteration", ylabel="criterion", logy=True))
    d15 = figs["fig4_15"]
    snaps_w = _iterations(d15)
    its = ", ".join(str(k) for k, _ in snaps_w)
    s.figure("Fig. 4.15", f"Lawson weights w_i after iterations {its} (thesis: 4, 5, 15, 50; this "
             f"run stopped after {idr['lawson_iterations']} iterations, so only the snapshots of "
             "iterations that ran are shown).",
             lines([(f"iteration {k}", d15["freqs_hz"], v, "-") for k, v in snaps_w],
                   xlabel="frequency [Hz]", ylabel="w_i", logx=True, logy=True))
    d16 = figs["fig4_16"]
    n_eq = len(d16["equiripple_freqs_hz"])
    s.figure("Fig. 4.16", f"Maximum singular value of the error eps_i per frequency; circles: the "
             f"{n_eq} largest local maxima ({idr['n_equiripple_1pct']} within 1 % of the maximum; "
             f"n_par = {idr['n_par']}).",
             lines([(f"iteration {k}", d16["freqs_hz"], v, "-") for k, v in _iterations(d16)],
                   xlabel="frequency [Hz]", ylabel="sigma_max(eps)", logx=True, logy=True,
                   markers=[(d16["equiripple_freqs_hz"], d16["equiripple_sigma"],
                             "equi-ripple points")]))


def _summary_table(idr: Mapping[str, Any]) -> Table:
    return Table("Identification figures", ("quantity", "value"), (
        ("model order (thesis: 9)", idr["order"]),
        ("real parameters n_par", idr["n_par"]),
        ("Lawson iterations (best at)", f"{idr['lawson_iterations']} ({idr['best_iteration']})"),
        ("H-infinity fit error (at)", f"{idr['hinf_fit_error']:.4g} ({idr['hinf_fit_freq_hz']:.1f} Hz)"),
        ("condition number of the regression", f"{idr['condition_number']:.3g}"),
        ("stabilized by K_exp", idr["stable_under_K_exp"]),
    ))


def identification_section(r: Mapping[str, Any]) -> Section:
    """Factors, Lawson's iteration, the identified plant and the order scan (Fig. 4.13-4.17).

    Parameters
    ----------
    r : Mapping
        Results with ``identification``, ``frf`` and ``figures.fig4_13`` .. ``fig4_17``,
        ``order_selection``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("Control-relevant identification (Ch. 4, Fig. 4.13-4.17)")
    idr, figs, frf = r["identification"], r["figures"], r["frf"]
    s.figure("Fig. 4.13", "Control-relevant coprime factors [N_z; N_y; D] of the data (eq. 4.8, "
             "from the closed-loop FRF, shaped coordinates) and of the identified order-"
             f"{idr['order']} model.", _factors_fig(figs["fig4_13"]))
    _convergence_figs(s, figs, idr)
    pm = figs["fig4_17"]
    f = pm["freqs_hz"]
    s.figure("Fig. 4.17", "Measured FRF (1 Hz lines), identified plant (fine grid)"
             + (" and the twin's truth." if "Gy_true" in frf else " (recorded data: no truth)."),
             bode([Curve("Gy FRF (1 Hz lines)", f, frf["Gy"], "C0-"),
                   Curve("Gz FRF (1 Hz lines)", f, frf["Gz"], "C2-"),
                   *model_curves(pm, "_model", "identified", f),
                   *([Curve("Gy truth (1 Hz lines)", f, frf["Gy_true"], "C7:")] if "Gy_true" in frf else [])],
                  ylabel="magnitude [dB re 1 m/A]"))
    osel = figs["order_selection"]
    s.figure("Order selection", f"H-infinity fit error against model order (20 Lawson "
             f"iterations each): {idr['order_selection']['reason']}. Order used: {idr['order']} "
             f"(configuration: {r['config']['identification']['order']}).",
             lines([("fit error", osel["orders"], osel["hinf_fit_error"], "o-")], xlabel="order",
                   ylabel="H-infinity fit error", logy=True))
    s.table(_summary_table(idr))
    return s
