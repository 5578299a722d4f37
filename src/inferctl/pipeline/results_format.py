"""The published shape of ``results.json``: version, units, named columns, no duplicates.

The stages return their sections (:func:`inferctl.pipeline.run._assemble_results`);
:func:`finalize_results` turns them into the documented format, checked by the JSON Schema
``inferctl/schema/results.schema.json``:

* ``schema_version`` (:data:`SCHEMA_VERSION`), bumped on any incompatible change;
* ``units``: a map from dotted key patterns (``*`` matches one key) to units, for every array
  whose name carries no unit (``frf.Gy`` in m/A, the controllers' responses in A/m, step traces
  in m, ...);
* ``notes``: what ``null`` means where it can occur (``settling_time_s``: not settled);
* the columns of Fig. 4.13 named (``N_z``, ``N_y``, ``D``) instead of a bare 2-D array;
* no duplicate sections (``fem_design.J`` repeated ``fem_design.J_model``).

Numbers are not changed, only moved or renamed.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["SCHEMA_VERSION"]

#: Version of the results format (major.minor).
SCHEMA_VERSION = "3.0"

#: Units of keys whose names carry none (``*`` matches one key).  Complex arrays are stored
#: as ``{"real": [...], "imag": [...]}``; magnitudes and standard deviations have the unit of
#: their response.
UNITS: dict[str, str] = {
    "frf.Gy": "m/A", "frf.Gz": "m/A", "frf.Gy_std": "m/A", "frf.Gz_std": "m/A",
    "frf.Gy_true": "m/A", "frf.Gz_true": "m/A",
    "figures.fig2_3.Gy": "m/A", "figures.fig2_3.Gz": "m/A",
    "figures.fig2_3.Gy_std": "m/A", "figures.fig2_3.Gz_std": "m/A",
    "figures.fig2_3b.*": "1 (relative)",
    "figures.fig2_4.shapes": "1 (mass-normalized shape, scaled to max 1)",
    "figures.fig2_5.*_fem": "m/A", "figures.fig2_5.fine.Gz": "m/A", "figures.fig2_5.fine.Gy": "m/A",
    "figures.fig4_6.*": "1 (loop gain / sensitivity)",
    "figures.fig4_9.*": "A/m", "figures.fig5_1.*": "A/m",
    "figures.fig4_10.*": "m/m (r_z to z or y)", "figures.fig5_2.*": "m/m (r_z to z or y)",
    "figures.fig4_11.*": "m", "figures.fig5_4_5_5.*": "m",
    "figures.fig4_13.*": "1 (control-relevant coprime factor, eq. 4.8)",
    "figures.fig4_14.*": "1", "figures.fig4_15.snapshots.values": "1 (Lawson weight)",
    "figures.fig4_16.*": "1 (weighted fit error, eq. 4.10)",
    "figures.fig4_16.snapshots.values": "1 (weighted fit error, eq. 4.10)",
    "figures.fig4_17.*": "m/A", "figures.fig4_17.fine.Gz": "m/A", "figures.fig4_17.fine.Gy": "m/A",
    "identification.sigma_final": "1", "identification.hinf_per_iteration": "1",
    "identification.criterion_per_iteration": "1",
    "kexp.gain": "A/m", "kexp.gain_from_fem_model": "A/m", "weights.w1.gain": "A/m",
    "*.J_model.*": "1", "*.J_truth.*": "1", "*.gamma4": "1", "*.gamma9": "1",
    "experiment.crest_factor": "1",
    "figures.fig6_6.*": "m/A (plant FRF, its radius and the model)",
    "figures.fig6_10.*": "1 (control-relevant coprime factor bands, eq. 4.8)",
    "figures.fig6_11.exact.*": "m/A (magnitude bounds; phases in deg)",
    "figures.fig6_11.appendix_b.*": "m/A (magnitude bounds; phases in deg)",
    "figures.fig6_11.data.*.Gz": "m/A", "figures.fig6_11.data.*.Gy": "m/A",
}

#: What ``null`` means where it can occur.
NOTES: dict[str, str] = {
    "settling_time_s": "null: the response had not settled within 2 % of the step around its target "
                       "by the end of the simulation (step.t_end_s); an unstable loop has null for "
                       "every step figure",
    "J4": "null: the nine-block controllers are not graded on the four-block criterion",
    "nonfinite": "any other null is a value that was not finite (JSON has no NaN/inf)",
}

#: Names of the columns of Fig. 4.13 (the factors' outputs, eq. 4.8).
_FIG4_13_COLUMNS = ("N_z", "N_y", "D")


def _name_columns(fig: dict[str, Any]) -> dict[str, Any]:
    """Split the ``(n_freq, n_col)`` arrays of Fig. 4.13 into named columns."""
    out = {"freqs_hz": fig.get("freqs_hz")}
    for part in ("data", "model"):
        arr = fig.get(part)
        if arr is None:
            continue
        real, imag = (arr["real"], arr["imag"]) if isinstance(arr, Mapping) else (arr, None)
        cols: dict[str, Any] = {}
        n_col = len(real[0]) if len(real) and isinstance(real[0], (list, tuple)) else 0
        if n_col == 0 and hasattr(real, "shape"):
            n_col = real.shape[1] if real.ndim == 2 else 0
        for j in range(n_col):
            name = _FIG4_13_COLUMNS[j] if j < len(_FIG4_13_COLUMNS) else f"col{j}"
            re_j = [row[j] for row in real]
            cols[name] = re_j if imag is None else {"real": re_j, "imag": [row[j] for row in imag]}
        out[part] = cols
    return out


def _to_plain(obj: Any) -> Any:
    """Numpy arrays to nested lists (complex to ``{"real", "imag"}``) so columns can be split."""
    if hasattr(obj, "tolist") and hasattr(obj, "dtype"):
        if obj.dtype.kind == "c":
            return {"real": obj.real.tolist(), "imag": obj.imag.tolist()}
        return obj.tolist()
    return obj


def finalize_results(results: dict[str, Any]) -> dict[str, Any]:
    """Put the assembled results into the published format (see the module docstring).

    Parameters
    ----------
    results : dict
        ``config``, the stages' sections, ``stages``, ``run``.

    Returns
    -------
    dict
        A new dict, ``schema_version`` and ``units`` first; numbers unchanged.
    """
    r = dict(results)
    figures = dict(r.get("figures", {}))
    if "fig4_13" in figures:
        f13 = {k: _to_plain(v) for k, v in figures["fig4_13"].items()}
        figures["fig4_13"] = _name_columns(f13)
    if figures:
        r["figures"] = figures
    fem = r.get("fem_design")
    if isinstance(fem, Mapping) and "J" in fem and "J_model" in fem:
        r["fem_design"] = {k: v for k, v in fem.items() if k != "J"}
    head = {"schema_version": SCHEMA_VERSION, "units": dict(UNITS), "notes": dict(NOTES)}
    return {**head, **{k: v for k, v in r.items() if k not in head}}
