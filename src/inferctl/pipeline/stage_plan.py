"""``inferctl plan``: everything a real setup's target needs for the experiments (Sec. 2.2.3, 4.5.2, 6.2.2).

:func:`plan_experiments` writes, from the configuration, the excitation of the pilot, the
identification experiment and the validation data sets of Sec. 6.2.2 (the same signals, periods
and transients the twin run uses, so a recorded run reproduces it), the experimental
controller ``K_exp`` (tuned on the engineer's FEM model for the pilot, then on the pilot's FRF
once its record is in ``records/pilot.npz``, or given by the user) and the manifest of
:mod:`inferctl.experiment.plan`.  :func:`simulate_plan` runs the plan on the digital twin and
writes the records a target would return (a dry run of the whole workflow).
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from inferctl._io import atomic_write_bytes, atomic_write_json, atomic_write_text
from inferctl._version import __version__
from inferctl.design.kexp import ExperimentalController, design_kexp
from inferctl.design.loop_controller import InLoopController, two_dof_of
from inferctl.design.names import ControllerName as Ctrl
from inferctl.errors import DataError
from inferctl.experiment.multisine import Multisine
from inferctl.experiment.plan import (
    MANIFEST_FORMAT,
    MANIFEST_NAME,
    load_controller,
    load_manifest,
)
from inferctl.experiment.protocol import RecordedPlant, load_record, save_record
from inferctl.experiment.shaping import ShapedMultisine
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import KexpSection
from inferctl.pipeline.kexp_steps import kexp_params, kexp_stage
from inferctl.pipeline.plan_kexp import KEXP_TWO_DOF, kexp_record
from inferctl.pipeline.stage_bla import detect_and_shape
from inferctl.pipeline.stages import engineer_model_stage, experiment_schedule_of, twin_params
from inferctl.plant.twin import DigitalTwin
from inferctl.report.export import SIGN_CONVENTION, export_controllers

__all__ = ["ExperimentPlan", "plan_experiments", "simulate_all", "simulate_plan"]



@dataclass(frozen=True, eq=False)
class ExperimentPlan:
    """What :func:`plan_experiments` wrote.

    Attributes
    ----------
    directory : Path
        The plan folder.
    manifest : dict
        The manifest (also in ``directory / "manifest.json"``).
    kexp : ExperimentalController, LoopController or None
        ``K_exp`` of the main experiments (``None`` until the pilot record exists).
    kexp_pilot : ExperimentalController
        ``K_exp`` tuned on the FEM model, for the pilot.
    files : tuple of Path
        Every file written.
    """

    directory: Path
    manifest: dict[str, Any]
    kexp: InLoopController | None
    kexp_pilot: ExperimentalController
    files: tuple[Path, ...]


def _signals(cfg: RunConfig, ts_s: float, shaped: ShapedMultisine | None, *, pilot: bool = True,
             kexp: InLoopController | None = None
             ) -> tuple[dict[str, tuple[Multisine, int, int, str]], tuple[str, ...]]:
    """Return the schedule's experiments ``{name: (multisine, n_periods, n_transient, purpose)}``.

    With a detection (``[experiment] detection_duration_s > 0``) the identification signals
    and ``new_noise`` (which repeats the identification input) need the shaped excitation
    from the detection records; without it they are returned as pending names.  Without
    ``pilot`` (a ``K_exp`` given by the user needs no first FRF) the pilot is left out.
    ``kexp`` (the controller of the loop) brings its excitation gain (issue 21).
    """
    base = None if shaped is None else shaped.multisine
    out: dict[str, tuple[Multisine, int, int, str]] = {}
    pending: list[str] = []
    for e in experiment_schedule_of(cfg, ts_s, kexp).entries:
        if e.group == "pilot" and not pilot:
            continue
        if e.shaped and base is None:
            pending.append(e.name)
            continue
        out[e.name] = (e.excitation(base), e.n_periods, e.n_transient, e.purpose)
    return out, tuple(pending)


def _shaped_from_records(cfg: RunConfig, root: Path, kexp: InLoopController | None,
                         ts_s: float) -> ShapedMultisine | None:
    """Return the shaped identification excitation from the detection records, if all exist."""
    detection = experiment_schedule_of(cfg, ts_s, kexp).group("detection")
    if kexp is None or not detection:
        return None
    recs = {}
    for name in (e.name for e in detection):
        cand = [root / "records" / f"{name}.{ext}" for ext in ("npz", "csv")]
        found = next((c for c in cand if c.is_file()), None)
        if found is None:
            return None
        recs[name] = load_record(found)
    plant = RecordedPlant(recs)
    if abs(plant.ts_s - ts_s) > 1e-12 * ts_s:
        raise DataError(f"{root / 'records'}: the detection records have ts = {plant.ts_s:g} s, the "
                        f"plan {ts_s:g} s; record at the planned rate")
    return detect_and_shape(cfg, plant, kexp).shaped


def _pilot_kexp(cfg: RunConfig, root: Path, pilot: Any) -> InLoopController | None:
    """``K_exp`` from the pilot record (given, or found in ``records/``), else ``None``."""
    if pilot is None:
        for cand in (root / "records" / "pilot.npz", root / "records" / "pilot.csv"):
            if cand.is_file():
                pilot = cand
                break
    if pilot is None:
        return None
    rec = load_record(pilot) if isinstance(pilot, (str, os.PathLike)) else pilot
    return kexp_stage(cfg, RecordedPlant({"pilot": rec}), engineer_model_stage(cfg)).kexp


def _write_signal(root: Path, name: str, ms: Multisine, n_p: int, n_tr: int) -> tuple[Path, Path]:
    per = ms.one_period()
    t = np.arange(per.size) * ms.ts_s
    lines = [(f"# {name}: one period of r_u [A] at ts = {ms.ts_s:.9g} s; repeat it {n_p} times "
              f"({n_p * ms.period_s:g} s); the first {n_tr} periods are transient"), "t_s,r_u"]
    lines += [f"{a:.17g},{b:.17g}" for a, b in zip(t, per, strict=True)]
    pc = atomic_write_text(root / "signals" / f"{name}.csv", "\n".join(lines) + "\n")
    pn = root / "signals" / f"{name}.npz"
    pn.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    np.savez(buf, ts_s=np.float64(ms.ts_s), r_u=per, period_samples=np.int64(per.size),
             n_periods=np.int64(n_p), n_transient_periods=np.int64(n_tr))
    atomic_write_bytes(pn, buf.getvalue())
    return pc, pn


def plan_experiments(cfg: RunConfig, out_dir: str | os.PathLike[str], *,
                     pilot: Any = None, kexp: InLoopController | None = None,
                     u_resolution_a: float = 0.0) -> ExperimentPlan:
    """Write the experiment plan of a real setup (signals, ``K_exp``, manifest).

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[experiment]``, ``[kexp]``, ``[twin]`` (the sampling time) and the seed.
    out_dir : str or PathLike
        The plan folder (``signals/``, ``controllers/``, ``records/``, ``manifest.json``).
    pilot : Record or path, optional
        The pilot record; default ``out_dir/records/pilot.npz`` (or ``.csv``) if it exists.
        With it, ``K_exp`` is tuned on its FRF for the crossover of ``[kexp]``.
    kexp : ExperimentalController or LoopController, optional
        A ``K_exp`` given by the user (takes precedence over the pilot).  The plan then has no
        pilot experiment, and the manifest records the controller (``kexp.source = "user"``,
        its gain and corner frequencies) so that the run on the records uses exactly it
        (:func:`~inferctl.pipeline.plan_kexp.planned_kexp`), not one re-tuned.
    u_resolution_a : float
        Resolution of the target's recorded ``u`` in A (0 for float logging); sets the
        tolerance of the controller check of the records.

    Returns
    -------
    ExperimentPlan
        The manifest, the controllers and the written files.
    """
    root = Path(out_dir)
    ts = float(twin_params(cfg).ts_s)
    fem = engineer_model_stage(cfg)
    k_pilot = design_kexp(fem.sys[1, 0], params=kexp_params(cfg),
                          crossover_hz=KexpSection.of(cfg).crossover_hz, ts_s=ts)
    k_main = kexp if kexp is not None else _pilot_kexp(cfg, root, pilot)
    ctrls = {} if kexp is not None else {"K_exp_pilot": k_pilot.K_discrete}
    if k_main is not None:
        ctrls[Ctrl.K_EXP] = k_main.K_discrete
        k12 = two_dof_of(k_main)
        if k12 is not None:  # the criterion's [K1, K2] (issue 21); K_exp is its loop part
            ctrls[KEXP_TWO_DOF] = k12
    files = export_controllers(ctrls, root / "controllers")
    (root / "records").mkdir(parents=True, exist_ok=True)
    experiments: dict[str, Any] = {}
    signals, pending = _signals(cfg, ts, _shaped_from_records(cfg, root, k_main, ts),
                                pilot=kexp is None, kexp=k_main)
    for name, (ms, n_p, n_tr, purpose) in signals.items():
        pc, pn = _write_signal(root, name, ms, n_p, n_tr)
        files += [pc, pn]
        experiments[name] = {
            "purpose": purpose, "signal_csv": str(pc.relative_to(root)),
            "signal_npz": str(pn.relative_to(root)), "excite": "r_u",
            "period_samples": int(ms.period_samples), "period_s": float(ms.period_s),
            "n_periods": int(n_p), "n_transient_periods": int(n_tr),
            "duration_s": float(n_p * ms.period_s), "rms_a": float(ms.rms),
            "controller": "K_exp_pilot" if name == "pilot" else Ctrl.K_EXP,
            "record": f"records/{name}.npz"}
    manifest = {
        "format": MANIFEST_FORMAT, "created_by": f"inferctl {__version__}",
        "ts_s": ts, "fs_hz": 1.0 / ts,
        "units": {"r_z": "m", "r_y": "m", "r_u": "A", "u": "A", "y": "m", "z": "m", "t_s": "s"},
        "sign_convention": SIGN_CONVENTION,
        "channels": {"r_u": "the excitation: add it to the controller output, u = u_c + r_u",
                     "r_z": "zero in these experiments", "r_y": "zero in these experiments",
                     "u": "plant input as applied (A)",
                     "y": "measured output (m); the controller's input is e_y = r_y - y",
                     "z": "performance output (m), measured by the extra sensor"},
        "record_format": {"npz": "keys ts_s, r_z, r_y, r_u, u, y, z (one sample per row of ts_s)",
                          "csv": "header t_s,r_z,r_y,r_u,u,y,z"},
        "u_resolution_a": float(u_resolution_a),
        "kexp": {"source": "user" if kexp is not None else
                 ("pilot FRF" if k_main is not None else "pending: run the pilot, save "
                  "records/pilot.npz, run 'inferctl plan' again"),
                 "gain": None if not isinstance(k_main, ExperimentalController)
                 else float(k_main.k),
                 "gain_pilot": None if kexp is not None else float(k_pilot.k),
                 "controller": None if k_main is None else kexp_record(k_main)},
        "controllers": {n: {"json": f"controllers/{n}.json", "c_header": f"controllers/{n}.h",
                            "mat": f"controllers/{n}.mat"} for n in ctrls},
        "experiments": experiments,
        "pending": {"experiments": list(pending), "why": (
            "the identification input lowers the lines the detection finds distorted: run the "
            "detection_* experiments, save their records, run 'inferctl plan' again")
            if pending else ""},
    }
    files.append(atomic_write_json(root / MANIFEST_NAME, manifest))
    return ExperimentPlan(root, manifest, k_main, k_pilot, tuple(files))


def _noise_seeds(cfg: RunConfig, ts_s: float) -> dict[str, int]:
    return {e.name: e.noise_seed for e in experiment_schedule_of(cfg, ts_s).entries}


def simulate_plan(cfg: RunConfig, plan_dir: str | os.PathLike[str], twin: DigitalTwin, *,
                  experiments: tuple[str, ...] | None = None,
                  missing_only: bool = False) -> tuple[Path, ...]:
    """Run a plan's experiments on the twin and save the records where the manifest says.

    The noise seeds are the twin run's, so the records reproduce its experiments exactly.

    Parameters
    ----------
    cfg : RunConfig
        The configuration the plan was made with (the seed).
    plan_dir : str or PathLike
        The plan folder.
    twin : DigitalTwin
        The plant to run.
    experiments : tuple of str, optional
        Which experiments (default: all whose controller file exists).
    missing_only : bool
        Skip the experiments whose record file exists.

    Returns
    -------
    tuple of Path
        The records written.
    """
    root = Path(plan_dir)
    _, planned = load_manifest(root)
    seeds = _noise_seeds(cfg, twin.ts_s)
    out = []
    for name, exp in planned.items():
        cfile = root / "controllers" / f"{exp.controller}.json"
        if (experiments is not None and name not in experiments) or not cfile.is_file():
            continue
        if missing_only and (root / exp.record).is_file():
            continue
        c = load_controller(cfile)
        K = c.statespace()
        r_u = np.tile(exp.r_u_period, exp.n_periods)
        zeros = np.zeros_like(r_u)
        rec = twin.run_closed_loop(K, zeros, zeros, r_u, seed=seeds.get(name, 0))
        out.append(save_record(root / exp.record, rec))
    return tuple(out)


def simulate_all(cfg: RunConfig, plan_dir: str | os.PathLike[str], twin: DigitalTwin, *,
                 u_resolution_a: float = 0.0, kexp: InLoopController | None = None
                 ) -> tuple[ExperimentPlan, tuple[Path, ...]]:
    """Let the twin play every experiment, planning again as records arrive.

    The plan grows with the records: the pilot gives ``K_exp``, the detection records give
    the shaped identification input.  Each pass plans, then simulates the experiments that
    have a controller and no record yet; it stops when a pass adds nothing (at most four).

    Parameters
    ----------
    cfg : RunConfig
        The configuration of the plan.
    plan_dir : str or PathLike
        The plan folder.
    twin : DigitalTwin
        The plant that plays the target.
    u_resolution_a : float
        As in :func:`plan_experiments`.
    kexp : ExperimentalController or LoopController, optional
        A ``K_exp`` given by the user, as in :func:`plan_experiments` (no pilot).

    Returns
    -------
    tuple
        The final plan and the records written.
    """
    written: list[Path] = []
    for _ in range(4):
        plan = plan_experiments(cfg, plan_dir, u_resolution_a=u_resolution_a, kexp=kexp)
        new = simulate_plan(cfg, plan_dir, twin, missing_only=True)
        written += new
        if not new:
            break
    return plan, tuple(written)
