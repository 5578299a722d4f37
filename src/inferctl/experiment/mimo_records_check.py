"""Checks of a MIMO record against its plan: names, references, controller, periodicity.

The MIMO counterpart of :mod:`inferctl.experiment.records_check` (whose tolerances,
:class:`~inferctl.experiment.records_check.RecordTolerance`, and result type,
:class:`~inferctl.experiment.records_check.RecordCheck`, it uses).  With many channels the
likely mistakes are a swapped or a scaled channel; each check names the channels:

* names: the record's input and output names are the plan's, in the plan's order;
* references: ``r_z = r_y = 0``; every column of ``r_u`` is the planned excitation of that
  input; a column that holds another input's excitation is reported as a swap, a column that is
  a multiple of its own as a scaling;
* controller: on the steady-state periods ``u - r_u = K [r_z; r_y - y]`` per input, up to a
  constant per input (integrator states) and ``0.5 u_resolution_a + rtol max|u|``; on failure
  every exchange of two ``u`` or two ``y`` columns is tried, and a per-input scale factor;
* periodicity of every measured output (:func:`~inferctl.experiment.records_check.periodicity_statistic`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.experiment.mimo_records import MimoSignalRecord, validate_mimo_record
from inferctl.experiment.records_check import (
    ControllerMatrices,
    RecordCheck,
    RecordTolerance,
    periodicity_statistic,
)

__all__ = ["ExpectedMimoRecord", "check_mimo_record", "mimo_controller_output"]


@dataclass(frozen=True, eq=False)
class ExpectedMimoRecord:
    """What the plan says a MIMO record must be.

    Attributes
    ----------
    file : str
        File name (in every message).
    ts_s : float
        Sampling time (s).
    input_names, output_names : tuple of str
        The plan's channel names, in order.
    r_u_period : ndarray, shape (N, m)
        One period of the planned excitation per input (A).
    n_periods, n_transient : int
        Periods applied, transient periods not checked for steady state.
    controller : ControllerMatrices or None
        The controller (``m`` outputs; ``p`` inputs ``e_y`` or ``q + p`` inputs ``[r_z; e_y]``).
    """

    file: str
    ts_s: float
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    r_u_period: NDArray[np.float64]
    n_periods: int
    n_transient: int
    controller: ControllerMatrices | None = None


def mimo_controller_output(K: ControllerMatrices, r_z: NDArray[np.float64],
                           e_y: NDArray[np.float64]) -> NDArray[np.float64]:
    """Simulate ``u_c = K [r_z; e_y]`` (or ``K e_y``) from zero state.

    Parameters
    ----------
    K : ControllerMatrices
        ``m`` outputs; ``p`` or ``q + p`` inputs.
    r_z, e_y : ndarray, shape (n, q), (n, p)
        Its inputs.

    Returns
    -------
    ndarray, shape (n, m)
        The controller output.
    """
    w = e_y if K.B.shape[1] == e_y.shape[1] else np.hstack([r_z, e_y])
    x = np.zeros(K.A.shape[0])
    out = np.empty((w.shape[0], K.C.shape[0]))
    for k in range(w.shape[0]):
        out[k] = K.C @ x + K.D @ w[k]
        x = K.A @ x + K.B @ w[k]
    return out


def _residual(du: NDArray[np.float64], uc: NDArray[np.float64], start: int) -> NDArray:
    res = (du - uc)[start:]
    return np.max(np.abs(res - res.mean(axis=0)), axis=0) if res.size else np.zeros(du.shape[1])


def _check_names(rec: MimoSignalRecord, exp: ExpectedMimoRecord) -> None:
    for what, got, want in (("inputs", rec.input_names, exp.input_names),
                            ("measured outputs", rec.output_names, exp.output_names)):
        if got == want:
            continue
        how = ("the same channels in another order" if sorted(got) == sorted(want)
               else "other channels")
        raise DataError(f"{exp.file}: {what} are {list(got)} but the plan's are {list(want)} "
                        f"({how}); record the plan's channels in its order")


def _check_shape_and_references(rec: MimoSignalRecord, exp: ExpectedMimoRecord,
                                tol: RecordTolerance) -> None:
    if not math.isclose(rec.ts_s, exp.ts_s, rel_tol=tol.ts_rtol):
        raise DataError(f"{exp.file}: ts_s = {rec.ts_s:g} s but the plan's is {exp.ts_s:g} s")
    n_per = exp.r_u_period.shape[0]
    if rec.n_samples != n_per * exp.n_periods:
        raise DataError(f"{exp.file}: {rec.n_samples} samples, the plan asks for "
                        f"{n_per * exp.n_periods} ({exp.n_periods} periods of {n_per})")
    want = np.tile(exp.r_u_period, (exp.n_periods, 1))
    scale = float(np.max(np.abs(want)))
    for sig, names in (("r_z", rec.performance_names), ("r_y", rec.output_names)):
        peak = np.max(np.abs(getattr(rec, sig)), axis=0, initial=0.0)
        if np.any(peak > tol.rtol * scale):
            c = int(np.argmax(peak))
            raise DataError(f"{exp.file}: {sig} channel {names[c]!r} must be zero (the excitation "
                            f"is r_u), its peak is {peak[c]:.3g}; is a channel mislabelled?")
    lim = tol.rtol * scale + 0.5 * tol.u_resolution_a
    err = np.max(np.abs(rec.r_u - want), axis=0)
    names = exp.input_names
    for i in np.flatnonzero(err > lim):
        for j in range(want.shape[1]):
            if j != i and float(np.max(np.abs(rec.r_u[:, i] - want[:, j]))) <= lim:
                raise DataError(f"{exp.file}: r_u channels {names[i]!r} and {names[j]!r} look "
                                f"swapped: column {names[i]!r} holds the plan's {names[j]!r} "
                                "excitation")
        w = want[:, i]
        ratio = float(rec.r_u[:, i] @ w / (w @ w)) if w @ w > 0 else math.inf
        if math.isfinite(ratio) and float(np.max(np.abs(rec.r_u[:, i] - ratio * w))) <= 1e-3 * scale:
            raise DataError(f"{exp.file}: r_u channel {names[i]!r} is {ratio:.4g} x the planned "
                            "signal (a scaled channel or wrong unit; A expected)")
        raise DataError(f"{exp.file}: r_u channel {names[i]!r} differs from the plan's excitation "
                        f"by up to {err[i]:.3g} A; another experiment's file or a mislabelled "
                        "channel")


def _controller_hint(rec: MimoSignalRecord, K: ControllerMatrices, start: int,
                     lim: NDArray[np.float64]) -> str:
    du = rec.u - rec.r_u
    loose = 10 * lim + 1e-3 * np.max(np.abs(rec.u), axis=0)
    for i, j in itertools.combinations(range(rec.u.shape[1]), 2):
        perm = list(range(rec.u.shape[1]))
        perm[i], perm[j] = j, i
        uc = mimo_controller_output(K, rec.r_z, rec.r_y - rec.y)
        if np.all(_residual(rec.u[:, perm] - rec.r_u, uc, start) <= loose):
            return (f"inputs {rec.input_names[i]!r} and {rec.input_names[j]!r} look swapped "
                    "(exchanging the two u columns fits)")
    for i, j in itertools.combinations(range(rec.y.shape[1]), 2):
        perm = list(range(rec.y.shape[1]))
        perm[i], perm[j] = j, i
        uc = mimo_controller_output(K, rec.r_z, rec.r_y - rec.y[:, perm])
        if np.all(_residual(du, uc, start) <= loose):
            return (f"measured outputs {rec.output_names[i]!r} and {rec.output_names[j]!r} look "
                    "swapped (exchanging the two y columns fits)")
    uc = mimo_controller_output(K, rec.r_z, rec.r_y - rec.y)[start:]
    d = du[start:]
    d0, u0 = d - d.mean(axis=0), uc - uc.mean(axis=0)
    for i in range(d.shape[1]):
        den = float(u0[:, i] @ u0[:, i])
        a = float(d0[:, i] @ u0[:, i]) / den if den > 0 else math.inf
        if not math.isfinite(a) or abs(a - 1) <= 1e-3:
            continue
        if float(np.max(np.abs(d0[:, i] - a * u0[:, i]))) <= 1e-3 * float(np.max(np.abs(d0[:, i]))):
            return (f"u - r_u of input {rec.input_names[i]!r} is {a:.4g} x K(r_y - y): that input "
                    "or the output it feeds back is scaled (wrong unit? u in A, y in m)")
    return "the controller in the loop was not the planned one, or a channel is mislabelled"


def check_mimo_record(record: object, expected: ExpectedMimoRecord,
                      tol: RecordTolerance | None = None) -> RecordCheck:
    """Check a MIMO record against its plan (see the module docstring).

    Parameters
    ----------
    record : object
        The record (:func:`~inferctl.experiment.mimo_records.validate_mimo_record`).
    expected : ExpectedMimoRecord
        The plan.
    tol : RecordTolerance, optional
        Tolerances (default :class:`~inferctl.experiment.records_check.RecordTolerance`).

    Returns
    -------
    RecordCheck
        The largest controller residual over the inputs (A), its tolerance and the periodicity
        statistic per channel (keys ``"u:<name>"``, ``"y:<name>"``).

    Raises
    ------
    DataError
        Naming the file and the channels: other names or order, wrong rate or length, a swapped
        or scaled excitation, ``u`` not the controller's (with a hint at swapped or scaled
        channels), an output that does not repeat.
    """
    tol = RecordTolerance() if tol is None else tol
    rec = validate_mimo_record(record, name=expected.file)
    _check_names(rec, expected)
    _check_shape_and_references(rec, expected, tol)
    period = expected.r_u_period.shape[0]
    start = expected.n_transient * period
    res_max: float | None = None
    tol_max: float | None = None
    K = expected.controller
    if K is not None:
        uc = mimo_controller_output(K, rec.r_z, rec.r_y - rec.y)
        res = _residual(rec.u - rec.r_u, uc, start)
        lim = 0.5 * tol.u_resolution_a + tol.rtol * np.max(np.abs(rec.u), axis=0)
        if np.any(~(res <= lim)):
            i = int(np.argmax(res / np.maximum(lim, 1e-300)))
            raise DataError(f"{expected.file}: input {rec.input_names[i]!r} is not K(r_y - y) + "
                            f"r_u for the plan's controller: residual {res[i]:.3g} A, tolerance "
                            f"{lim[i]:.3g} A; " + _controller_hint(rec, K, start, lim))
        res_max, tol_max = float(res.max()), float(lim.max())
    stats = {f"u:{n}": periodicity_statistic(rec.u[:, i], period, expected.n_transient)
             for i, n in enumerate(rec.input_names)}
    stats |= {f"y:{n}": periodicity_statistic(rec.y[:, i], period, expected.n_transient)
              for i, n in enumerate(rec.output_names)}
    for n in rec.output_names:
        worst = float(np.max(stats[f"y:{n}"][expected.n_transient:], initial=0.0))
        if not worst <= tol.max_periodicity:
            raise DataError(f"{expected.file}: measured output {n!r} does not repeat with the "
                            f"period ({period} samples): deviation {worst:.3g} of its rms (limit "
                            f"{tol.max_periodicity}); not in steady state or not the plan's "
                            "excitation")
    return RecordCheck(expected.file, res_max, tol_max, stats)
