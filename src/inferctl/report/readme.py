"""The README's "Latest results" table, rendered from a run's ``results.json`` (issue 18).

The README quotes numbers the code must reproduce, so its headline table is not written by
hand: :func:`results_table_markdown` renders it from a ``results`` mapping, and a test checks
that the README's block between ``<!-- results:begin -->`` and ``<!-- results:end -->`` is what
this function prints for the stored reference results (``tests/reference/default_run.json``,
a subset of a default run's ``results.json``: :func:`reference_subset`).  Regenerate both with
``python -m inferctl.report.readme OUT/results.json`` (writes the reference file and the README
block).  Thesis figures are from Grassens (2010), Tables 5.1 and 7.1 and Sec. 4.5.2.
"""

from __future__ import annotations

import json
import math
import re
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from inferctl._paths import get_path as _g
from inferctl.design.names import ControllerName as Ctrl

__all__ = ["reference_subset", "results_table_markdown", "spread_table_markdown", "update_readme"]

#: Thesis values (Table 5.1, Table 7.1, Sec. 5.1, Sec. 7.3).
THESIS_T71 = {Ctrl.K_EXP: ("123.01", "196.82", "125.50", "201.38"),
              Ctrl.K4_NP: ("3.12", "32.44", "5.37", "39.30"),
              Ctrl.K9_NP: ("-", "7.80", "-", "70.54"), Ctrl.K4_RP: ("4.09", "41.18", "4.10", "49.45"),
              Ctrl.K9_RP: ("-", "9.34", "-", "10.88")}
#: The controllers of the step-metrics rows.
STEP_ROWS = (Ctrl.K_EXP, Ctrl.K4_NP, Ctrl.K9_NP, Ctrl.K4_RP, Ctrl.K9_RP)
#: Top-level sections (and keys inside them) that the table reads: the stored reference subset.
USED = {"config": ("seed",), "twin": ("modes_hz",), "identification": ("order",),
        "weights": ("criterion", "tracking"), "nominal": ("ratio_model", "ratio_truth",
        "J9_truth_K9_NP_over_best", "steps_model", "steps_twin", "J9_thesis_criterion"),
        "validation": ("coverage_truth", "overbound_u", "overbound_z"),
        "robust": ("table_7_1", "ratio_wc", "ratio_wc_np", "guarantee", "guarantee_holds", "dk",
                   "steps_model", "steps_twin", "steps_set", "thesis_criterion"),
        "summary": ("recommended",)}


def _f(x: Any, fmt: str = "{:.3g}") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "inf" if isinstance(x, float) else "-"
    return fmt.format(x)


def _t71(r: Mapping[str, Any]) -> dict[str, list[Any]]:
    return {row[0]: list(row[1:]) for row in (_g(r, "robust", "table_7_1") or [])}


def _row_t71(r: Mapping[str, Any], name: str) -> str:
    vals = _t71(r).get(name)
    if vals:  # a missing J_WC beside a present J: not robustly stable on the set (J_WC = inf)
        vals = [math.inf if k >= 2 and v is None and vals[k - 2] is not None else v
                for k, v in enumerate(vals)]
    ours = " / ".join(_f(v) for v in vals) if vals else "-"
    thesis = " / ".join(THESIS_T71[name])
    return f"| Table 7.1, {name}: J(P4_CR) / J(P9_CR) / J_WC(P4) / J_WC(P9) | {thesis} | {ours} |"


def _step(r: Mapping[str, Any], name: str) -> str:
    sec = "nominal" if name in (Ctrl.K_EXP, Ctrl.K4_NP, Ctrl.K9_NP) else "robust"
    out = []
    for where in ("steps_model", "steps_twin"):
        z = _g(r, sec, where, name, "z")
        if not isinstance(z, Mapping) or z.get("final_m") is None:
            out.append("-")
            continue
        step = float(_g(r, "config", "step", "step_m") or 5e-5)
        out.append(f"{z['final_m'] / step:.3f} / {_f(z['overshoot_pct'], '{:.0f}')} % / "
                   f"{_f(z['settling_time_s'], '{:.2f}')} s")
    return f"| z step, {name}: final / overshoot / 2 % settling, model; twin | - | {out[0]}; {out[1]} |"


def _guarantee(r: Mapping[str, Any]) -> str:
    g = _g(r, "robust", "guarantee") or {}
    held = [n for n, v in g.items() if v.get("holds") is True]
    failed = [n for n, v in g.items() if v.get("holds") is False]
    na = [n for n, v in g.items() if v.get("holds") is None]
    parts = [f"holds for {len(held)}"]
    if failed:
        parts.append(f"fails for {', '.join(failed)}")
    if na:
        parts.append(f"n/a (not robustly stable on the set) for {', '.join(na)}")
    return f"| guarantee on the twin J(truth) <= J_WC(P9) | - | {'; '.join(parts)} |"


def _dk(r: Mapping[str, Any]) -> str:
    parts = []
    for name in (Ctrl.K4_RP, Ctrl.K9_RP):
        d = _g(r, "robust", "dk", name) or {}
        peaks = [p for p in (d.get("mu_peak_per_iteration") or []) if p is not None]
        parts.append(f"{name}: {len(d.get('mu_peak_per_iteration') or [])} iterations, peaks "
                     f"{', '.join(_f(p, '{:.4g}') for p in peaks)}, stop: {d.get('stop_reason', '-')}")
    return f"| D-K | - | {'; '.join(parts)} |"


def _overbounds(r: Mapping[str, Any]) -> str:
    parts = []
    for k in ("u", "z"):
        o = _g(r, "validation", f"overbound_{k}") or {}
        parts.append(f"W_{k}: order {o.get('order', '-')}, median {_f(o.get('tightness_median'))}, "
                     f"p90 {_f(o.get('tightness_p90'))}")
    return f"| overbounds \\|W\\|/gamma | 8, 15 (by hand) | {'; '.join(parts)} |"


def _rows(r: Mapping[str, Any]) -> list[str]:
    modes = _g(r, "twin", "modes_hz") or []
    crit = _g(r, "weights", "criterion") or "thesis"
    cov = _g(r, "validation", "coverage_truth") or {}
    j9t = _g(r, "nominal", "J9_thesis_criterion", "model", Ctrl.K9_NP)
    rows: list[Callable[[], str]] = [
        lambda: f"| seed; nine-block criterion | -; thesis | {_g(r, 'config', 'seed')}; {crit} |",
        lambda: (f"| twin modes [Hz] | 4-5, 10, 35, ~100, 185, ~330, 430 | "
                 f"{', '.join(f'{m:.4g}' for m in modes[:8])} |"),
        lambda: f"| identified order | 9 | {_g(r, 'identification', 'order')} |",
        lambda: (f"| J9(K4_NP)/J9(K9_NP), model / twin's exact FRF | 4.16 / - | "
                 f"{_f(_g(r, 'nominal', 'ratio_model'))} / {_f(_g(r, 'nominal', 'ratio_truth'))} |"),
        lambda: (f"| J9(truth, K9_NP) / best achievable on the truth | - | "
                 f"{_f(_g(r, 'nominal', 'J9_truth_K9_NP_over_best'), '{:.4g}')} |"),
        lambda: f"| J9(K9_NP) on the thesis's criterion (3.14), model | 7.80 | {_f(j9t, '{:.4g}')} |",
        *(lambda n=n: _row_t71(r, n) for n in THESIS_T71),
        lambda: (f"| J_WC(P9, K4_RP)/J_WC(P9, K9_RP); J_WC(P9, K9_NP)/J_WC(P9, K9_RP) | 4.55; 6.48 | "
                 f"{_f(_g(r, 'robust', 'ratio_wc'))}; {_f(_g(r, 'robust', 'ratio_wc_np'))} |"),
        lambda: _guarantee(r),
        lambda: (f"| truth inside the consistent gamma u / z; inside the overbounds u / z | - | "
                 f"{_f(cov.get('gamma_u_consistent'), '{:.1%}')} / "
                 f"{_f(cov.get('gamma_z_consistent'), '{:.1%}')}; "
                 f"{_f(cov.get('overbound_u'), '{:.1%}')} / {_f(cov.get('overbound_z'), '{:.1%}')} |"),
        lambda: _overbounds(r),
        lambda: _dk(r),
        *(lambda n=n: _step(r, n) for n in STEP_ROWS),
    ]
    return [f() for f in rows]


def results_table_markdown(results: Mapping[str, Any]) -> str:
    """Render the README's headline table from ``results`` (a ``results.json`` mapping).

    Parameters
    ----------
    results : Mapping
        The results (or :func:`reference_subset` of them).

    Returns
    -------
    str
        A markdown table: quantity, thesis, this run.
    """
    head = ["| quantity | thesis | this run |", "|---|---|---|"]
    return "\n".join(head + _rows(results))


def reference_subset(results: Mapping[str, Any]) -> dict[str, Any]:
    """Return the part of ``results`` the table reads (the stored reference of the README test).

    Parameters
    ----------
    results : Mapping
        A full ``results.json`` mapping.

    Returns
    -------
    dict
        ``{section: {key: value}}`` for the keys in :data:`USED`, plus ``config.step``.
    """
    out: dict[str, Any] = {}
    for sec, keys in USED.items():
        src = results.get(sec) or {}
        out[sec] = {k: src[k] for k in keys if k in src}
    out["config"]["step"] = _g(results, "config", "step") or {}
    return out


def _verdicts(r: Mapping[str, Any]) -> dict[str, Any]:
    g = _g(r, "robust", "guarantee") or {}
    t71 = _t71(r)
    return {
        "robustly stable": tuple(sorted(n for n, row in t71.items() if row[3] is not None)),
        "guarantee holds": bool(_g(r, "robust", "guarantee_holds")),
        "guarantee fails": tuple(sorted(n for n, v in g.items() if v.get("holds") is False)),
        "order": _g(r, "identification", "order"),
        "recommended": _g(r, "summary", "recommended", "name"),
    }


def _figures(r: Mapping[str, Any]) -> dict[str, float | None]:
    t71 = _t71(r)
    step = float(_g(r, "config", "step", "step_m") or 5e-5)

    def final(sec: str, name: str) -> float | None:
        v = _g(r, sec, "steps_twin", name, "z", "final_m")
        return None if v is None else float(v) / step

    return {
        "J_WC(P9, K9_RP)": (t71.get(Ctrl.K9_RP) or [None] * 4)[3],
        "J_WC(P9, K4_RP)/J_WC(P9, K9_RP)": _g(r, "robust", "ratio_wc"),
        "J_WC(P9, K9_NP)/J_WC(P9, K9_RP)": _g(r, "robust", "ratio_wc_np"),
        "J9(K4_NP)/J9(K9_NP), model": _g(r, "nominal", "ratio_model"),
        "J9(truth, K9_NP)/best": _g(r, "nominal", "J9_truth_K9_NP_over_best"),
        "W_u p90 \\|W\\|/gamma": _g(r, "validation", "overbound_u", "tightness_p90"),
        "W_z p90 \\|W\\|/gamma": _g(r, "validation", "overbound_z", "tightness_p90"),
        "z final/step on the twin, K9_NP": final("nominal", Ctrl.K9_NP),
        "z final/step on the twin, K9_RP": final("robust", Ctrl.K9_RP),
    }


def spread_table_markdown(runs: Mapping[str, Mapping[str, Any]]) -> str:
    """Render the spread of the headline figures and the verdicts over several runs.

    Parameters
    ----------
    runs : Mapping
        ``{label: results}`` (e.g. one default run per seed and per BLAS kernel).

    Returns
    -------
    str
        A markdown table: per figure the value of each run and max/min; per verdict whether it
        is the same in every run.
    """
    labels = list(runs)
    figs = {k: _figures(r) for k, r in runs.items()}
    lines = ["| figure | " + " | ".join(labels) + " | max/min |",
             "|---|" + "---|" * (len(labels) + 1)]
    for name in figs[labels[0]]:
        vals = [figs[k][name] for k in labels]
        finite = [float(v) for v in vals if v is not None and math.isfinite(float(v)) and float(v) > 0]
        spread = (f"{max(finite) / min(finite):.3f}" if len(finite) == len(vals) and finite
                  else "- (some runs inf/none)")
        lines.append(f"| {name} | " + " | ".join(_f(v, "{:.4g}") if v is not None else "inf"
                                               for v in vals) + f" | {spread} |")
    verd = {k: _verdicts(r) for k, r in runs.items()}
    for name in verd[labels[0]]:
        vals = [verd[k][name] for k in labels]
        same = all(v == vals[0] for v in vals)
        shown = [", ".join(v) if isinstance(v, tuple) else str(v) for v in vals]
        lines.append(f"| verdict: {name} | " + " | ".join(s or "none" for s in shown)
                     + f" | {'same in every run' if same else '**differs**'} |")
    return "\n".join(lines)


def update_readme(readme: Path, results: Mapping[str, Any], block: str = "results",
                  text: str | None = None) -> None:
    """Replace a generated README block (``<!-- NAME:begin -->`` .. ``<!-- NAME:end -->``).

    Parameters
    ----------
    readme : Path
        The README file.
    results : Mapping
        The results to render (the ``results`` block).
    block : str
        Block name: ``"results"`` or ``"spread"``.
    text : str, optional
        The block's content (default: the table of ``results``).
    """
    body = results_table_markdown(results) if text is None else text
    old = readme.read_text(encoding="utf-8")
    pat = rf"<!-- {block}:begin -->\n.*?<!-- {block}:end -->"
    new, n = re.subn(pat, lambda _m: f"<!-- {block}:begin -->\n{body}\n<!-- {block}:end -->", old,
                     flags=re.S)
    if n != 1:
        raise ValueError(f"{readme} needs exactly one <!-- {block}:begin/end --> block, found {n}")
    readme.write_text(new, encoding="utf-8")


def _main(argv: list[str]) -> int:
    """``python -m inferctl.report.readme RESULTS [LABEL=RESULTS ...]``: write both README blocks."""
    usage = ("usage: python -m inferctl.report.readme OUT/results.json [LABEL=results.json ...]\n"
             "writes the README's results block and tests/reference/default_run.json from the "
             "first run, and the spread block and tests/reference/spread.md from the labelled runs")
    if not argv or argv[0] in ("-h", "--help"):
        print(usage, file=sys.stderr)
        return 0 if argv else 2
    paths = [argv[0]] + [a.partition("=")[2] or a for a in argv[1:]]
    missing = [p for p in paths if not Path(p).is_file()]
    if missing:
        print(f"error: no such results file: {missing[0]}", file=sys.stderr)
        return 2
    root = Path(__file__).resolve().parents[3]
    results = json.loads(Path(argv[0]).read_text(encoding="utf-8"))
    sub = reference_subset(results)
    ref = root / "tests" / "reference"
    (ref / "default_run.json").write_text(json.dumps(sub, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    update_readme(root / "README.md", sub)
    if len(argv) > 1:
        runs = {}
        for item in argv[1:]:
            label, _, path = item.partition("=")
            runs[label] = json.loads(Path(path).read_text(encoding="utf-8"))
        table = spread_table_markdown(runs)
        (ref / "spread.md").write_text(table + "\n", encoding="utf-8")
        update_readme(root / "README.md", sub, "spread", table)
    return 0


if __name__ == "__main__":
    raise SystemExit(_main(sys.argv[1:]))
