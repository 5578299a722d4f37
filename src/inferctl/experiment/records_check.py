"""Consistency checks of recorded closed-loop experiments against their plan (Sec. 2.2.3, 6.2.2).

A record from a real target can be wrong in ways that a frequency-response estimate does not
show: channels swapped or mislabelled, a channel in the wrong unit (scaled), the wrong
excitation file, a wrong sampling time, a truncated file, or a loop that was not in steady
state.  :func:`check_record` tests a record against what the plan said it must be:

* sampling time and length (``n_periods`` periods of ``period_samples`` samples);
* the references: ``r_u`` equals the planned excitation, ``r_z = r_y = 0``;
* the controller: on the steady-state periods, ``u - r_u`` equals the planned controller
  driven by the recorded signals, ``u_c = K [r_z; e_y]`` with ``e_y = r_y - y`` (thesis
  Fig. 3.9, ``u = K1 r_z + K2 e_y + r_u``), up to a constant (the unknown initial state of the
  integrator) and a tolerance ``0.5 u_resolution_a + rtol max|u|`` (the resolution of the
  recorded ``u`` and the relative precision of the logging);
* periodicity: the deviation of each steady-state period from the mean period is small
  against the periodic part (the periodicity statistic, one value per period and channel,
  is returned for the report's figure).

Each failure raises :class:`~inferctl.errors.DataError` naming the file and the channel and,
where it can tell, the likely cause (a swapped or scaled channel).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.experiment.protocol import Plant, Record, RecordedPlant, validate_record

__all__ = ["ControllerMatrices", "ExpectedRecord", "RecordCheck", "RecordTolerance",
           "check_loop_controller", "check_record", "controller_output",
           "loop_controller_residual", "periodicity_statistic"]


@dataclass(frozen=True, eq=False)
class ControllerMatrices:
    """A discrete controller ``x[k+1] = A x + B w``, ``u_c = C x + D w`` (inputs ``[r_z, e_y]`` or ``[e_y]``).

    Attributes
    ----------
    A, B, C, D : ndarray
        State-space matrices; one output.
    ts_s : float
        Sampling time (s).
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    ts_s: float

    def statespace(self) -> control.StateSpace:
        """Return the controller as a discrete ``control.StateSpace`` (time step ``ts_s``, s)."""
        return control.ss(self.A, self.B, self.C, self.D, self.ts_s)


@dataclass(frozen=True)
class RecordTolerance:
    """Tolerances of :func:`check_record`.

    Attributes
    ----------
    u_resolution_a : float
        Resolution of the recorded ``u`` (A; DAC or logging quantization; 0 for floats).
    rtol : float
        Relative precision of the logged signals (1e-6 covers single-precision logging).
    ts_rtol : float
        Relative tolerance on the sampling time.
    max_periodicity : float
        Largest allowed ratio of the rms period-to-period deviation to the rms of the periodic
        part of ``y`` (about ``10^(-SNR/20)``; 0.3 is an SNR of about 10 dB).
    """

    u_resolution_a: float = 0.0
    rtol: float = 1e-6
    ts_rtol: float = 1e-6
    max_periodicity: float = 0.3


@dataclass(frozen=True, eq=False)
class ExpectedRecord:
    """What the plan says a record must be.

    Attributes
    ----------
    file : str
        The file name (used in every error message).
    ts_s : float
        Sampling time (s).
    r_u_period : ndarray
        One period of the planned excitation ``r_u`` (A).
    n_periods, n_transient : int
        Periods applied, and transient periods not checked for steady state.
    controller : ControllerMatrices or None
        The controller that ran (``None``: not checked).
    """

    file: str
    ts_s: float
    r_u_period: NDArray[np.float64]
    n_periods: int
    n_transient: int
    controller: ControllerMatrices | None = None


@dataclass(frozen=True, eq=False)
class RecordCheck:
    """The result of a passed :func:`check_record`.

    Attributes
    ----------
    file : str
        The file.
    controller_residual_a : float or None
        Largest ``|u - r_u - K e|`` on the steady-state periods (A), after the constant.
    controller_tolerance_a : float or None
        The tolerance it was held to.
    periodicity : dict
        ``{channel: ndarray (n_periods,)}``: rms deviation of each period from the mean of the
        steady-state periods over the rms of that mean (for ``u, y, z``).
    """

    file: str
    controller_residual_a: float | None
    controller_tolerance_a: float | None
    periodicity: dict[str, NDArray[np.float64]] = field(default_factory=dict)


def controller_output(K: ControllerMatrices, r_z: NDArray[np.float64],
                      e_y: NDArray[np.float64]) -> NDArray[np.float64]:
    """Simulate ``u_c = K [r_z; e_y]`` from zero state (a one-input ``K`` sees ``r_z + e_y``).

    Parameters
    ----------
    K : ControllerMatrices
        The controller.
    r_z, e_y : ndarray, shape (n,)
        Its inputs.

    Returns
    -------
    ndarray, shape (n,)
        The controller output.
    """
    w = np.vstack([r_z, e_y]) if K.B.shape[1] == 2 else (r_z + e_y)[None, :]
    n = w.shape[1]
    x = np.zeros(K.A.shape[0])
    out = np.empty(n)
    c, d = K.C.reshape(-1), K.D.reshape(-1)
    for k in range(n):
        wk = w[:, k]
        out[k] = c @ x + d @ wk
        x = K.A @ x + K.B @ wk
    return out


def observer_output(K: ControllerMatrices, r_z: NDArray[np.float64], e_y: NDArray[np.float64],
                    u_c: NDArray[np.float64]) -> NDArray[np.float64]:
    """Predict ``u_c = K [r_z; e_y]`` with a stable observer of ``K``'s state driven by the record.

    ``x+ = (A - L C) x + (B - L D) w + L u_c``, ``u_c_hat = C x + D w``, with the Kalman gain
    ``L`` of ``(A, C)`` (unit noise weights), so ``A - L C`` is stable for any detectable ``K``,
    stable or not: ``u_c - u_c_hat`` decays to zero exactly when the recorded ``u_c`` is ``K``'s
    output (the residual of the stable left factors ``V u_c - U w``, ``K = V^{-1} U``).

    Parameters
    ----------
    K : ControllerMatrices
        The controller.
    r_z, e_y : ndarray, shape (n,)
        Its inputs.
    u_c : ndarray, shape (n,)
        The recorded controller output (``u - r_u``).

    Returns
    -------
    ndarray, shape (n,)
        The predicted controller output.
    """
    from scipy.linalg import solve_discrete_are  # noqa: PLC0415 - only for unstable controllers

    w = np.vstack([r_z, e_y]) if K.B.shape[1] == 2 else (r_z + e_y)[None, :]
    A, B, C, D = K.A, K.B, K.C.reshape(1, -1), K.D.reshape(1, -1)
    P = solve_discrete_are(A.T, C.T, np.eye(A.shape[0]), np.eye(1))
    L = (A @ P @ C.T / float((C @ P @ C.T)[0, 0] + 1.0)).reshape(-1)
    Ao, Bo = A - np.outer(L, C), B - np.outer(L, D)
    c, d = C.reshape(-1), D.reshape(-1)
    x = np.zeros(A.shape[0])
    out = np.empty(w.shape[1])
    for k in range(w.shape[1]):
        wk = w[:, k]
        out[k] = c @ x + d @ wk
        x = Ao @ x + Bo @ wk + L * u_c[k]
    return out


def _recorded_controller_output(K: ControllerMatrices, rec: Record) -> NDArray[np.float64]:
    """``K [r_z; e_y]`` of a record: simulated, or by the observer for an unstable ``K``."""
    if K.A.size and float(np.max(np.abs(np.linalg.eigvals(K.A)))) > 1.0 + 1e-9:
        # an open-loop unstable controller (a D-K design in the loop, issue 21): simulating it
        # from the record diverges with the rounding; predict u_c with an observer instead
        return observer_output(K, rec.r_z, rec.r_y - rec.y, rec.u - rec.r_u)
    return controller_output(K, rec.r_z, rec.r_y - rec.y)


def periodicity_statistic(x: NDArray[np.float64], period: int, n_transient: int) -> NDArray[np.float64]:
    """Rms deviation of each period from the steady-state mean period, over the rms of that mean.

    Parameters
    ----------
    x : ndarray
        A signal of a whole number of periods.
    period : int
        Samples per period.
    n_transient : int
        Leading periods left out of the mean.

    Returns
    -------
    ndarray, shape (n_periods,)
        The statistic per period (small for a periodic signal: about the noise-to-signal ratio).
    """
    p = x.reshape(-1, period)
    mean = p[n_transient:].mean(axis=0)
    scale = float(np.sqrt(np.mean((mean - mean.mean()) ** 2)))
    dev = np.sqrt(np.mean((p - mean) ** 2, axis=1))
    return np.asarray(dev / scale if scale > 0 else np.full(dev.shape, np.inf), dtype=float)


def _check_shape(rec: Record, exp: ExpectedRecord, tol: RecordTolerance) -> None:
    if not math.isclose(rec.ts_s, exp.ts_s, rel_tol=tol.ts_rtol):
        raise DataError(f"{exp.file}: sampling time ts_s = {rec.ts_s:g} s but the plan's is "
                        f"{exp.ts_s:g} s; record at the plan's rate")
    period = exp.r_u_period.size
    n_want = period * exp.n_periods
    n = rec.u.size
    if n != n_want:
        raise DataError(f"{exp.file}: {n} samples, the plan asks for {n_want} ({exp.n_periods} "
                        f"periods of {period} samples); the record is "
                        f"{'truncated' if n < n_want else 'too long'}")


def _check_references(rec: Record, exp: ExpectedRecord, tol: RecordTolerance) -> None:
    want = np.tile(exp.r_u_period, exp.n_periods)
    scale = float(np.max(np.abs(want)))
    for name in ("r_z", "r_y"):
        peak = float(np.max(np.abs(getattr(rec, name))))
        if peak > tol.rtol * scale:
            raise DataError(f"{exp.file}: channel {name} must be zero in this experiment "
                            f"(the excitation is r_u), its peak is {peak:.3g}; is a channel "
                            "mislabelled?")
    err = float(np.max(np.abs(rec.r_u - want)))
    if err > tol.rtol * scale + 0.5 * tol.u_resolution_a:
        ratio = float(rec.r_u @ want / (want @ want))
        hint = (f"r_u is {ratio:.4g} x the planned signal (a scaled channel or wrong unit; A "
                "expected)" if abs(ratio - 1) > 1e-3 and
                float(np.max(np.abs(rec.r_u - ratio * want))) <= 1e-3 * scale else
                "it is not the planned excitation (another experiment's file, or a mislabelled "
                "channel)")
        raise DataError(f"{exp.file}: channel r_u differs from the plan's excitation by up to "
                        f"{err:.3g} A ({err / scale:.3g} of its peak): {hint}")


def _residual(rec_u: NDArray[np.float64], r_u: NDArray[np.float64], uc: NDArray[np.float64],
              start: int) -> float:
    res = (rec_u - r_u - uc)[start:]
    return float(np.max(np.abs(res - res.mean()))) if res.size else 0.0


def _swap_hint(rec: Record, exp: ExpectedRecord, K: ControllerMatrices, start: int,
               tol_a: float) -> str:
    chans = {"u": rec.u, "y": rec.y, "z": rec.z}
    for perm in itertools.permutations(("u", "y", "z")):
        if perm == ("u", "y", "z"):
            continue
        u, y = chans[perm[0]], chans[perm[1]]
        uc = controller_output(K, rec.r_z, rec.r_y - y)
        if _residual(u, rec.r_u, uc, start) <= tol_a * 10 + 1e-3 * float(np.max(np.abs(u))):
            swapped = [f"{a}<-{b}" for a, b in zip(("u", "y", "z"), perm, strict=True) if a != b]
            return f"the channels look swapped or mislabelled ({', '.join(swapped)} fits)"
    uc = controller_output(K, rec.r_z, rec.r_y - rec.y)[start:]
    du = (rec.u - rec.r_u)[start:]
    uc0, du0 = uc - uc.mean(), du - du.mean()
    a = float(du0 @ uc0 / (uc0 @ uc0)) if uc0 @ uc0 > 0 else math.inf
    if math.isfinite(a) and float(np.max(np.abs(du0 - a * uc0))) <= 1e-3 * float(np.max(np.abs(du0))):
        return (f"u - r_u is {a:.4g} x K(r_y - y): channel u or y is scaled (wrong unit? u in A, "
                "y in m)")
    return "the controller in the loop was not the planned one, or a channel is mislabelled"


def _check_controller(rec: Record, exp: ExpectedRecord,
                      tol: RecordTolerance) -> tuple[float | None, float | None]:
    K = exp.controller
    if K is None:
        return None, None
    if not math.isclose(K.ts_s, exp.ts_s, rel_tol=tol.ts_rtol):
        raise DataError(f"{exp.file}: the planned controller has ts_s = {K.ts_s:g} s, the record "
                        f"{exp.ts_s:g} s")
    start = exp.n_transient * exp.r_u_period.size
    uc = _recorded_controller_output(K, rec)
    res = _residual(rec.u, rec.r_u, uc, start)
    tol_a = 0.5 * tol.u_resolution_a + tol.rtol * float(np.max(np.abs(rec.u)))
    if not res <= tol_a:
        raise DataError(
            f"{exp.file}: channel u is not K(r_y - y) + r_u for the plan's controller: residual "
            f"{res:.3g} A on the steady-state periods, tolerance {tol_a:.3g} A; "
            + _swap_hint(rec, exp, K, start, tol_a))
    return res, tol_a


def check_record(record: Record, expected: ExpectedRecord,
                 tol: RecordTolerance | None = None) -> RecordCheck:
    """Check a record against its plan (sampling time, length, references, controller, periods).

    Parameters
    ----------
    record : Record
        The loaded record.
    expected : ExpectedRecord
        What the plan says (file name for messages, excitation, periods, controller).
    tol : RecordTolerance, optional
        Tolerances (default :class:`RecordTolerance`).

    Returns
    -------
    RecordCheck
        The controller residual and the periodicity statistic per channel.

    Raises
    ------
    DataError
        Naming the file and the channel: wrong sampling time or length, references not the
        plan's, ``u`` not consistent with the controller (with a hint at swapped or scaled
        channels), or a record that does not repeat.
    """
    tol = RecordTolerance() if tol is None else tol
    rec = validate_record(record, name=expected.file)
    _check_shape(rec, expected, tol)
    _check_references(rec, expected, tol)
    res, tol_a = _check_controller(rec, expected, tol)
    period = expected.r_u_period.size
    stats = {k: periodicity_statistic(getattr(rec, k), period, expected.n_transient)
             for k in ("u", "y", "z")}
    worst = float(np.max(stats["y"][expected.n_transient:], initial=0.0))
    if not worst <= tol.max_periodicity:
        k = int(np.argmax(stats["y"][expected.n_transient:])) + expected.n_transient
        raise DataError(f"{expected.file}: channel y does not repeat with the period "
                        f"({period} samples): period {k} deviates from the mean period by "
                        f"{worst:.3g} of its rms (limit {tol.max_periodicity}); the loop was not in "
                        "steady state, or the record is not of the planned excitation")
    return RecordCheck(expected.file, res, tol_a, stats)


def loop_controller_residual(record: Record, K: Any, *, period: int,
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
        The discrete controller (``A, B, C, D``, ``dt``).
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
    uc = _recorded_controller_output(km, record)
    res = (record.u - record.r_u - uc)[n_transient * period:]
    return float(np.max(np.abs(res - res.mean()))) if res.size else 0.0


def check_loop_controller(plant: Plant, K: Any, *, n_transient: int) -> None:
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
    if not isinstance(plant, RecordedPlant):
        return
    for name, chk in plant.checks.items():
        if not (name == "identification" or name.startswith("identification_")):
            continue
        n_per = np.asarray(chk.periodicity.get("u", ())).size
        if chk.controller_tolerance_a is None or n_per == 0:
            continue
        rec = plant.record(name)
        res = loop_controller_residual(rec, K, period=rec.u.size // n_per, n_transient=n_transient)
        if not res <= chk.controller_tolerance_a:
            raise DataError(
                f"{chk.file}: the record was not made with the K_exp of this run (|u - r_u - "
                f"K_exp e| up to {res:.3g} A, tolerance {chk.controller_tolerance_a:.3g} A): the "
                "plan's K_exp was given by the user, not tuned on the pilot; run on the plan "
                "folder (run_pipeline(cfg, out, plant=DIR), inferctl run --plant recorded --data "
                "DIR) or pass kexp=planned_kexp(DIR)")
