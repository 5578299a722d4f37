"""The status of every exported controller, from the run's results (issue 18, item 3).

A controller file must say whether it is the one to deploy, a robust or a nominal design,
unstable on the twin (loudly: such a file must never be mistaken for a deployable one), a
reference that needs the twin's own model, and which reduced order exists.
:func:`controller_status` derives it from ``results`` (names of the files as written by the
stages' ``exports``: ``<K>_identified``, ``<K>_fem``, ``<K>_robust``, ``K9_best_twin``);
:func:`status_readme` renders ``controllers/README.md``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from inferctl._paths import get_path as _get

__all__ = ["EXPORT_SUFFIX", "controller_status", "export_stem", "status_readme"]

#: File-stem suffix of an exported controller per design kind (the one spelling: the stages'
#: ``exports`` write ``export_stem(name, kind)``, :func:`controller_status` reads it back).
EXPORT_SUFFIX: dict[str, str] = {"nominal": "_identified", "fem": "_fem", "robust": "_robust"}


def export_stem(name: str, kind: str) -> str:
    """File stem of an exported controller (``export_stem("K9_RP", "robust")`` is ``K9_RP_robust``).

    Parameters
    ----------
    name : str
        Controller name (:class:`~inferctl.design.names.ControllerName`).
    kind : str
        ``"nominal"`` (designed on the identified model, and ``K_exp``), ``"fem"`` or ``"robust"``.

    Returns
    -------
    str
        ``name`` followed by :data:`EXPORT_SUFFIX` of ``kind``.
    """
    return name + EXPORT_SUFFIX[kind]


def _origin(stem: str) -> tuple[str, str]:
    for kind, suffix in EXPORT_SUFFIX.items():
        if stem.endswith(suffix):
            return stem[: -len(suffix)], kind
    return stem, "reference"


def _num(x: Any) -> float | None:
    return float(x) if isinstance(x, (int, float)) and math.isfinite(x) else None


def controller_status(results: Mapping[str, Any], stems: Iterable[str]) -> dict[str, dict[str, Any]]:
    """Status of each exported controller file.

    Parameters
    ----------
    results : Mapping
        The run's results (``summary``, ``nominal``, ``fem_design``, ``robust``).
    stems : iterable of str
        File names without extension (``K9_RP_robust``, ...).

    Returns
    -------
    dict
        ``{stem: {"controller", "design", "status" (list of words), "recommended",
        "stable_on_twin" (bool or None), "J_wc_P9", "warning" (str or None), "reduced",
        "text" (one line)}}``.
    """
    recorded = "plant_source" in results
    rec_file = _get(results, "summary", "recommended", "export_file") or ""
    rec_stem = rec_file.removeprefix("controllers/").removesuffix(".json")
    red = _get(results, "robust", "reduction") or {}
    out: dict[str, dict[str, Any]] = {}
    for stem in stems:
        name, kind = _origin(stem)
        status: list[str] = []
        warning = None
        stable: bool | None = None
        if kind == "fem":
            stable = _get(results, "fem_design", "stable_on_twin", name)
        elif kind == "nominal":
            stable = _get(results, "nominal", "stable_on_twin", name)
        elif kind == "robust":
            stable = _get(results, "robust", "stable_on_twin", name)
        # J_WC is of the controllers of Table 7.1 (identified-model and robust designs): a FEM
        # design of the same name is another controller
        jwc = _get(results, "robust", "J", name, "J_wc") if kind in ("nominal", "robust") else None
        p9 = None if jwc is None else _num(jwc.get("P9"))
        robust_ok = jwc is not None and (p9 is not None or _num(jwc.get("P4")) is not None)
        if stem == rec_stem:
            status.append("RECOMMENDED")
        status.append({"nominal": "nominal (designed on the identified model)",
                       "fem": "nominal (designed on the engineer's FEM model)",
                       "robust": "robust (skewed-mu D-K on the validated model set)",
                       "reference": "reference only (designed on the twin's full linear model, "
                                    "which a real plant does not have)"}[kind])
        if jwc is None and kind in ("nominal", "robust") and "robust" in results:
            status.append("not graded on the validated model set (no J_WC)")
        if jwc is not None:
            status.append(f"robustly stable, guaranteed J_WC(P9) = {p9:.4g}" if p9 is not None else
                          "robustly stable on P4 only" if robust_ok else
                          "NOT robustly stable on the validated model set (J_WC = inf)")
        if stable is False:
            warning = (f"WARNING: {stem} is UNSTABLE ON THE TWIN (closed loop with the twin's exact "
                       "linear model). DO NOT DEPLOY.")
            status.append("UNSTABLE ON THE TWIN")
        elif stable is True:
            status.append("stable on the twin")
        elif recorded:
            status.append("recorded data: no twin to run it on")
        reduced = None
        if name in red:
            r = red[name]
            reduced = f"{name}_red_robust (order {r['order']} of {r['full_order']})"
            status.append(f"reduced order available: {reduced}")
        elif name.endswith("_red") and name[:-4] in red:
            r = red[name[:-4]]
            status.append(f"reduced order {r['order']} of {r['full_order']} ({name[:-4]}_robust)")
        out[stem] = {"controller": name, "design": kind, "status": status,
                     "recommended": stem == rec_stem, "stable_on_twin": stable, "J_wc_P9": p9,
                     "warning": warning, "reduced": reduced, "text": "; ".join(status)}
    return out


def status_readme(status: Mapping[str, Mapping[str, Any]], results: Mapping[str, Any]) -> str:
    """``controllers/README.md``: the recommended controller first, then every file's status.

    Parameters
    ----------
    status : Mapping
        :func:`controller_status` output.
    results : Mapping
        The run's results (the recommendation's reason, the run id).

    Returns
    -------
    str
        Markdown.
    """
    rec = _get(results, "summary", "recommended") or {}
    run_id = _get(results, "run", "run_id") or ""
    lines = [f"# Exported controllers (run {run_id})", ""]
    if rec:
        lines += [(f"**Deploy: `{rec.get('export_file', '')}`** ({rec.get('name')}). "
                   f"{rec.get('reason', '')}"), ""]
        if rec.get("caveat"):
            lines += [f"**Caveat: {rec['caveat']}.**", ""]
    else:
        lines += ["No recommendation: the run stopped before the robust stage.", ""]
    bad = [s for s, v in status.items() if v.get("warning")]
    for s in bad:  # one paragraph each
        lines += [f"**{status[s]['warning']}**", ""]
    lines += [("Each controller is in three files: `<name>.json`, `<name>.h` (C header), "
               "`<name>.mat`; each states its status."), "",
              "| file | controller | status |", "|---|---|---|"]
    order = sorted(status, key=lambda s: (not status[s]["recommended"], bool(status[s]["warning"]), s))
    for s in order:
        lines.append(f"| `{s}` | {status[s]['controller']} | {status[s]['text']} |")
    return "\n".join(lines) + "\n"
