"""The plan's ``K_exp`` in its manifest, and the user's ``K_exp`` back from it (issue 10).

A plan made with a ``K_exp`` given by the user (``plan_experiments(cfg, dir, kexp=K)``) must be
run on its records with exactly that controller: the dual-Youla set of Ch. 6 and the
control-relevant criterion of Ch. 4 are built around the controller in the loop.  The manifest
records it (:func:`kexp_record`) and :func:`planned_kexp` rebuilds it, checked against the
exported ``controllers/K_exp.json``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import control
import numpy as np

from inferctl.design.kexp import ExperimentalController
from inferctl.design.loop_controller import InLoopController, LoopController, loop_controller
from inferctl.design.weights import LeadLagIntegrator
from inferctl.errors import DataError
from inferctl.experiment.loop_gain import ExcitationGain
from inferctl.experiment.plan import MANIFEST_NAME, load_controller, load_manifest

__all__: list[str] = []

#: Name of the plan's file with the whole two-degree-of-freedom ``[K1, K2]`` of a loop controller
#: (``controllers/K_exp_2dof.json``; ``controllers/K_exp.json`` is its loop part ``K2``).
KEXP_TWO_DOF = "K_exp_2dof"


def kexp_record(k: InLoopController) -> dict[str, Any]:
    """Return the manifest's record of ``K_exp`` (what :func:`planned_kexp` rebuilds it from).

    Parameters
    ----------
    k : ExperimentalController or LoopController
        The controller of the plan's experiments.

    Returns
    -------
    dict
        Gain, corner frequencies (Hz) of eq. (4.19), sampling time (s), crossovers (Hz); for
        another controller (an iteration's step, issue 21) ``kind = "loop"``, its label and the
        sampling time (the controller itself is ``controllers/K_exp.json``).
    """
    if isinstance(k, LoopController):
        rec: dict[str, Any] = {"kind": "loop", "label": k.label, "ts_s": float(k.ts_s)}
        if k.excitation_gain is not None:  # the plan's signals carry it (issue 21)
            rec["excitation_gain"] = k.excitation_gain.to_json()
        if k.K_two_dof is not None:  # the criterion's [K1, K2]
            rec["two_dof"] = f"controllers/{KEXP_TWO_DOF}.json"
        return rec
    p = k.params
    return {"gain": float(k.k), "fz_hz": float(p.fz_hz), "fp_hz": float(p.fp_hz),
            "fi_hz": float(p.fi_hz), "fr_hz": float(p.fr_hz), "ts_s": float(k.ts_s),
            "crossover_hz": float(k.crossover_hz),
            "target_crossover_hz": float(k.target_crossover_hz)}


def _two_dof_file(root: Path, K_loop: control.StateSpace) -> control.StateSpace:
    """Read ``[K1, K2]`` and check that its ``e_y`` part is the plan's loop controller exactly."""
    path = root / "controllers" / f"{KEXP_TWO_DOF}.json"
    if not path.is_file():
        raise DataError(f"{root / MANIFEST_NAME} names {path.name} (kexp.controller.two_dof) but "
                        f"{path} does not exist: make the plan again")
    K12 = load_controller(path).statespace()
    same = (K12.ninputs == 2 and K12.nstates == K_loop.nstates
            and all(np.array_equal(np.asarray(a), np.asarray(b)) for a, b in (
                (K12.A, K_loop.A), (np.asarray(K12.B)[:, [1]], K_loop.B), (K12.C, K_loop.C),
                (np.asarray(K12.D)[:, [1]], K_loop.D))))
    if not same:
        raise DataError(f"{path}: its e_y part is not controllers/K_exp.json (the controller the "
                        "records were run with); make the plan again")
    return K12


def planned_kexp(plan_dir: str | os.PathLike[str]) -> InLoopController | None:
    """Return the ``K_exp`` a plan was made with if the user gave it, else ``None``.

    A plan made with ``plan_experiments(..., kexp=K)`` says ``kexp.source = "user"`` in its
    manifest and records the controller (gain, corner frequencies of eq. (4.19), sampling
    time).  It is rebuilt as :func:`~inferctl.design.kexp.design_kexp` builds it and checked
    against the exported ``controllers/K_exp.json`` (the controller the records were run and
    checked with), so the run on the records uses exactly the controller of the loop.  A plan
    whose ``K_exp`` was tuned on the pilot FRF returns ``None``: the run tunes it again from
    the pilot record, as the twin run does, and gets the same controller.

    Parameters
    ----------
    plan_dir : str or PathLike
        The plan folder.

    Returns
    -------
    ExperimentalController, LoopController or None
        The user's ``K_exp``; a :class:`~inferctl.design.loop_controller.LoopController` read
        from ``controllers/K_exp.json`` for a plan made with another controller in the loop
        (``kexp.controller.kind = "loop"``, an iteration's step).

    Raises
    ------
    DataError
        For a manifest that says ``source = "user"`` without the controller's record, or
        whose ``controllers/K_exp.json`` is not that controller (edited by hand).
    """
    root = Path(plan_dir)
    man, _ = load_manifest(root)
    kx = man.get("kexp") or {}
    if kx.get("source") != "user":
        return None
    rec = kx.get("controller")
    if isinstance(rec, dict) and rec.get("kind") == "loop":
        path = root / "controllers" / "K_exp.json"
        f = load_controller(path)
        if not np.isclose(f.ts_s, float(rec.get("ts_s", np.nan)), rtol=1e-12):
            raise DataError(f"{path} has ts_s {f.ts_s} s, the manifest ({root / MANIFEST_NAME}) "
                            f"{rec.get('ts_s')} s: make the plan again")
        gain = rec.get("excitation_gain")
        K = f.statespace()
        if rec.get("two_dof") is not None:
            K = _two_dof_file(root, K)
        return loop_controller(K, label=str(rec.get("label", "the plan's controller")),
                               excitation_gain=None if gain is None else ExcitationGain.from_json(
                                   gain, str(root / MANIFEST_NAME)))
    keys = ("gain", "fz_hz", "fp_hz", "fi_hz", "fr_hz", "ts_s", "crossover_hz",
            "target_crossover_hz")
    if not isinstance(rec, dict) or any(not isinstance(rec.get(k), (int, float)) for k in keys):
        raise DataError(f'{root / MANIFEST_NAME}: kexp.source is "user" but kexp.controller '
                        f"does not give {list(keys)}; make the plan again with "
                        "plan_experiments(cfg, dir, kexp=K)")
    par = LeadLagIntegrator(float(rec["gain"]), float(rec["fz_hz"]), float(rec["fp_hz"]),
                            float(rec["fi_hz"]), float(rec["fr_hz"]))
    ts = float(rec["ts_s"])
    path = root / "controllers" / "K_exp.json"
    f = load_controller(path)
    K_file = f.statespace()  # exactly the controller of the loop
    z = np.exp(1j * 2 * np.pi * np.geomspace(0.1, 0.45 / ts, 25) * ts)
    h_file, h_plan = (np.asarray(K(z)).reshape(-1) for K in (K_file, par.ss(ts)))
    if not (np.isclose(f.ts_s, ts, rtol=1e-12) and
            np.allclose(h_file, h_plan, rtol=1e-9, atol=0.0)):
        raise DataError(f"{path} is not the K_exp of the manifest ({root / MANIFEST_NAME}, "
                        "kexp.controller: gain and corner frequencies, Tustin at ts_s); the "
                        "records must be run with the plan's controller: make the plan again")
    return ExperimentalController(par, par.gain, par.ss(), K_file, float(rec["crossover_hz"]),
                                  float(rec["target_crossover_hz"]), ts)
