"""Summary table (CSV, Parquet) and report page of a sweep (``inferctl sweep``).

The page has the table (it scrolls sideways inside the page when it is wider) and, for every
swept key, one figure of the nominal and robust figures of merit against it: ``ratio_truth``,
``J9/best``, the identified order, ``J_WC(P9, K9_RP)``, the worst-case ratio and the coverage
of the truth.  The swept values are categories (seeds, names, a few levels): each gets one
evenly spaced tick labelled with its value, never a numeric seed axis; the value axes carry no
offset (no ``+1.931e1`` above the axis).  :func:`robust_row` adds the robust columns to a
variant's row (read from its ``results.json``).
"""

from __future__ import annotations

import base64
import csv
import html
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq
from matplotlib.figure import Figure

from inferctl._io import atomic_write_bytes, atomic_write_text
from inferctl._paths import as_number as _num
from inferctl._paths import get_path as _get
from inferctl.design.names import ControllerName as Ctrl
from inferctl.pipeline.sweep_spec import SweepSpec

__all__: list[str] = []

_ROBUST = ("recommended", "jwc_p9_K9_RP", "ratio_wc", "ratio_wc_np", "guarantee_holds",
           "coverage_u", "coverage_z", "n_invariant_violations")
_METRICS = ("ratio_truth", "ratio_model", "j9_over_best", *_ROBUST, "order", "hinf_fit_error",
            "gm_db", "pm_deg", "max_s_db", "kexp_gain_factor", "kexp_corners_adapted",
            "measured_delay_samples", "warnings", "elapsed_s")



def robust_row(results: Mapping[str, Any]) -> dict[str, Any]:
    """Return the robust columns of a variant from its ``results.json``.

    Parameters
    ----------
    results : Mapping
        The parsed ``results.json``.

    Returns
    -------
    dict
        ``recommended`` (the controller to deploy), ``jwc_p9_K9_RP``, ``ratio_wc`` (J_WC(P9)
        K4_RP/K9_RP, thesis 4.55), ``ratio_wc_np`` (K9_NP/K9_RP, thesis 6.48),
        ``guarantee_holds``, ``coverage_u``/``coverage_z`` (fraction of lines where the truth
        lies in the model set, consistent gamma) and ``n_invariant_violations``; NaN/None where
        the run did not get that far.
    """
    cov = _get(results, "validation", "coverage_truth") or {}
    inv = results.get("invariants")
    holds = _get(results, "robust", "guarantee_holds")
    return {
        "recommended": _get(results, "summary", "recommended", "name"),
        "jwc_p9_K9_RP": _num(_get(results, "robust", "J", Ctrl.K9_RP, "J_wc", "P9")),
        "ratio_wc": _num(_get(results, "robust", "ratio_wc")),
        "ratio_wc_np": _num(_get(results, "robust", "ratio_wc_np")),
        "guarantee_holds": holds if isinstance(holds, bool) else None,
        "coverage_u": _num(cov.get("gamma_u_consistent")),
        "coverage_z": _num(cov.get("gamma_z_consistent")),
        "n_invariant_violations": _num(len(inv)) if isinstance(inv, list) else math.nan,
    }
_DROP = {"overrides", "traceback"}


def table_columns(spec: SweepSpec, rows: Sequence[dict[str, Any]]) -> list[str]:
    """Columns of the summary: swept keys, name, status, error, the metrics, any others.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    rows : sequence of dict
        The rows.

    Returns
    -------
    list of str
        Column names.
    """
    cols = [*spec.swept_keys, "name", "status", "error", *_METRICS]
    extra = sorted({k for r in rows for k in r} - set(cols) - _DROP)
    return cols + extra


def _cell(v: Any) -> Any:
    if v is None:
        return None
    if isinstance(v, (bool, int, float, str)):
        return v
    return str(v)


def _arrow(cols: list[str], rows: Sequence[dict[str, Any]]) -> pa.Table:
    arrays = {}
    for c in cols:
        vals = [_cell(r.get(c)) for r in rows]
        kinds = {type(v) for v in vals if v is not None}
        if kinds <= {int, float} and kinds:
            arrays[c] = pa.array([None if v is None else float(v) for v in vals], pa.float64())
        elif kinds == {bool}:
            arrays[c] = pa.array(vals, pa.bool_())
        else:
            arrays[c] = pa.array([None if v is None else str(v) for v in vals], pa.string())
    return pa.table(arrays)


def _label(v: Any) -> str:
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def sweep_figure(key: str, rows: Sequence[dict[str, Any]]) -> Figure | None:
    """Draw the figures of merit against one swept key, its values as categories (one tick each).

    Parameters
    ----------
    key : str
        A swept key (``seed``, ``twin.params.delay_samples``) or ``name``.
    rows : sequence of dict
        The summary rows.

    Returns
    -------
    matplotlib.figure.Figure or None
        Six panels; ``None`` when no row has a value of ``key``.
    """
    rows = [r for r in rows if r.get(key) is not None]
    if not rows:
        return None
    values = sorted({_label(r[key]) for r in rows},
                    key=lambda s: (0, float(s), s) if _is_number(s) else (1, 0.0, s))
    pos = {v: i for i, v in enumerate(values)}
    xs = [pos[_label(r[key])] for r in rows]
    fig = Figure(figsize=(13, 5.6))
    axs = fig.subplots(2, 3).ravel()
    panels = (("ratio_truth", "J9(K4_NP)/J9(K9_NP), truth", 3.0),
              ("j9_over_best", "J9 / best", 1.15),
              ("order", "identified order", None),
              ("jwc_p9_K9_RP", "J_WC(P9, K9_RP)", None),
              ("ratio_wc", "J_WC(P9) K4_RP/K9_RP (thesis 4.55)", 4.55),
              ("coverage_z", "coverage of the truth, z (consistent)", None))
    for ax, (col, label, limit) in zip(axs, panels, strict=True):
        ys = [r.get(col) for r in rows]
        ok = [(x, y) for x, y, r in zip(xs, ys, rows, strict=True)
              if r.get("status") == "ok" and isinstance(y, (int, float)) and math.isfinite(y)]
        ax.plot([p[0] for p in ok], [p[1] for p in ok], "o", color="C0")
        for x, r in zip(xs, rows, strict=True):
            if r.get("status") != "ok":
                ax.axvline(x, color="C3", lw=0.8, ls=":")
        if limit is not None:
            ax.axhline(limit, color="0.5", lw=0.8, ls="--")
        ax.set_xticks(range(len(values)))
        tilt = len(values) > 4
        ax.set_xticklabels(values, rotation=30 if tilt else 0, ha="right" if tilt else "center",
                           fontsize=8)
        ax.set_xlim(-0.5, len(values) - 0.5)
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
        ax.set_xlabel(key.rsplit(".", 1)[-1])
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _figure(key: str, rows: Sequence[dict[str, Any]]) -> str | None:
    fig = sweep_figure(key, rows)
    if fig is None:
        return None
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.4g}"
    return "" if v is None else str(v)


def _html(spec: SweepSpec, cols: list[str], rows: Sequence[dict[str, Any]]) -> str:
    n_ok = sum(r.get("status") == "ok" for r in rows)
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_fmt(r.get(c)))}</td>" for c in cols) + "</tr>"
        for r in rows)
    figs = []
    for key in (*spec.swept_keys, "name"):
        if key == "name" and len(spec.swept_keys) == 1:
            continue  # one swept key: its values already name the variants
        png = _figure(key, rows)
        if png is not None:
            figs.append(f"<h2>against {html.escape(key)}</h2>"
                        f'<img alt="sweep over {html.escape(key)}" src="data:image/png;base64,{png}">')
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>sweep "
            f"{html.escape(spec.name)}</title><style>body{{font-family:sans-serif;margin:2em}}"
            "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;"
            "padding:2px 6px;white-space:nowrap}.wide{overflow-x:auto;max-width:100%}"
            "img{max-width:100%}</style></head><body>"
            f"<h1>Sweep {html.escape(spec.name)}</h1><p>{n_ok} of {len(rows)} variants ran to "
            "the end; dashed lines: ratio_truth 3, J9/best 1.15, J_WC ratio 4.55 (thesis); "
            "dotted red: failed variants. Robust columns: the recommended controller, "
            "J_WC(P9, K9_RP), J_WC ratios K4_RP/K9_RP and K9_NP/K9_RP, the guarantee J(truth) "
            "<= J_WC, the coverage of the truth by the model set and the number of invariant "
            "violations of the self-check."
            f"</p><div class='wide'><table><tr>{head}</tr>{body}</table></div>{''.join(figs)}"
            "</body></html>")


def write_summary(spec: SweepSpec, rows: Sequence[dict[str, Any]],
                  out_dir: Path) -> tuple[Path, Path, Path]:
    """Write ``summary.csv``, ``summary.parquet`` and ``sweep.html``.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    rows : sequence of dict
        One row per variant (:func:`~inferctl.pipeline.sweep.summary_row` plus name, status,
        error and the swept values).
    out_dir : Path
        Output folder.

    Returns
    -------
    tuple of Path
        The CSV, Parquet and HTML paths.
    """
    cols = table_columns(spec, rows)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(cols)
    for r in rows:
        w.writerow([_fmt(r.get(c)) if isinstance(r.get(c), float) else _cell(r.get(c))
                    for c in cols])
    csv_p = atomic_write_text(out_dir / "summary.csv", buf.getvalue())
    sink = pa.BufferOutputStream()
    pq.write_table(_arrow(cols, rows), sink)
    pq_p = atomic_write_bytes(out_dir / "summary.parquet", sink.getvalue().to_pybytes())
    html_p = atomic_write_text(out_dir / "sweep.html", _html(spec, cols, rows))
    return csv_p, pq_p, html_p
