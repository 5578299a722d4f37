"""The experiment plan of a real setup: its manifest, and loading the records it asks for.

``inferctl plan`` (:func:`inferctl.pipeline.stage_plan.plan_experiments`) writes a folder::

    manifest.json                 what runs where (this module reads it)
    signals/<experiment>.csv      r_u per sample (t_s, r_u), one file per experiment
    signals/<experiment>.npz      the same with ts_s, period_samples, n_periods, n_transient
    controllers/<K>.json|.h|.mat  the controller that must be in the loop
    records/                      where the target's records go back, one file per experiment

The manifest names, per experiment, the excitation file, the number of periods, the transient
periods, the controller and the record file (``records/<experiment>.npz`` or ``.csv`` with the
columns of :func:`~inferctl.experiment.protocol.load_record`).  :func:`load_recorded` loads the
records, checks each against the plan (:func:`~inferctl.experiment.records_check.check_record`)
and returns a :class:`~inferctl.experiment.protocol.RecordedPlant` for
``run_pipeline(cfg, out, plant=...)``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from inferctl.errors import DataError
from inferctl.experiment.protocol import RecordedPlant, SignalRecord, load_record
from inferctl.experiment.records_check import (
    ControllerMatrices,
    ExpectedRecord,
    RecordCheck,
    RecordTolerance,
    check_record,
)

__all__ = ["MANIFEST_FORMAT", "MANIFEST_NAME", "PlannedExperiment", "load_controller",
           "load_manifest", "load_recorded", "record_path"]

MANIFEST_NAME = "manifest.json"
MANIFEST_FORMAT = "inferctl-plan/1"


@dataclass(frozen=True, eq=False)
class PlannedExperiment:
    """One experiment of a plan.

    Attributes
    ----------
    name : str
        ``pilot``, ``identification``, ``new_noise``, ``new_phases`` or ``offset_grid``.
    r_u_period : ndarray
        One period of the excitation ``r_u`` (A).
    n_periods, n_transient : int
        Periods to apply, and leading periods that are transient (not used).
    controller : str
        Name of the controller in the loop (a file ``controllers/<name>.json``).
    record : str
        Record file, relative to the plan folder.
    """

    name: str
    r_u_period: np.ndarray
    n_periods: int
    n_transient: int
    controller: str
    record: str


def _read_json(path: Path, what: str) -> dict[str, Any]:
    if not path.is_file():
        raise DataError(f"{what} {path} does not exist; run 'inferctl plan --out {path.parent}' "
                        "first")
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise DataError(f"{what} {path} is not valid JSON ({exc})") from exc
    if not isinstance(data, dict):
        raise DataError(f"{what} {path} must hold a JSON object")
    return data


def load_controller(path: str | os.PathLike[str]) -> ControllerMatrices:
    """Read an exported controller file (``.json`` of :func:`inferctl.report.export.controller_dict`).

    Parameters
    ----------
    path : str or PathLike
        The file.

    Returns
    -------
    ControllerMatrices
        Its state space and sampling time.

    Raises
    ------
    DataError
        For a missing file or missing fields.
    """
    p = Path(path)
    d = _read_json(p, "controller file")
    missing = [k for k in ("A", "B", "C", "D", "ts_s", "n_states", "inputs") if k not in d]
    if missing:
        raise DataError(f"controller file {p} lacks {missing}")
    n, m = int(d["n_states"]), len(d["inputs"])
    return ControllerMatrices(np.asarray(d["A"], dtype=float).reshape(n, n),
                              np.asarray(d["B"], dtype=float).reshape(n, m),
                              np.asarray(d["C"], dtype=float).reshape(1, n),
                              np.asarray(d["D"], dtype=float).reshape(1, m), float(d["ts_s"]))


def load_manifest(plan_dir: str | os.PathLike[str]) -> tuple[dict[str, Any], dict[str, PlannedExperiment]]:
    """Read ``manifest.json`` and the excitation of each experiment.

    Parameters
    ----------
    plan_dir : str or PathLike
        The plan folder.

    Returns
    -------
    tuple
        ``(manifest dict, {name: PlannedExperiment})``.

    Raises
    ------
    DataError
        For a missing or malformed manifest or signal file.
    """
    root = Path(plan_dir)
    man = _read_json(root / MANIFEST_NAME, "plan manifest")
    if man.get("format") != MANIFEST_FORMAT:
        raise DataError(f"{root / MANIFEST_NAME}: format {man.get('format')!r}, expected "
                        f"{MANIFEST_FORMAT!r}")
    out = {}
    for name, e in man["experiments"].items():
        sig = root / e["signal_npz"]
        if not sig.is_file():
            raise DataError(f"signal file {sig} of experiment {name!r} (named in the manifest) "
                            "does not exist")
        with np.load(sig, allow_pickle=False) as data:
            r_u = np.asarray(data["r_u"], dtype=float)
        per = int(e["period_samples"])
        out[name] = PlannedExperiment(name, r_u[:per].copy(), int(e["n_periods"]),
                                      int(e["n_transient_periods"]), str(e["controller"]),
                                      str(e["record"]))
    return man, out


def record_path(plan_dir: str | os.PathLike[str], exp: PlannedExperiment) -> Path:
    """Return the record file of an experiment: the manifest's name, or its ``.csv`` twin.

    Parameters
    ----------
    plan_dir : str or PathLike
        The plan folder.
    exp : PlannedExperiment
        The experiment.

    Returns
    -------
    Path
        The existing file.

    Raises
    ------
    DataError
        If neither the ``.npz`` nor the ``.csv`` record exists.
    """
    p = Path(plan_dir) / exp.record
    for cand in (p, p.with_suffix(".csv")):
        if cand.is_file():
            return cand
    raise DataError(f"missing experiment {exp.name!r}: record file {p} (or {p.with_suffix('.csv')}) "
                    f"does not exist; run it on the target with signals/{exp.name}.csv and "
                    f"controller {exp.controller}, and save the record there")


def load_recorded(plan_dir: str | os.PathLike[str], *, tol: RecordTolerance | None = None,
                  experiments: tuple[str, ...] | None = None) -> RecordedPlant:
    """Load and check the records a plan asks for; return them as a plant.

    Parameters
    ----------
    plan_dir : str or PathLike
        The plan folder (``manifest.json``, ``signals/``, ``controllers/``, ``records/``).
    tol : RecordTolerance, optional
        Tolerances of the checks (default: the manifest's ``u_resolution_a`` and
        :class:`RecordTolerance` defaults).
    experiments : tuple of str, optional
        The experiments to load (default: all of the manifest).

    Returns
    -------
    RecordedPlant
        The records, with their :class:`RecordCheck` results in ``checks``.

    Raises
    ------
    DataError
        For a missing experiment, an unreadable file or a record that fails a check (the
        message names the file and the channel).
    """
    root = Path(plan_dir)
    man, planned = load_manifest(root)
    if tol is None:
        tol = RecordTolerance(u_resolution_a=float(man.get("u_resolution_a", 0.0)))
    names = tuple(planned) if experiments is None else experiments
    records: dict[str, SignalRecord] = {}
    checks: dict[str, RecordCheck] = {}
    for name in names:
        if name not in planned:
            raise DataError(f"experiment {name!r} is not in {root / MANIFEST_NAME}; it has "
                            f"{list(planned)}")
        exp = planned[name]
        path = record_path(root, exp)
        rec = load_record(path)
        ctrl = load_controller(root / "controllers" / f"{exp.controller}.json")
        expected = ExpectedRecord(str(path), float(man["ts_s"]), exp.r_u_period, exp.n_periods,
                                  exp.n_transient, ctrl)
        checks[name] = check_record(rec, expected, tol)
        records[name] = rec
    return RecordedPlant(records, checks=checks)
