"""Iterative identification and control (thesis Sec. 4.1; Schrama 1992, de Callafon and Van den Hof 1997).

The control-relevant criterion (eq. 4.2) asks for the model best for the *optimal* controller;
the identification can only weight the data with the controller in the loop (eq. 4.4, with
``K_exp``).  Step ``k`` of the iteration runs the identification experiment and the validation
data sets with the controller ``K^{k-1}`` designed at step ``k-1`` in the loop (its loop part:
``K2`` of a two-degree-of-freedom ``[K1, K2]``, ``r_z = 0`` in the experiments), identifies with
that controller (eq. 4.4 with ``K^{k-1}``: the factorization, the weights and the dual-Youla set
of Ch. 6 are built around it), validates and designs ``K^k``.  Step 0 is the normal run
(``K_exp`` of eq. 4.19), bit-identical to ``inferctl run``.

Safeguards (docs/iterate.md):

* **safe step**: ``K^k`` goes in the loop of step ``k+1`` only if it stabilizes step ``k``'s
  identified model (``J9(P_CR, K^k)`` finite) and its worst case on step ``k``'s validated set
  is finite (``J_WC(P9, K^k) < inf``: robustly stable on the set);
* **monotone**: the controller returned is the one with the smallest guaranteed ``J_WC`` over the
  steps; a step whose ``J_WC`` is larger than the best so far ends the iteration (running the
  best again would repeat the step that made the worse one);
* **bounded**: at most ``max_steps`` steps (step 0 included);
* **stop**: when the relative changes of ``J_WC`` and of ``J`` on the model from the previous
  step are both below ``rel_tol``.

Every step is a normal run folder ``OUT/step_k`` (its ``results.json``, ``report.html``,
exported controllers); ``OUT/iteration.json`` holds the records (:class:`IterationRecord`) and
``OUT/iteration.html`` the table and the figure against the step.
"""

from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import control
import numpy as np

from inferctl._io import atomic_write_json, atomic_write_text
from inferctl.design.loop_controller import LoopController, loop_controller
from inferctl.errors import DataError, InferctlError
from inferctl.experiment.loop_gain import ExcitationGain, input_preserving_gain
from inferctl.experiment.plan import load_controller
from inferctl.experiment.protocol import Plant
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.iterate_record import IterationRecord, record_from_results
from inferctl.pipeline.run import run_pipeline
from inferctl.pipeline.stages import build_twin
from inferctl.report.sections_iterate import iteration_html

__all__ = ["IterateOptions", "IterationRecord", "IterationResult", "excitation_gain_after", "iterate",
           "iteration_from_folders", "step_controller", "step_number", "write_iteration"]

#: Controllers that may go in the loop (robust designs of Ch. 7, exported as ``<name>_robust``).
LOOP_CANDIDATES = ("K9_RP", "K9_RP_dc", "K4_RP", "K9_RP_red", "K4_RP_red")


@dataclass(frozen=True)
class IterateOptions:
    """Options of :func:`iterate`.

    Attributes
    ----------
    max_steps : int
        At most this many steps, step 0 included (default 4: ``K^0 .. K^3``).
    rel_tol : float
        Stop when ``|dJ_WC|/J_WC`` and ``|dJ|/J`` (on the model) from the previous step are
        both below it (default 0.005).
    controller : str
        The designed controller that goes in the loop (default ``"K9_RP"``: its loop part).
    keep_input : bool
        Scale every experiment's ``r_u`` per line so that the plant input keeps step 0's
        spectrum (:mod:`inferctl.experiment.loop_gain`; default ``True``); ``False``: the
        configured excitation at every step (a tight loop then starves the low band).
    """

    max_steps: int = 4
    rel_tol: float = 0.005
    controller: str = "K9_RP"
    keep_input: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) or not (
                1 <= self.max_steps <= 20):
            raise DataError(f"iterate max_steps must be an integer in 1..20, got {self.max_steps!r}")
        if not (isinstance(self.rel_tol, (int, float)) and 0 <= self.rel_tol < 1):
            raise DataError(f"iterate rel_tol must be a number in [0, 1), got {self.rel_tol!r}")
        if not isinstance(self.keep_input, bool):
            raise DataError(f"iterate keep_input must be true or false, got {self.keep_input!r}")
        if self.controller not in LOOP_CANDIDATES:
            raise DataError(f"iterate controller must be one of {', '.join(LOOP_CANDIDATES)}, "
                            f"got {self.controller!r}")


@dataclass(frozen=True)
class IterationResult:
    """Result of :func:`iterate`.

    Attributes
    ----------
    records : tuple of IterationRecord
        One per step run.
    best_step : int
        The step whose ``K^k`` has the smallest guaranteed ``J_WC`` (the controller returned).
    stop_reason : str
        Why the iteration ended.
    out_dir : Path
        The output folder (``step_k/``, ``iteration.json``, ``iteration.html``).
    """

    records: tuple[IterationRecord, ...]
    best_step: int
    stop_reason: str
    out_dir: Path

    @property
    def best(self) -> IterationRecord:
        """The record of :attr:`best_step`."""
        return self.records[self.best_step]


def step_controller(step_dir: str | Path, name: str = "K9_RP", *, step: int | None = None,
                    keep_input: bool = True) -> LoopController:
    """Return the loop part of a step's designed controller, read from its exported file.

    Parameters
    ----------
    step_dir : str or Path
        A run folder (``OUT/step_k`` or any run of ``inferctl run``).
    name : str
        The controller (``controllers/<name>_robust.json``).
    step : int, optional
        The step number, for the label.
    keep_input : bool
        Give it the excitation gain that keeps the plant input's spectrum of that step
        (:func:`excitation_gain_after`); ``False``: the configured excitation.

    Returns
    -------
    LoopController
        ``K2`` of ``[K1, K2]`` at the plant's sampling time (the file stores the matrices
        exactly).

    Raises
    ------
    DataError
        If the file does not exist.
    """
    path = Path(step_dir) / "controllers" / f"{name}_robust.json"
    if not path.is_file():
        raise DataError(f"{path} does not exist: run the step up to the robust stage first")
    c = load_controller(path)
    K = c.statespace()
    k = step_number(step_dir) if step is None else step
    where = f"step {k}" if k is not None else str(Path(step_dir))
    loop = loop_controller(K, label=f"{name} of {where} (K2 in the loop, r_z = 0; [K1, K2] in the "
                                    "criterion)")
    if not keep_input:
        return loop
    return replace(loop, excitation_gain=excitation_gain_after(step_dir, loop.K_discrete))


def excitation_gain_after(step_dir: str | Path, k_new: control.StateSpace) -> ExcitationGain:
    """Return the excitation gain of the next step: the plant input of ``step_dir`` kept.

    ``a_k = a_{k-1} |1 + Gy K_new| / |1 + Gy K_prev|`` on the identification lines
    (:func:`~inferctl.experiment.loop_gain.input_preserving_gain`), with ``Gy`` the FRF the
    step measured (``results.json`` ``frf``), ``K_prev`` the controller its experiments ran with
    (``controllers/K_exp_identified.json``) and ``a_{k-1}`` its own gain (``kexp.excitation_gain``,
    1 for a run with ``K_exp``).

    Parameters
    ----------
    step_dir : str or Path
        The previous step's run folder.
    k_new : control.StateSpace
        The loop controller of the next step (discrete, ``e_y -> u``).

    Returns
    -------
    ExcitationGain
        On the step's identification lines (Hz).

    Raises
    ------
    DataError
        If the folder lacks its ``results.json`` FRF or its loop controller's file.
    """
    root = Path(step_dir)
    res_path, k_path = root / "results.json", root / "controllers" / "K_exp_identified.json"
    if not (res_path.is_file() and k_path.is_file()):
        raise DataError(f"{root}: needs results.json and {k_path.name} (a finished run) for the "
                        "next step's excitation")
    res = json.loads(res_path.read_text())
    frf = res.get("frf") or {}
    try:
        f_hz = np.asarray(frf["freqs_hz"], dtype=float)
        gy = np.asarray(frf["Gy"]["real"], dtype=float) + 1j * np.asarray(frf["Gy"]["imag"],
                                                                          dtype=float)
    except (KeyError, TypeError) as exc:
        raise DataError(f"{res_path}: no measured FRF (frf.freqs_hz, frf.Gy): run the step "
                        "again") from exc
    k_prev = load_controller(k_path).statespace()
    kp, kn = (FrequencyResponse.from_system(Kx, 2 * np.pi * f_hz).data[:, 0, 0]
              for Kx in (k_prev, k_new))
    prev = (res.get("kexp") or {}).get("excitation_gain")
    before = None if prev is None else ExcitationGain.from_json(prev, str(res_path))
    return input_preserving_gain(f_hz, gy, kp, kn, before)


def step_number(step_dir: str | Path) -> int | None:
    """Return ``k`` of a folder named ``step_k``, else ``None``.

    Parameters
    ----------
    step_dir : str or Path
        A folder.

    Returns
    -------
    int or None
        The step number.
    """
    m = re.fullmatch(r"step_(\d+)", Path(step_dir).name)
    return None if m is None else int(m.group(1))


def _rel(a: float, b: float) -> float:
    if not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return math.inf
    return abs(a - b) / abs(b)


def _decide(recs: list[IterationRecord], best: int, opts: IterateOptions) -> tuple[int, str | None]:
    """Return the best step so far and a stop reason (``None``: go on) after the last record."""
    r = recs[-1]
    if not (math.isfinite(r.J_model) and math.isfinite(r.J_wc)):
        why = ("does not stabilize the identified model" if not math.isfinite(r.J_model)
               else "is not robustly stable on the validated set (J_WC infinite)")
        return best, f"step {r.step}: {r.candidate} {why}: not put in the loop (safe step)"
    if r.step == 0:
        return 0, None
    b = recs[best]
    if r.J_wc > b.J_wc:
        return best, (f"step {r.step}: J_WC = {r.J_wc:.5g} > {b.J_wc:.5g} of step {b.step}: the "
                      f"monotone safeguard keeps K^{b.step}")
    p = recs[-2]
    if _rel(r.J_wc, p.J_wc) < opts.rel_tol and _rel(r.J_model, p.J_model) < opts.rel_tol:
        return r.step, (f"converged at step {r.step}: J_WC and J on the model changed by less "
                        f"than {opts.rel_tol:g} (relative)")
    return r.step, None


def iterate(cfg: RunConfig, out_dir: str | Path, *, options: IterateOptions | None = None,
            plant: Plant | None = None, use_cache: bool = True, progress: bool = False,
            log: Callable[[str], None] | None = None) -> IterationResult:
    """Iterate experiment, identification (eq. 4.4 with ``K^{k-1}``), validation and design.

    Parameters
    ----------
    cfg : RunConfig
        The configuration of every step (the same noise seeds at every step).
    out_dir : str or Path
        Output folder: ``step_k/`` (normal run folders), ``iteration.json``, ``iteration.html``.
    options : IterateOptions, optional
        Bounds, tolerance and the controller in the loop.
    plant : Plant, optional
        The plant of the steps ``k >= 1`` (default: the twin of ``[twin]``; step 0 is always the
        normal run of ``cfg``).
    use_cache : bool
        Reuse the stage cache of each step folder.
    progress : bool
        Progress bars of each run on stderr.
    log : callable, optional
        ``log(message)`` after each step.

    Returns
    -------
    IterationResult
        The records, the best step and the stop reason.
    """
    opts = IterateOptions() if options is None else options
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    recs: list[IterationRecord] = []
    best, reason = 0, f"max_steps = {opts.max_steps} reached"
    the_plant: Plant | None = plant
    for k in range(opts.max_steps):
        folder = out / f"step_{k}"
        t0 = time.perf_counter()
        if k == 0:
            run_pipeline(cfg, folder, use_cache=use_cache, progress=progress)
        else:
            if the_plant is None:
                the_plant = build_twin(cfg)
            K = step_controller(out / f"step_{k - 1}", opts.controller, step=k - 1,
                                keep_input=opts.keep_input)
            try:
                run_pipeline(cfg, folder, use_cache=use_cache, progress=progress,
                             plant=the_plant, kexp=K)
            except InferctlError as exc:  # e.g. no robustly stable design on the step's set
                reason = (f"step {k} failed ({type(exc).__name__}: {exc}); the safeguard keeps "
                          f"K^{best}")
                if log is not None:
                    log(reason)
                break
        rec = record_from_results(folder, k, opts.controller)
        recs.append(rec)
        if log is not None:
            log(f"step {k}: J = {rec.J_model:.5g}, J_WC = {rec.J_wc:.5g}, J(truth)/best = "
                f"{rec.ratio_best if rec.ratio_best is not None else float('nan'):.4f} "
                f"({time.perf_counter() - t0:.0f} s)")
        best, stop = _decide(recs, best, opts)
        write_iteration(out, recs, best, stop or "running", opts)
        if stop is not None:
            reason = stop
            break
    write_iteration(out, recs, best, reason, opts)
    return IterationResult(tuple(recs), best, reason, out)


def iteration_from_folders(out_dir: str | Path, *, options: IterateOptions | None = None
                           ) -> IterationResult:
    """Rebuild the iteration's record from its step folders (the recorded path, issue 21).

    On a real setup each step ``k >= 1`` is made by hand: ``inferctl plan --kexp-from
    OUT/step_{k-1}`` writes the experiments with ``K^{k-1}`` in the loop, the target records
    them, and ``inferctl run --data PLAN --out OUT/step_k`` identifies, validates and designs.
    This reads ``OUT/step_0``, ``OUT/step_1``, ... (consecutive, each a finished run), applies
    the same safeguards and stop test as :func:`iterate` and writes ``iteration.json`` and
    ``iteration.html``; the stop reason says whether a next step is due.

    Parameters
    ----------
    out_dir : str or Path
        The iteration's folder.
    options : IterateOptions, optional
        As for :func:`iterate`.

    Returns
    -------
    IterationResult
        The records so far, the best step, and the stop reason (or what to run next).

    Raises
    ------
    DataError
        Without ``OUT/step_0``, or for a step whose experiments ran with another controller
        than the previous step's.
    """
    opts = IterateOptions() if options is None else options
    out = Path(out_dir)
    if not (out / "step_0" / "results.json").is_file():
        raise DataError(f"{out / 'step_0' / 'results.json'} does not exist: run step 0 first "
                        f"(inferctl run --out {out / 'step_0'})")
    recs: list[IterationRecord] = []
    best, reason = 0, ""
    k = 0
    while (out / f"step_{k}" / "results.json").is_file() and k < opts.max_steps:
        rec = record_from_results(out / f"step_{k}", k, opts.controller)
        if k > 0:
            want = step_controller(out / f"step_{k - 1}", opts.controller, step=k - 1,
                                   keep_input=False).label
            if rec.in_loop != want:
                raise DataError(f"{out / f'step_{k}'}: its experiments ran with {rec.in_loop!r}, "
                                f"not {want!r}: plan the step with inferctl plan --kexp-from "
                                f"{out / f'step_{k - 1}'}")
        recs.append(rec)
        best, stop = _decide(recs, best, opts)
        k += 1
        if stop is not None:
            reason = stop
            break
    if not reason:
        reason = (f"max_steps = {opts.max_steps} reached" if k >= opts.max_steps else
                  f"next: inferctl plan --kexp-from {out / f'step_{k - 1}'} --out PLAN, record, "
                  f"inferctl run --data PLAN --out {out / f'step_{k}'}")
    write_iteration(out, recs, best, reason, opts)
    return IterationResult(tuple(recs), best, reason, out)


def write_iteration(out_dir: Path, records: list[IterationRecord] | tuple[IterationRecord, ...],
                    best_step: int, stop_reason: str, options: IterateOptions) -> Path:
    """Write ``iteration.json`` and ``iteration.html`` (table and figure against the step).

    Parameters
    ----------
    out_dir : Path
        The iteration's folder.
    records : sequence of IterationRecord
        The steps so far.
    best_step : int
        The step of the controller returned.
    stop_reason : str
        Why it stopped (``"running"`` while it runs).
    options : IterateOptions
        The options.

    Returns
    -------
    Path
        ``iteration.json``.
    """
    doc: dict[str, Any] = {
        "options": {"max_steps": options.max_steps, "rel_tol": options.rel_tol,
                    "controller": options.controller, "keep_input": options.keep_input},
        "best_step": int(best_step), "stop_reason": stop_reason,
        "controller": str(Path(records[best_step].folder) / "controllers"
                          / f"{options.controller}_robust.json") if records else None,
        "steps": [r.to_json() for r in records],
    }
    path = atomic_write_json(out_dir / "iteration.json", doc)
    atomic_write_text(out_dir / "iteration.html", iteration_html(doc))
    return path
