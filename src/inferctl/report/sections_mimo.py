"""Report sections of the MIMO run (issue 20): plant, experiments, identification, designs, robust.

Each renders from the ``results.json`` sections its stage wrote (``mimo_plant``,
``mimo_experiment``, ...) and nothing else; rows graded on the truth show ``-`` on recorded data.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from inferctl.report.common import fmt
from inferctl.report.document import Section, Table

__all__: list[str] = []

_NO_TRUTH = "recorded data: no truth to grade on"


def _pairs_table(caption: str, d: Mapping[str, Any] | None) -> Table | None:
    """Per-pair median ``|e| / std`` as a table (rows: outputs, columns: inputs)."""
    if not d:
        return None
    rows = tuple((o, *(fmt(v, "{:.3g}") for v in row)) for o, row in zip(d["outputs"], d["median"],
                                                                           strict=True))
    return Table(caption, ("output \\ input", *d["inputs"]), rows,
                 note=f"median over pairs {fmt(d['overall_median'], '{:.3g}')}")


def mimo_plant_section(r: Mapping[str, Any]) -> Section:
    """Render the channels and ``K_exp`` per loop.

    Parameters
    ----------
    r : Mapping
        Results with ``mimo_plant``.

    Returns
    -------
    Section
        The section.
    """
    p = r["mimo_plant"]
    s = Section("MIMO plant and K_exp per loop (issue 20)")
    s.text(f"Plant: {p['kind']}; channels {p['channels']!r}: inputs {', '.join(p['inputs'])}; "
           f"measured {', '.join(p['outputs'])}; performance {', '.join(p['performance'])}.")
    kx = p["kexp"]
    pairs = "; ".join(f"{a} <- {b}" for a, b in kx["pairs"])
    rho = kx["truth_spectral_radius"]
    s.text(f"K_exp (eq. 4.19) tuned on the FEM model for a {fmt(kx['crossover_hz_fem'], '{:.3g}')} "
           f"Hz crossover, once per collocated loop: {pairs} ({kx['n_states']} states). "
           + (f"Closed-loop spectral radius on the twin: {rho:.6f} (stable)." if rho is not None
              else "Records: " + ", ".join(f"{k} (residual {fmt(v, '{:.3g}')} A)"
                                           for k, v in p["record_checks"].items()) + "."))
    return s


def mimo_experiment_section(r: Mapping[str, Any]) -> Section:
    """Render the MIMO experiments and the FRF's accuracy per pair.

    Parameters
    ----------
    r : Mapping
        Results with ``mimo_experiment``.

    Returns
    -------
    Section
        The section.
    """
    e = r["mimo_experiment"]
    s = Section("MIMO closed-loop experiments (Sec. 2.2 for vectors)")
    s.text(f"{e['n_experiments']} experiments, orthogonal design {e['matrix']!r}, {e['n_lines']} "
           f"lines {fmt(e['f_min_hz'])}-{fmt(e['f_max_hz'])} Hz, {e['n_periods_used']} periods "
           f"averaged after {e['n_transient']} dropped; max crest factor "
           f"{fmt(e['crest_factor_max'])}. Noise samples per line nu = {e['noise_dof']}: the "
           f"median |e|/std at the noise level is {fmt(e['median_at_noise_level'])}.")
    t = _pairs_table("Closed-loop FRF minus the twin's exact closed loop, median |e|/std per pair",
                     e["truth"])
    if t is None:
        s.text(_NO_TRUTH)
    else:
        s.table(t)
    return s


def mimo_identification_section(r: Mapping[str, Any]) -> Section:
    """Render the order scan and the fit's per-pair diagnostics.

    Parameters
    ----------
    r : Mapping
        Results with ``mimo_identification``.

    Returns
    -------
    Section
        The section.
    """
    d = r["mimo_identification"]
    s = Section("MIMO control-relevant identification (Ch. 4 for vectors)")
    s.table(Table("Order scan (criterion: grid max of sigma_max of the weighted error, in std "
                  "units)", ("order", "criterion", "stable under K_exp", "stop"),
                  tuple((o["order"], fmt(o["criterion"], "{:.4g}"), o["stable_under_K_exp"],
                         o["stop_reason"]) for o in d["orders"]),
                  note=f"chosen: {d['chosen_order']} ({d['reason']})"))
    s.text(f"Chosen fit: order {d['chosen_order']} (column degree {d['nu']}, {d['n_par']} "
           f"parameters), {d['n_iter']} Lawson iterations, stop {d['stop_reason']!r}; PBH margin "
           f"{fmt(d['observability_margin'], '{:.2g}')} (near cancellations when tiny).")
    for cap, key in (("Data minus model closed loop, median |e|/std", "data_model"),
                     ("Model minus truth closed loop, in the data's std", "model_truth")):
        t = _pairs_table(cap, d[key])
        if t is not None:
            s.table(t)
    return s


def mimo_nominal_section(r: Mapping[str, Any]) -> Section:
    """Render the nominal designs' criteria on the model and the truth.

    Parameters
    ----------
    r : Mapping
        Results with ``mimo_nominal``.

    Returns
    -------
    Section
        The section.
    """
    d = r["mimo_nominal"]
    s = Section("MIMO weights and nominal designs K4_NP, K9_NP (Ch. 5 for vectors)")
    jt = d["J_truth"] or {}
    rows = tuple((k, fmt(d["J_model"][k], "{:.4g}"), fmt(jt.get(k), "{:.4g}"))
                 for k in ("J4_K4", "J9_K4", "J9_K9"))
    s.table(Table("J on the identified model (state space) and the twin's exact FRF",
                  ("criterion", "model", "truth"), rows,
                  note=f"loop gains {', '.join(fmt(g) for g in d['weights']['loop_gains'])}; "
                       f"null directions {d['weights']['null_directions']}"))
    return s


def mimo_validation_section(r: Mapping[str, Any]) -> Section:
    """Render the validated set: radii, gammas, overbounds and truth coverage.

    Parameters
    ----------
    r : Mapping
        Results with ``mimo_validation``.

    Returns
    -------
    Section
        The section.
    """
    v = r["mimo_validation"]
    s = Section("MIMO model validation with full blocks (Ch. 6 for matrices)")
    rows = []
    for b in ("delta_z", "delta_u"):
        e = v[b]
        rows.append((b, fmt(e["radius"]), fmt(e["gamma_upper_median"]), fmt(e["gap_max"]),
                     e["overbound_order"], fmt(e["overbound_ratio_median"]),
                     fmt(e["truth_in_gamma"]), fmt(e["truth_in_overbound"]),
                     "-" if e["column_scale"] is None else ", ".join(fmt(x) for x in e["column_scale"])))
    s.table(Table(f"Consistent sets on {v['n_lines']} lines (nu = {v['noise_dof']})",
                  ("block", "radius", "median gamma", "max gap", "W order", "median |W|/gamma",
                   "truth <= gamma", "truth <= |W|", "column scale"), tuple(rows)))
    return s


def mimo_robust_section(r: Mapping[str, Any]) -> Section:
    """Render ``J_WC`` of the robust and nominal controllers and the D-K runs.

    Parameters
    ----------
    r : Mapping
        Results with ``mimo_robust``.

    Returns
    -------
    Section
        The section.
    """
    d = r["mimo_robust"]
    s = Section("MIMO robust designs K9_RP, K4_RP (skewed-mu D-K, Ch. 7)")
    rows = tuple((n, fmt(w["lower"], "{:.4g}"), fmt(w["upper"], "{:.4g}"), fmt(w["peak_hz"]),
                  fmt(w["rs_peak"]), w["reason"] or "-") for n, w in d["J_wc"].items())
    s.table(Table("J_WC on the validation lines", ("controller", "lower", "upper", "peak [Hz]",
                                                    "mu of the uncertainty", "note"), rows))
    for n, k in d["dk"].items():
        s.text(f"{n}: D-K peaks {', '.join(fmt(x, '{:.4g}') for x in k['peaks'])} "
               f"({k['n_iter']} iterations, {k['stop_reason']}), order {k['controller_order']}.")
    for n, why in d.get("failures", {}).items():
        s.text(f"{n}: no robustly stable design on this set ({why}).")
    return s


def mimo_truth_section(r: Mapping[str, Any]) -> Section:
    """Render the guarantee ``J(truth) <= J_WC`` per controller.

    Parameters
    ----------
    r : Mapping
        Results with ``mimo_truth``.

    Returns
    -------
    Section
        The section.
    """
    d = r["mimo_truth"]
    s = Section("MIMO designs on the truth: the guarantee")
    rows = tuple((n, fmt(g["J_truth"], "{:.4g}"), fmt(g["J_wc"], "{:.4g}"),
                  "-" if g["holds"] is None else ("holds" if g["holds"] else "VIOLATED"),
                  g["truth_stable"]) for n, g in d["guarantee"].items())
    s.table(Table("J on the twin's exact FRF (analysis grid) against J_WC",
                  ("controller", "J(truth)", "J_WC", "guarantee", "truth loop stable"), rows,
                  note=f"truth inside both overbounds on "
                       f"{fmt(100 * d['truth_inside_overbounds'], '{:.1f}')} % of the lines"))
    return s


def _jwc(w: Mapping[str, Any] | None) -> str:
    """``[lower, upper]`` of a worst case, or why it is infinite."""
    if not w:
        return "-"
    if w["upper"] is None:
        return "inf (not robustly stable)"
    return f"[{fmt(w['lower'], '{:.4g}')}, {fmt(w['upper'], '{:.4g}')}]"


def mimo_summary_section(r: Mapping[str, Any]) -> Section:
    """Render the headline figures of a MIMO run (the report's first section).

    Parameters
    ----------
    r : Mapping
        Results of the MIMO stages that ran.

    Returns
    -------
    Section
        The section.
    """
    s = Section("Summary: the MIMO method on this plant (issue 20)")
    p = r.get("mimo_plant", {})
    chans = (f"{p.get('channels', '-')}: {', '.join(p.get('inputs', []))} / "
             f"{', '.join(p.get('outputs', []))} / {', '.join(p.get('performance', []))}")
    rows: list[tuple[Any, ...]] = [("channels", chans)]
    if "mimo_identification" in r:
        rows.append(("identified order", r["mimo_identification"]["chosen_order"]))
    nom = r.get("mimo_nominal")
    if nom:
        jt = nom["J_truth"] or {}
        for k, label in (("J4_K4", "J4(K4_NP)"), ("J9_K9", "J9(K9_NP)")):
            rows.append((f"{label} model / truth",
                         f"{fmt(nom['J_model'][k], '{:.4g}')} / {fmt(jt.get(k), '{:.4g}')}"))
    rob = r.get("mimo_robust")
    if rob:
        rows.extend((f"J_WC({n}) [lower, upper]", _jwc(rob["J_wc"].get(n)))
                    for n in ("K9_RP", "K4_RP", "K9_NP", "K4_NP")
                    if n in rob["J_wc"] or n in rob.get("failures", {}))
    tr = r.get("mimo_truth")
    if tr:
        held = [n for n, g in tr["guarantee"].items() if g["holds"] is True]
        broken = [n for n, g in tr["guarantee"].items() if g["holds"] is False]
        rows.append(("guarantee J(truth) <= J_WC",
                     f"holds for {', '.join(held) or 'none'}"
                     + (f"; VIOLATED for {', '.join(broken)}" if broken else "")))
        rows.append(("truth inside the overbounds",
                     f"{fmt(100 * tr['truth_inside_overbounds'], '{:.1f}')} % of the lines"))
    s.table(Table("Headline figures", ("quantity", "this run"), tuple(rows)))
    if p.get("kind") == "recorded":
        s.text(_NO_TRUTH + "; J on the truth, the guarantee and the coverage are left out.")
    return s
