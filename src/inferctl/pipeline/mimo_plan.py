"""``inferctl plan`` for the MIMO graph: signal files, manifest, twin simulation, recorded run (issue 20).

A MIMO plan folder holds

- ``signals/<name>.csv`` and ``.npz``: one period of ``r_u`` per input (A; columns named by the
  inputs), to repeat ``n_periods`` times;
- ``manifest.json``: ``"kind": "mimo"``, the record layout ``"mimo-1"``
  (:mod:`inferctl.experiment.mimo_records`), the channel names, the sampling time, every
  experiment of the MIMO schedule (:func:`~inferctl.pipeline.mimo_common.mimo_schedule_of`)
  with its periods, and ``K_exp`` per loop (matrices, ``u = K (r_y - y) + r_u``);
- ``records/<name>.npz`` once the experiments ran (:func:`simulate_mimo_plan` lets the twin play
  the target).

:func:`load_recorded_mimo` checks every record against the plan
(:func:`~inferctl.experiment.mimo_records_check.check_mimo_record`: names and order, rate,
length, the excitation per channel, the controller per input, periodicity) and serves them as a
:class:`~inferctl.experiment.mimo_schedule.RecordedMimoPlant`.  ``K_exp`` and the excitations
are pure functions of the configuration, so the recorded run recomputes them and refuses a plan
made with another configuration.
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from inferctl._io import atomic_write_bytes, atomic_write_json, atomic_write_text
from inferctl.errors import DataError
from inferctl.experiment.mimo_records import LAYOUT, load_mimo_record, save_mimo_record
from inferctl.experiment.mimo_records_check import ExpectedMimoRecord, check_mimo_record
from inferctl.experiment.mimo_schedule import MimoSchedule, RecordedMimoPlant
from inferctl.experiment.records_check import ControllerMatrices
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.mimo_common import MimoKexp, channels_of, mimo_kexp, mimo_schedule_of
from inferctl.pipeline.stages import build_twin
from inferctl.plant.twin import DigitalTwin

__all__ = ["is_mimo_plan", "load_recorded_mimo", "plan_mimo_experiments", "simulate_mimo_plan"]

_KIND = "mimo"


def _setup(cfg: RunConfig, ts_s: float) -> tuple[Any, MimoKexp, MimoSchedule]:
    ch = channels_of(cfg)
    return ch, mimo_kexp(cfg, ch, ts_s), mimo_schedule_of(cfg, ch.input_names, ts_s)


def _matrices(K: Any) -> dict[str, Any]:
    return {k: np.asarray(getattr(K, k), dtype=float).tolist() for k in ("A", "B", "C", "D")}


def plan_mimo_experiments(cfg: RunConfig, out_dir: str | os.PathLike[str]) -> Path:
    """Write the MIMO signal files and the manifest of a plan folder.

    Parameters
    ----------
    cfg : RunConfig
        A configuration with ``[plant] channels`` not ``"siso"``; reads ``[twin]`` for the
        sampling time, ``[kexp]``, ``[mimo]`` and the seed.
    out_dir : str or PathLike
        The plan folder (created).

    Returns
    -------
    Path
        ``manifest.json``.
    """
    root = Path(out_dir)
    ts = build_twin(cfg).ts_s
    ch, kx, sched = _setup(cfg, ts)
    exps = []
    for e in sched.entries:
        per = e.design.signals(e.index, 1)
        t = np.arange(per.shape[0]) * ts
        head = [(f"# {e.name}: one period of r_u [A] per input at ts = {ts:.9g} s; repeat it "
                 f"{e.n_periods} times; the first {e.n_transient} periods are transient"),
                ",".join(("t_s", *ch.input_names))]
        rows = [",".join(f"{v:.17g}" for v in (tt, *row)) for tt, row in zip(t, per, strict=True)]
        atomic_write_text(root / "signals" / f"{e.name}.csv", "\n".join(head + rows) + "\n")
        buf = io.BytesIO()
        np.savez(buf, ts_s=np.float64(ts), r_u=per, input_names=np.array(ch.input_names),
                 n_periods=np.int64(e.n_periods), n_transient_periods=np.int64(e.n_transient))
        atomic_write_bytes(root / "signals" / f"{e.name}.npz", buf.getvalue())
        exps.append({"name": e.name, "group": e.group, "signal": f"signals/{e.name}.csv",
                     "record": f"records/{e.name}.npz", "period_samples": int(per.shape[0]),
                     "n_periods": e.n_periods, "n_transient_periods": e.n_transient})
    manifest = {"kind": _KIND, "layout": LAYOUT, "ts_s": ts, "channels": ch.name,
                "input_names": list(ch.input_names), "output_names": list(ch.output_names),
                "performance_names": list(ch.performance_names),
                "kexp": {"source": "FEM model, eq. (4.19) per collocated loop",
                         "pairs": [[ch.input_names[j], ch.output_names[i]] for j, i in kx.pairs],
                         "sign": "u = K (r_y - y) + r_u", **_matrices(kx.K)},
                "experiments": exps}
    path = root / "manifest.json"
    atomic_write_json(path, manifest)
    return path


def simulate_mimo_plan(cfg: RunConfig, plan_dir: str | os.PathLike[str],
                       twin: DigitalTwin | None = None) -> list[Path]:
    """Run every planned MIMO experiment on the twin and write its record (the twin plays the target).

    Parameters
    ----------
    cfg : RunConfig
        The plan's configuration.
    plan_dir : str or PathLike
        The plan folder (:func:`plan_mimo_experiments`).
    twin : DigitalTwin, optional
        Default: built from ``[twin]``.

    Returns
    -------
    list of Path
        The records written.
    """
    root = Path(plan_dir)
    tw = twin if twin is not None else build_twin(cfg)
    ch, kx, sched = _setup(cfg, tw.ts_s)
    ct = tw.with_channels(ch)
    return [save_mimo_record(root / "records" / f"{e.name}.npz",
                             ct.run_closed_loop(kx.K, r_u=e.r_u(), seed=e.noise_seed))
            for e in sched.entries]


def _manifest(plan_dir: str | os.PathLike[str]) -> dict[str, Any] | None:
    p = Path(plan_dir) / "manifest.json"
    if not p.is_file():
        return None
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise DataError(f"plan manifest {p} is not readable JSON ({exc})") from exc
    return data if isinstance(data, dict) else None


def is_mimo_plan(plan_dir: str | os.PathLike[str]) -> bool:
    """Whether a plan folder is a MIMO plan (``"kind": "mimo"`` in its manifest).

    Parameters
    ----------
    plan_dir : str or PathLike
        The folder.

    Returns
    -------
    bool
        ``True`` for a MIMO plan.
    """
    m = _manifest(plan_dir)
    return m is not None and m.get("kind") == _KIND


def load_recorded_mimo(cfg: RunConfig, plan_dir: str | os.PathLike[str]) -> RecordedMimoPlant:
    """Load and check the records of a MIMO plan (module docstring).

    Parameters
    ----------
    cfg : RunConfig
        The run's configuration: its channels, ``K_exp`` and schedule must be the plan's.
    plan_dir : str or PathLike
        The plan folder with ``records/``.

    Returns
    -------
    RecordedMimoPlant
        The records, with their checks.

    Raises
    ------
    DataError
        A plan of other channels, controller or experiments; a missing record; a record that
        fails its check (naming the file and the channels).
    """
    root = Path(plan_dir)
    man = _manifest(root)
    if man is None or man.get("kind") != _KIND:
        raise DataError(f"{root} is not a MIMO plan folder (manifest.json with kind 'mimo')")
    ts = float(man["ts_s"])
    ch, kx, sched = _setup(cfg, ts)
    names = (tuple(man["input_names"]), tuple(man["output_names"]),
             tuple(man["performance_names"]))
    if names != (ch.input_names, ch.output_names, ch.performance_names):
        raise DataError(f"plan {root}: channels {names} but plant.channels gives "
                        f"{(ch.input_names, ch.output_names, ch.performance_names)}")
    km = man["kexp"]
    K = ControllerMatrices(np.asarray(km["A"], dtype=float), np.asarray(km["B"], dtype=float),
                           np.asarray(km["C"], dtype=float), np.asarray(km["D"], dtype=float), ts)
    for got, want_m in ((K.A, kx.K.A), (K.B, kx.K.B), (K.C, kx.K.C), (K.D, kx.K.D)):
        want = np.asarray(want_m, dtype=float)
        if got.shape != want.shape or not np.allclose(got, want, rtol=1e-12, atol=0.0):
            raise DataError(f"plan {root}: its K_exp differs from the one of this configuration "
                            "([kexp], [plant] channels); plan again with this configuration")
    planned = {e["name"]: e for e in man["experiments"]}
    records, checks = {}, {}
    for e in sched.entries:
        if e.name not in planned:
            raise DataError(f"plan {root}: experiment {e.name!r} of this configuration is not in "
                            "the plan; plan again with this configuration")
        path = root / planned[e.name]["record"]
        rec = load_mimo_record(path)
        exp = ExpectedMimoRecord(path.name, ts, ch.input_names, ch.output_names,
                                 e.design.signals(e.index, 1), e.n_periods, e.n_transient, K)
        checks[e.name] = check_mimo_record(rec, exp)
        records[e.name] = rec
    return RecordedMimoPlant(records, checks=checks)
