"""The record of one step of the iteration of identification and control (issue 21).

:class:`IterationRecord` is read from a step's ``results.json`` (a normal run folder): the
criterion of the candidate controller on the identified model (eq. 3.14), its guaranteed worst
case on the step's validated set (Def. 7.1, certified upper bound), on the twin its value on the
truth and the best achievable (the nine-block design on the twin's own model), the guarantee,
the coverage of the sets, the size of the model set (median overbound weights, Sec. 6.3) and the
``z`` step metrics.  Every value is ``None`` where the run has no such value (no truth).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from inferctl.errors import DataError

__all__ = ["IterationRecord", "record_from_results"]


@dataclass(frozen=True)
class IterationRecord:
    """One step ``k`` of the iteration: experiments with ``K^{k-1}`` in the loop, design ``K^k``.

    Attributes
    ----------
    step : int
        ``k`` (0: today's run, ``K_exp`` of eq. 4.19 in the loop).
    folder : str
        The step's run folder (``OUT/step_k``).
    in_loop : str
        The controller in the loop of the step's experiments.
    candidate : str
        Name of the designed controller ``K^k`` (e.g. ``"K9_RP"``).
    J_model : float
        ``J9(P_CR, K^k)`` on the step's identified model (``inf``: not stabilized).
    J_wc : float
        Guaranteed ``J_WC(P9, K^k)`` on the step's validated set (certified upper bound;
        ``inf``: not robustly stable).
    J_truth : float or None
        ``J9(P0, K^k)`` on the twin's exact FRF.
    J_best : float or None
        The best achievable ``J9`` on the truth (twin only).
    ratio_best : float or None
        ``J_truth / J_best``.
    guarantee_holds : bool or None
        ``J_truth <= J_WC`` (twin only; ``None`` where it does not apply).
    coverage_consistent_u, coverage_consistent_z : float or None
        Fraction of the grid where the truth lies in the consistent set (``gamma_u``, ``gamma_z``
        consistent bounds, Sec. 6.2).
    coverage_overbound_u, coverage_overbound_z : float or None
        The same for the parametric overbounds (the set ``J_WC`` is computed on).
    overbound_median_u, overbound_median_z : float
        Median over frequency of the overbound weights' magnitude (the set's size).
    z_overshoot_pct, z_settling_time_s, z_final_ratio : float or None
        ``z`` step response of ``K^k`` on the twin (on the model without truth).
    total_s : float
        Wall time of the step's run (s).
    """

    step: int
    folder: str
    in_loop: str
    candidate: str
    J_model: float
    J_wc: float
    J_truth: float | None
    J_best: float | None
    ratio_best: float | None
    guarantee_holds: bool | None
    coverage_consistent_u: float | None
    coverage_consistent_z: float | None
    coverage_overbound_u: float | None
    coverage_overbound_z: float | None
    overbound_median_u: float
    overbound_median_z: float
    z_overshoot_pct: float | None
    z_settling_time_s: float | None
    z_final_ratio: float | None
    total_s: float

    def to_json(self) -> dict[str, Any]:
        """Return the record as a JSON-ready dict (``inf`` as ``None``).

        Returns
        -------
        dict
            Field name to value.
        """
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in asdict(self).items()}


def _num(x: Any) -> float | None:
    return None if x is None or isinstance(x, bool) else float(x)


def _inf(x: Any) -> float:
    return math.inf if x is None else float(x)  # strict JSON writes inf as null


def _get(d: Any, *path: str) -> Any:
    for p in path:
        if not isinstance(d, dict) or p not in d:
            return None
        d = d[p]
    return d


def record_from_results(folder: str | Path, step: int, candidate: str) -> IterationRecord:
    """Read the record of a step from its run folder's ``results.json``.

    Parameters
    ----------
    folder : str or Path
        The step's run folder.
    step : int
        The step number ``k``.
    candidate : str
        The controller name in ``results["robust"]["J"]`` (e.g. ``"K9_RP"``).

    Returns
    -------
    IterationRecord
        The step's record.

    Raises
    ------
    DataError
        If the folder has no complete run (no ``robust`` section, or no such controller).
    """
    path = Path(folder) / "results.json"
    if not path.is_file():
        raise DataError(f"{path} does not exist: the step's run did not finish")
    r = json.loads(path.read_text(encoding="utf-8"))
    J = _get(r, "robust", "J", candidate)
    if J is None:
        raise DataError(f"{path}: no robust design {candidate!r} (a run up to the robust stage "
                        "is needed; controllers: "
                        f"{sorted(_get(r, 'robust', 'J') or {})})")
    kx = r.get("kexp") or {}
    in_loop = kx.get("loop_controller") or "K_exp (eq. 4.19)"
    J_truth = _num(_get(J, "J_truth", "J9"))
    best = _num(_get(r, "best_achievable", "J9_truth"))
    cov = _get(r, "validation", "coverage_truth") or {}
    fig = _get(r, "figures", "fig6_9") or {}
    step_run = (_get(r, "robust", "step_metrics", "twin", candidate)
                or _get(r, "robust", "step_metrics", "model", candidate) or {})
    g = _get(r, "robust", "guarantee", candidate)
    holds = None if not isinstance(g, dict) or not g.get("applies") else bool(g.get("holds"))
    return IterationRecord(
        step=int(step), folder=str(folder), in_loop=str(in_loop), candidate=candidate,
        J_model=_inf(_get(J, "J_model", "J9")), J_wc=_inf(_get(J, "J_wc", "P9")),
        J_truth=J_truth, J_best=best,
        ratio_best=None if J_truth is None or not best else J_truth / best,
        guarantee_holds=holds,
        coverage_consistent_u=_num(cov.get("gamma_u_consistent")),
        coverage_consistent_z=_num(cov.get("gamma_z_consistent")),
        coverage_overbound_u=_num(cov.get("overbound_u")),
        coverage_overbound_z=_num(cov.get("overbound_z")),
        overbound_median_u=float(np.median(np.abs(np.asarray(fig.get("overbound_u", [np.nan]),
                                                             dtype=float)))),
        overbound_median_z=float(np.median(np.abs(np.asarray(fig.get("overbound_z", [np.nan]),
                                                             dtype=float)))),
        z_overshoot_pct=_num(step_run.get("overshoot_pct")),
        z_settling_time_s=_num(step_run.get("settling_time_s")),
        z_final_ratio=_num(step_run.get("final_ratio")),
        total_s=float(_get(r, "run", "total_s") or math.nan),
    )
