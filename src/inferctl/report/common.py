"""Shared pieces of the report sections: the thesis's reference values, styles, formatting.

Every section renderer reads only the ``results`` dict that the stages wrote (numpy arrays
intact before JSON serialization); none recomputes a design, a fit or a closed loop.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from inferctl.design.names import ControllerName as Ctrl
from inferctl.report.figures import FineResponse
from inferctl.report.plots import Curve

__all__ = ["COLORS", "NAMES", "STYLES", "THESIS", "fmt", "model_curves", "step_height_m", "step_time_s"]

#: Thesis values for comparison (Fig. 2.3, Table 4.1, Table 5.1, Sec. 4.5.3).
THESIS: dict[str, Any] = {
    "modes_hz": "4-5, 10, 35, ~100, 185, ~330, 430",
    "margins": {"gain_margin_db": 11.0, "gain_margin_hz": 184.0, "phase_margin_deg": 22.9,
                "phase_margin_hz": 37.2, "modulus_margin_db": 8.64, "modulus_margin_hz": 38.0},
    "table51": {Ctrl.K_EXP: (123.01, 196.82), Ctrl.K4_NP: (3.12, 32.44), Ctrl.K9_NP: (None, 7.80)},
    "ratio_nominal": 4.16,
    "order": 9,
}

#: Colour and line style per controller.
COLORS = {Ctrl.K_EXP: "C0", Ctrl.K4_NP: "C1", Ctrl.K9_NP: "C2", Ctrl.K9_NP_DC: "C3"}
STYLES = {Ctrl.K_EXP: "C0-.", Ctrl.K4_NP: "C1--", Ctrl.K9_NP: "C2-", Ctrl.K9_NP_DC: "C3-"}
#: Controllers in the order of the tables.
NAMES: tuple[str, ...] = (Ctrl.K_EXP, Ctrl.K4_NP, Ctrl.K9_NP, Ctrl.K9_NP_DC)


def fmt(x: Any, spec: str = "{:.3g}") -> str:
    """Format a number for a table cell (``-`` for missing, ``inf`` for non-finite).

    Parameters
    ----------
    x : object
        Number, ``None`` or text.
    spec : str
        Format for numbers.

    Returns
    -------
    str
        The cell text.
    """
    if x is None:
        return "-"
    if isinstance(x, float) and not np.isfinite(x):
        return "inf"
    return spec.format(x) if isinstance(x, (int, float)) else str(x)


def model_curves(d: Mapping[str, Any], suffix: str, label: str, f_data: Any,
                 styles: tuple[str, str] = ("C1--", "C3--")) -> tuple[Curve, ...]:
    """Return the curves ``(Gy, Gz)`` of a model in a figure: on its fine grid if the stage gave one.

    The stages compute models on a fine log grid (the figure's ``fine`` entry, a
    :class:`~inferctl.report.figures.FineResponse`) so that a lightly damped peak between two
    data lines is drawn, not flattened; older results have only the data grid.

    Parameters
    ----------
    d : Mapping
        The figure's data.
    suffix : str
        ``"_fem"`` or ``"_model"``: the data-grid keys ``G<y|z><suffix>``.
    label : str
        Legend text after ``Gy``/``Gz``.
    f_data : array_like
        The data grid (Hz) of ``G<y|z><suffix>``.
    styles : tuple of str
        Styles of the ``Gy`` and ``Gz`` curves.

    Returns
    -------
    tuple of Curve
        ``(Gy curve, Gz curve)``.
    """
    if "fine" in d:
        fine = FineResponse.from_json(d["fine"])
        return (Curve(f"Gy {label} (fine grid)", fine.freqs_hz, fine.Gy, styles[0]),
                Curve(f"Gz {label} (fine grid)", fine.freqs_hz, fine.Gz, styles[1]))
    return tuple(Curve(f"G{o} {label}", f_data, d[f"G{o}{suffix}"], st)
                 for o, st in zip(("y", "z"), styles, strict=True))


def step_height_m(r: Mapping[str, Any]) -> float:
    """Step height (m) from the configuration stored in the results.

    Parameters
    ----------
    r : Mapping
        The results dict.

    Returns
    -------
    float
        ``config.step.step_m``.
    """
    return float(r["config"]["step"]["step_m"])


def step_time_s(r: Mapping[str, Any]) -> float:
    """Time of the step (s) from the configuration stored in the results.

    Parameters
    ----------
    r : Mapping
        The results dict.

    Returns
    -------
    float
        ``config.step.t_step_s``.
    """
    return float(r["config"]["step"]["t_step_s"])
