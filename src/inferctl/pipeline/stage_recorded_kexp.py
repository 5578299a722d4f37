"""``K_exp`` on a plant without the twin: tuned on the pilot record, or given (issue 10).

A recorded run must use exactly the controller its experiments ran with (the dual-Youla
parametrization of Ch. 6 and the control-relevant criterion of Ch. 4 are built around it).  A
plan whose ``K_exp`` was tuned on the pilot FRF is tuned again from the pilot record, as on the
twin, and gives the same controller; a plan made with the user's ``K_exp`` brings it
(:func:`~inferctl.pipeline.plan_kexp.planned_kexp`) and it is used as it is.  Either way the
identification record is checked against the controller of the run
(:func:`loop_controller_residual`, the loop equation ``u = K [r_z; r_y - y] + r_u`` of thesis
Fig. 3.9), so a record made with another controller is an error, not a silently wrong model.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any, cast

import control
import numpy as np

from inferctl.design.kexp import ExperimentalController, design_kexp
from inferctl.design.kexp_safe import KexpLimits
from inferctl.errors import DataError
from inferctl.experiment.protocol import Plant, Record
from inferctl.experiment.records_check import ControllerMatrices, controller_output
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.kexp_steps import KexpStage, kexp_limits, kexp_params, kexp_stage
from inferctl.pipeline.progress import fraction_progress
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stage_kexp import kexp_results
from inferctl.plant.twin import DigitalTwin

__all__: list[str] = []


@dataclass(frozen=True, eq=False)
class GivenKexp:
    """``K_exp`` given by the user with the records (not tuned; fields as :class:`KexpStage`).

    Attributes
    ----------
    kexp : ExperimentalController
        The controller the experiments ran with.
    kexp_model : ExperimentalController
        ``K_exp`` tuned on the engineer's model (for comparison only).
    limits : KexpLimits
        The ``[kexp]`` margin minima (the margins of the given controller are checked
        against them as for a tuned one).
    pilot_plant : None
        No pilot: a given controller needs no first FRF.
    pilot_periods : int
        0.
    attempts, pilot_model_margins, delay_samples, tuning
        No pilot runs, no tuning.
    """

    kexp: ExperimentalController
    kexp_model: ExperimentalController
    limits: KexpLimits
    pilot_plant: None = None
    pilot_periods: int = 0
    attempts: tuple[()] = ()
    pilot_model_margins: None = None
    delay_samples: float = float("nan")
    tuning: None = None


def external_kexp_stage(base: Stage, kexp: ExperimentalController | None) -> Stage:
    """Return the ``kexp`` stage on a plant without the twin.

    Parameters
    ----------
    base : Stage
        The twin's ``kexp`` stage.
    kexp : ExperimentalController or None
        The user's ``K_exp`` (used as it is; the stage version carries its digest), or
        ``None``: tuned on the pilot record as on the twin.

    Returns
    -------
    Stage
        The stage; its results say where ``K_exp`` came from (``kexp.source``).
    """
    if kexp is None:
        return replace(base, compute=_kexp_compute, results=_kexp_results)

    def compute(inp: StageInputs) -> GivenKexp:
        k = inp.cfg.section("kexp")
        fem = inp.up["plant"].fem
        model = design_kexp(fem.sys[1, 0], params=kexp_params(inp.cfg),
                            crossover_hz=k["crossover_hz"], ts_s=kexp.ts_s)
        return GivenKexp(kexp, model, kexp_limits(inp.cfg))
    K = kexp.K_discrete
    dig = hashlib.sha256(b"".join(np.ascontiguousarray(np.asarray(m, dtype=float)).tobytes()
                                  for m in (K.A, K.B, K.C, K.D, kexp.k, kexp.ts_s))).hexdigest()
    return replace(base, version=f"{base.version}+given.{dig[:32]}", compute=compute,
                   results=_kexp_results, label="K_exp: given with the records")


def _kexp_compute(inp: StageInputs) -> KexpStage:
    p = inp.up["plant"]  # ExternalPlantStage
    names = getattr(p.plant, "names", None)
    if names is not None and "pilot" not in names:
        raise DataError(
            f"the records ({', '.join(names)}) have no pilot experiment to tune K_exp on: the plan "
            "was made with a K_exp given by the user; run on the plan folder "
            "(run_pipeline(cfg, out, plant=DIR), inferctl run --plant recorded --data DIR) or "
            "pass kexp=planned_kexp(DIR)")
    # kexp_stage only runs experiments and reads ts_s: any Plant will do
    return kexp_stage(inp.cfg, cast(DigitalTwin, p.plant), p.fem,
                      progress=fraction_progress(inp.progress))


def _kexp_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    res = kexp_results(cfg, out)
    given = isinstance(out["kexp"], GivenKexp)
    res["kexp"]["source"] = ("given with the records (the plan's K_exp, not re-tuned)" if given
                             else "tuned on the pilot record (as on the twin)")
    return res


def loop_controller_residual(record: Record, K: control.StateSpace, *, period: int,
                             n_transient: int) -> float:
    """Largest ``|u - r_u - K e|`` on the steady-state periods of a record, after the constant.

    The loop of thesis Fig. 3.9: ``u = u_c + r_u`` with ``u_c = K [r_z; e_y]``,
    ``e_y = r_y - y`` (as :func:`~inferctl.experiment.records_check.check_record`, whose
    tolerance it is compared with).

    Parameters
    ----------
    record : Record
        The record.
    K : control.StateSpace
        The discrete controller.
    period, n_transient : int
        Samples per period, transient periods left out.

    Returns
    -------
    float
        The residual (A).
    """
    km = ControllerMatrices(np.asarray(K.A, dtype=float), np.asarray(K.B, dtype=float),
                            np.asarray(K.C, dtype=float), np.asarray(K.D, dtype=float),
                            float(K.dt))
    uc = controller_output(km, record.r_z, record.r_y - record.y)
    res = (record.u - record.r_u - uc)[n_transient * period:]
    return float(np.max(np.abs(res - res.mean()))) if res.size else 0.0


def check_loop_controller(plant: Plant, K: control.StateSpace, *, n_transient: int) -> None:
    """Check that the identification records of ``plant`` were made with the run's ``K_exp``.

    Every record named ``identification`` (or ``identification_<m>``, one per realization) is
    held to the tolerance of its own check against the plan (quantization and logging
    precision, :class:`~inferctl.experiment.records_check.RecordTolerance`).  A plant without
    such checks (hardware runs the controller it is given) is not checked.

    Parameters
    ----------
    plant : Plant
        The plant (a :class:`~inferctl.experiment.RecordedPlant` with ``checks``).
    K : control.StateSpace
        The run's ``K_exp`` (discrete).
    n_transient : int
        Transient periods left out.

    Raises
    ------
    DataError
        Naming the file, if ``u - r_u`` is not ``K e`` within the tolerance.
    """
    checks = getattr(plant, "checks", None) or {}
    for name, chk in checks.items():
        if not (name == "identification" or name.startswith("identification_")):
            continue
        n_per = np.asarray(chk.periodicity.get("u", ())).size
        if chk.controller_tolerance_a is None or n_per == 0:
            continue
        rec = plant.record(name)  # type: ignore[attr-defined]
        res = loop_controller_residual(rec, K, period=rec.u.size // n_per, n_transient=n_transient)
        if not res <= chk.controller_tolerance_a:
            raise DataError(
                f"{chk.file}: the record was not made with the K_exp of this run (|u - r_u - "
                f"K_exp e| up to {res:.3g} A, tolerance {chk.controller_tolerance_a:.3g} A): the "
                "plan's K_exp was given by the user, not tuned on the pilot; run on the plan "
                "folder (run_pipeline(cfg, out, plant=DIR), inferctl run --plant recorded --data "
                "DIR) or pass kexp=planned_kexp(DIR)")
