"""Grading controllers on a plant other than their design model (thesis Ch. 5, Table 5.1).

The thesis grades each controller on the model it was designed for; on the digital twin the
same criteria can also be evaluated on the plant's exact frequency response, refined near
the peaks (:func:`refined_criterion`), and the closed loop can be run (:func:`step_on_twin`).
Frequencies are in rad/s.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import cast

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.criteria import J4, J9, closed_loop_rz
from inferctl.design.nominal import StepMetrics, StepResponse, step_metrics
from inferctl.design.tracking import low_frequency_grid_rad_s
from inferctl.design.weights import Weights, discretize
from inferctl.experiment.truth import Truth
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.ssops import is_stable
from inferctl.lti.timebase import Continuous, timebase_of

__all__ = [
    "ClosedLoopResponses",
    "StepRun",
    "closed_loop_responses",
    "criteria_on_frd",
    "refined_criterion",
    "rms_step_difference",
    "stable_on_twin",
    "step_on_twin",
    "step_run_from_response",
    "to_sampling_time",
]

#: ``criterion(G_frd) -> sigma_max per frequency``.
GridCriterion = Callable[[FrequencyResponse], NDArray[np.float64]]
#: ``evaluate(omega_rad_s) -> FrequencyResponse`` of the plant at any frequencies.
PlantEvaluator = Callable[[NDArray[np.float64]], FrequencyResponse]


@dataclass(frozen=True, eq=False)
class StepRun:
    """A step of ``r_z`` (Fig. 5.4/5.5) simulated on a model or run on the twin.

    Attributes
    ----------
    t_s, r_z, z, y, u : ndarray
        Time (s), reference (m), performance and measured outputs (m), plant input (A);
        empty when the loop is unstable.
    metrics_z, metrics_y : StepMetrics or None
        Overshoot and settling time (``None`` for an unstable loop).
    stable : bool
        False when the loop is unstable on that plant (then nothing is simulated).
    """

    t_s: NDArray[np.float64]
    r_z: NDArray[np.float64]
    z: NDArray[np.float64]
    y: NDArray[np.float64]
    u: NDArray[np.float64]
    metrics_z: StepMetrics | None
    metrics_y: StepMetrics | None
    stable: bool


def step_run_from_response(resp: StepResponse) -> StepRun:
    """Wrap a simulated :class:`~inferctl.design.nominal.StepResponse` of a stable model loop.

    Parameters
    ----------
    resp : StepResponse
        From :func:`~inferctl.design.nominal.step_responses`.

    Returns
    -------
    StepRun
        The same data with ``stable=True``.
    """
    return StepRun(resp.t_s, resp.r_z, resp.z, resp.y, resp.u, resp.metrics_z, resp.metrics_y,
                   stable=True)


def to_sampling_time(K: control.StateSpace, ts_s: float) -> control.StateSpace:
    """Return the controller at sampling time ``ts_s`` (Tustin of a continuous one, else as is).

    Parameters
    ----------
    K : control.StateSpace
        Continuous or discrete controller.
    ts_s : float
        Sampling time in s.

    Returns
    -------
    control.StateSpace
        The discrete controller with the input and output labels of ``K``.
    """
    if isinstance(timebase_of(K), Continuous):
        Kd = control.ss(discretize(K, ts_s))
        return control.ss(Kd.A, Kd.B, Kd.C, Kd.D, ts_s, inputs=K.input_labels,
                          outputs=K.output_labels)
    return K


def refined_criterion(criterion: GridCriterion, truth: FrequencyResponse, evaluate: PlantEvaluator,
                      *, n_peaks: int = 3, n_fine: int = 48) -> float:
    """Refine a grid criterion near its peaks where the plant can be evaluated anywhere.

    Around the ``n_peaks`` largest local maxima of ``criterion(truth)`` the criterion is
    evaluated again on ``n_fine`` log-spaced points between the neighbouring grid
    frequencies, so that a lightly damped peak between two grid points is not missed.
    Measured data allow no such refinement; there the grid maximum is the answer.

    Parameters
    ----------
    criterion : callable
        ``criterion(G) -> sigma_max`` per frequency of a frequency response ``G``.
    truth : FrequencyResponse
        The plant on the coarse grid.
    evaluate : callable
        ``evaluate(omega_rad_s) -> FrequencyResponse`` of the plant at any frequencies.
    n_peaks : int
        Number of local maxima refined.
    n_fine : int
        Points per refined interval.

    Returns
    -------
    float
        The largest value found (never below the grid maximum).

    Examples
    --------
    >>> import control, numpy as np
    >>> G = control.tf([1.0], [1.0, 0.02, 1.0])           # peak 1/(2 zeta) = 50 at 1 rad/s
    >>> ev = lambda om: FrequencyResponse.from_system(G, om)
    >>> crit = lambda frd: np.abs(frd.data[:, 0, 0])
    >>> grid = np.array([0.5, 0.9, 1.1, 2.0])
    >>> round(refined_criterion(crit, ev(grid), ev, n_fine=2001), 2)
    50.0
    """
    sig = criterion(truth)
    om = truth.omega_rad_s
    inner = np.flatnonzero((sig[1:-1] >= sig[:-2]) & (sig[1:-1] >= sig[2:])) + 1
    peaks = inner[np.argsort(sig[inner])[::-1][:n_peaks]] if inner.size else np.array([int(np.argmax(sig))])
    best = float(np.max(sig))
    for k in peaks:
        lo, hi = om[max(k - 1, 0)], om[min(k + 1, om.size - 1)]
        fine = np.geomspace(lo, hi, n_fine)
        best = max(best, float(np.max(criterion(evaluate(fine)))))
    return best


def criteria_on_frd(truth: FrequencyResponse, controllers: Mapping[str, control.StateSpace],
                    weights: Weights, evaluate: PlantEvaluator | None = None
                    ) -> dict[str, dict[str, float | None]]:
    """J4 and J9 (eq. 3.5, 3.14) of each controller on frequency-response data.

    Parameters
    ----------
    truth : FrequencyResponse
        Plant ``[Gz; Gy]`` on a grid (e.g. the twin's exact FRF).
    controllers : mapping
        ``{name: K}``, discrete at the data's rate; SISO ``K`` (then J4 is computed too) or
        1x2 ``[K1 K2]``.
    weights : Weights
        Weights of Sec. 4.5.2.
    evaluate : callable, optional
        The plant at any frequencies; with it the values are refined near the peaks
        (:func:`refined_criterion`).

    Returns
    -------
    dict
        ``{name: {"J4": value or None, "J9": value}}``.
    """
    out: dict[str, dict[str, float | None]] = {}
    for name, K in controllers.items():
        def c9(G: FrequencyResponse, K: control.StateSpace = K) -> NDArray[np.float64]:
            return J9(G, K, weights).sigma_max

        def c4(G: FrequencyResponse, K: control.StateSpace = K) -> NDArray[np.float64]:
            return J4(G, K, weights).sigma_max

        if evaluate is None:
            j9, j4 = float(np.max(c9(truth))), float(np.max(c4(truth))) if K.ninputs == 1 else None
        else:
            j9 = refined_criterion(c9, truth, evaluate)
            j4 = refined_criterion(c4, truth, evaluate) if K.ninputs == 1 else None
            low = low_frequency_grid_rad_s(weights.tracking, float(truth.omega_rad_s[0]) / (2 * np.pi))
            if low.size:  # the tracking criterion's weight W_r peaks below the grid (at DC)
                j9 = max(j9, float(np.max(c9(evaluate(low)))))
        out[name] = {"J4": j4, "J9": j9}
    return out


def stable_on_twin(twin: Truth, K: control.StateSpace) -> bool:
    """Return True if ``K`` stabilizes the twin's exact linear model (Def. 3.1).

    Parameters
    ----------
    twin : Truth
        The plant's known dynamics (the twin's, :class:`~inferctl.experiment.truth.Truth`).
    K : control.StateSpace
        Discrete controller at the twin's rate (SISO or ``[K1 K2]``).

    Returns
    -------
    bool
        Internal stability of the linear closed loop.
    """
    return is_stable(twin.linear_closed_loop(K))


def step_on_twin(twin: Truth, K: control.StateSpace, *, step_m: float, t_step_s: float,
                 t_end_s: float, seed: int, stable: bool | None = None) -> StepRun:
    """Step of ``r_z`` on the twin (Fig. 5.5); an unstable loop is reported, not simulated.

    Parameters
    ----------
    twin : Truth
        The plant with known dynamics (the twin: noise, quantization and nonlinearity included).
    K : control.StateSpace
        Discrete controller at the twin's rate.
    step_m, t_step_s, t_end_s : float
        Step height (m), step time (s) and simulated time (s).
    seed : int
        Noise seed.
    stable : bool, optional
        The result of :func:`stable_on_twin` when the caller has it already.

    Returns
    -------
    StepRun
        The measured response and its metrics.
    """
    if stable is None:
        stable = stable_on_twin(twin, K)
    if not stable:
        e = np.empty(0)
        return StepRun(e, e, e, e, e, None, None, stable=False)
    n = round(t_end_s / twin.ts_s) + 1
    t = np.asarray(np.arange(n) * twin.ts_s, dtype=float)
    r = np.where(t >= t_step_s - 1e-12, step_m, 0.0)
    if K.ninputs == 1:
        rec = twin.run_closed_loop(K, r_y=r, seed=seed)
    else:
        rec = twin.run_closed_loop(K, r_z=r, seed=seed)
    mz = step_metrics(t, rec.z, step_m=step_m, t_step_s=t_step_s)
    my = step_metrics(t, rec.y, step_m=step_m, t_step_s=t_step_s)
    return StepRun(t, r, rec.z, rec.y, rec.u, mz, my, stable=True)


def rms_step_difference(a: StepRun, b: StepRun, step_m: float) -> dict[str, float | None]:
    """RMS difference of z and y between two step runs, relative to the step (Fig. 5.4 vs 5.5).

    Parameters
    ----------
    a, b : StepRun
        Two runs on the same time grid.
    step_m : float
        Step height (m).

    Returns
    -------
    dict
        ``{"z": ..., "y": ...}``; ``None`` values if a run is unstable or the grids differ.
    """
    if not (a.stable and b.stable) or a.z.size != b.z.size:
        return {"z": None, "y": None}
    return {
        "z": float(np.sqrt(np.mean((a.z - b.z) ** 2)) / step_m),
        "y": float(np.sqrt(np.mean((a.y - b.y) ** 2)) / step_m),
    }


@dataclass(frozen=True, eq=False)
class ClosedLoopResponses:
    """Closed loops ``r_z -> [z; y]`` of a set of controllers (Fig. 4.10, 5.2).

    Attributes
    ----------
    omega_rad_s : ndarray
        The grid (rad/s).
    model : dict of FrequencyResponse
        ``r_z -> [z; y]`` on the design model, per controller.
    truth_rz_z_mag : dict of ndarray
        ``|r_z -> z|`` with the plant's exact FRF, interpolated (log-log) onto the grid.
    controllers : dict of FrequencyResponse
        The (discrete) controllers' own responses on the grid.
    """

    omega_rad_s: NDArray[np.float64]
    model: dict[str, FrequencyResponse]
    truth_rz_z_mag: dict[str, NDArray[np.float64]]
    controllers: dict[str, FrequencyResponse]


def closed_loop_responses(G: control.StateSpace, truth: FrequencyResponse | None,
                          model_controllers: Mapping[str, control.StateSpace],
                          discrete_controllers: Mapping[str, control.StateSpace],
                          omega_rad_s: NDArray[np.float64]) -> ClosedLoopResponses:
    """Closed-loop ``r_z -> [z; y]`` on the model and on the truth, and the controllers' FRFs.

    Parameters
    ----------
    G : control.StateSpace
        Design model ``u -> [z, y]``.
    truth : FrequencyResponse or None
        The plant's exact FRF (any grid); ``None`` for a plant without truth (no
        ``truth_rz_z_mag``).
    model_controllers : mapping
        Controllers in ``G``'s time base.
    discrete_controllers : mapping
        The same controllers at the plant's sampling rate (same names).
    omega_rad_s : ndarray
        Grid (rad/s) of the returned responses.

    Returns
    -------
    ClosedLoopResponses
        The responses per controller name.
    """
    om = np.asarray(omega_rad_s, dtype=float)
    model, truth_mag, ctrl = {}, {}, {}
    for name, Kd in discrete_controllers.items():
        cl_m = closed_loop_rz(G, model_controllers[name])
        model[name] = FrequencyResponse.from_system(cl_m, om)
        if truth is not None:
            cl_t = cast(FrequencyResponse, closed_loop_rz(truth, Kd))  # FRF data in, FRF data out
            truth_mag[name] = np.interp(np.log(om), np.log(truth.omega_rad_s),
                                        np.abs(cl_t.data[:, 0, 0]))
        ctrl[name] = FrequencyResponse.from_system(Kd, om)
    return ClosedLoopResponses(om, model, truth_mag, ctrl)
