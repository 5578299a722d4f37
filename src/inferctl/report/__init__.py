"""inferctl.report: the HTML report (rendered from ``results.json`` data only) and controller export."""

from inferctl.report.build import build_report, run_section, summary_section
from inferctl.report.document import FigureBlock, Section, Table, build_html
from inferctl.report.export import c_header, controller_dict, export_controllers
from inferctl.report.plots import Curve, bode, lines, step_plot

__all__ = [
    "Curve",
    "FigureBlock",
    "Section",
    "Table",
    "bode",
    "build_html",
    "build_report",
    "c_header",
    "controller_dict",
    "export_controllers",
    "lines",
    "run_section",
    "step_plot",
    "summary_section",
]
