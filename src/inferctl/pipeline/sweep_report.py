"""Summary table (CSV, Parquet) and report page of a sweep (``inferctl sweep``).

The page has the table and, for every swept key with numeric values, one figure of
``ratio_truth``, ``J9/best``, the ``K_exp`` margins and the identified order against it.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq
from matplotlib.figure import Figure

from inferctl._io import atomic_write_bytes, atomic_write_text
from inferctl.pipeline.sweep_spec import SweepSpec

__all__ = ["table_columns", "write_summary"]

_METRICS = ("ratio_truth", "ratio_model", "j9_over_best", "order", "hinf_fit_error", "gm_db",
            "pm_deg", "max_s_db", "kexp_gain_factor", "kexp_corners_adapted",
            "measured_delay_samples", "warnings", "elapsed_s")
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


def _figure(key: str, rows: Sequence[dict[str, Any]]) -> str | None:
    rows = [r for r in rows
            if isinstance(r.get(key), (int, float)) and not isinstance(r.get(key), bool)]
    if not rows:
        return None
    xs = [r[key] for r in rows]
    fig = Figure(figsize=(13, 3.0))
    axs = fig.subplots(1, 4)
    panels = (("ratio_truth", "ratio_truth", 3.0), ("j9_over_best", "J9 / best", 1.15),
              ("pm_deg", "K_exp phase margin [deg]", None), ("order", "identified order", None))
    for ax, (col, label, limit) in zip(axs, panels, strict=True):
        ys = [r.get(col) for r in rows]
        ok = [(x, y, r.get("status") == "ok") for x, y, r in zip(xs, ys, rows, strict=True)
              if isinstance(y, (int, float)) and math.isfinite(y)]
        ax.plot([p[0] for p in ok if p[2]], [p[1] for p in ok if p[2]], "o", color="C0")
        bad = [r for x, r in zip(xs, rows, strict=True) if r.get("status") != "ok"]
        for x, r in zip(xs, rows, strict=True):
            if r in bad:
                ax.axvline(x, color="C3", lw=0.8, ls=":")
        if limit is not None:
            ax.axhline(limit, color="0.5", lw=0.8, ls="--")
        ax.set_xlabel(key.rsplit(".", 1)[-1])
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return base64.b64encode(buf.getvalue()).decode("ascii")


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
    for key in spec.swept_keys:
        png = _figure(key, rows)
        if png is not None:
            figs.append(f"<h2>against {html.escape(key)}</h2>"
                        f'<img alt="sweep over {html.escape(key)}" src="data:image/png;base64,{png}">')
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>sweep "
            f"{html.escape(spec.name)}</title><style>body{{font-family:sans-serif;margin:2em}}"
            "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;"
            "padding:2px 6px}</style></head><body>"
            f"<h1>Sweep {html.escape(spec.name)}</h1><p>{n_ok} of {len(rows)} variants ran to "
            "the end; dashed lines: ratio_truth 3, J9/best 1.15; dotted red: failed variants."
            f"</p><table><tr>{head}</tr>{body}</table>{''.join(figs)}</body></html>")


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
