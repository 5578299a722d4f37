"""Nominal controllers ``K4_NP`` and ``K9_NP`` (thesis Ch. 5, Sec. 4.5.2) and their step responses.

:func:`design_nominal` synthesizes the H-infinity optimal shaped controllers of the
four-block problem (eq. 3.2, 3.4) and of the nine-block inferential problem (eq. 3.12-3.14)
with :func:`inferctl.design.hinfsyn.hinfsyn`, returns the final controllers ``K = W1 K_s``
(Sec. 4.5.1) and the table of criteria (Table 5.1).  :func:`step_responses` simulates a
step of ``r_z`` (Fig. 3.6, 4.11, 5.4) and reports overshoot and 2 % settling time.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import control
import numpy as np
from numpy.typing import NDArray

from inferctl._checks import as_positive_float
from inferctl.design.criteria import J4, J9
from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.names import ControllerName as Ctrl
from inferctl.design.problems import (
    final_controller,
    four_block_plant,
    inferential_loop,
    nine_block_plant,
    standard_controller,
    synthesis_form,
    tracking_kappa,
)
from inferctl.design.weights import Weights
from inferctl.errors import DataError, ShapeError
from inferctl.lti.timebase import Continuous, Discrete, same_timebase, timebase_of

__all__ = ["NominalDesign", "StepMetrics", "StepResponse", "design_nominal", "step_metrics", "step_responses"]


@dataclass(frozen=True, eq=False)
class NominalDesign:
    """Result of :func:`design_nominal`.

    Attributes
    ----------
    K4, K9 : control.StateSpace
        Final controllers ``W1 K_s`` in the time base of ``G``; ``K4`` is SISO (input
        ``e_y``), ``K9`` is 1x2 with inputs ``[r_z, e_y]``.
    K4_s, K9_s : control.StateSpace
        Shaped controllers returned by synthesis.
    gamma4, gamma9 : float
        Achieved H-infinity norms of the four- and nine-block problems.
    synthesis4, synthesis9 : object
        The :class:`~inferctl.design.hinfsyn.HinfSynthesisResult` objects.
    J_table : dict
        ``{controller_name: {"J4": value or None, "J9": value}}`` (Table 5.1); ``J4`` is
        ``None`` for 1x2 controllers, for which the four-block problem is undefined.
    weights : Weights
    """

    K4: control.StateSpace
    K9: control.StateSpace
    K4_s: control.StateSpace
    K9_s: control.StateSpace
    gamma4: float
    gamma9: float
    synthesis4: object
    synthesis9: object
    J_table: dict[str, dict[str, float | None]]
    weights: Weights = field(repr=False)

    @property
    def improvement(self) -> float:
        """``J9(K4_NP) / J9(K9_NP)`` (thesis: 4.16, Sec. 5.1)."""
        return float(self.J_table[Ctrl.K4_NP]["J9"] / self.J_table[Ctrl.K9_NP]["J9"])  # type: ignore[operator]


def design_nominal(
    G: control.StateSpace,
    weights: Weights,
    *,
    gamma_rel_tol: float = 1e-4,
    extra_controllers: Mapping[str, control.LTI] | None = None,
) -> NominalDesign:
    """Synthesize ``K4_NP`` and ``K9_NP`` for the model ``G = [Gz; Gy]`` (Ch. 5).

    Parameters
    ----------
    G : control.StateSpace
        2x1 model ``u -> [z, y]`` (continuous or discrete).
    weights : Weights
        Weights of Sec. 4.5.2 (set the ``W1`` gain with :meth:`Weights.for_plant`).
    gamma_rel_tol : float
        Relative tolerance of the gamma bisection of ``hinfsyn``.
    extra_controllers : mapping, optional
        Further final controllers (e.g. ``{"K_exp": K}``) to evaluate in the J table; their
        shaped form ``W1^{-1} K`` is formed by pole-zero cancellation
        (:func:`~inferctl.design.problems.shaped_controller`).

    Returns
    -------
    NominalDesign
        The controllers, the gammas and the J table (Table 5.1).

    Examples
    --------
    >>> import control
    >>> from inferctl.design.weights import Weights
    >>> G = control.ss([[0.0, 1.0], [-100.0, -0.2]], [[0.0], [1.0]],   # Gz = Gy = 1/(s^2 + 0.2 s + 100)
    ...                [[1.0, 0.0], [1.0, 0.0]], [[0.0], [0.0]])
    >>> d = design_nominal(G, Weights().for_plant(G[1, 0], bandwidth_hz=0.5))
    >>> d.K4.ninputs, d.K9.ninputs, d.J_table["K9_NP"]["J9"] <= d.J_table["K4_NP"]["J9"]
    (1, 2, True)
    """
    tb = timebase_of(G)
    P4 = four_block_plant(G, weights)
    P9 = nine_block_plant(G, weights)
    r4 = hinfsyn(P4, gamma_rel_tol=gamma_rel_tol)
    # tracking criterion: synthesis on the transformed measurements (exact DC tracking)
    P9_syn, T = synthesis_form(P9, weights, tracking_kappa(weights, G))
    r9 = hinfsyn(P9_syn, gamma_rel_tol=gamma_rel_tol)
    K4_s, K9_s = r4.controller, standard_controller(r9.controller, T)
    K4 = final_controller(K4_s, weights, tb)
    K9 = final_controller(K9_s, weights, tb)
    K4 = control.ss(K4.A, K4.B, K4.C, K4.D, K4.dt, inputs=["e_y"], outputs=["u_c"])
    K9 = control.ss(K9.A, K9.B, K9.C, K9.D, K9.dt, inputs=["r_z", "e_y"], outputs=["u_c"])
    table: dict[str, dict[str, float | None]] = {}
    for name, K in (extra_controllers or {}).items():
        siso = K.ninputs == 1
        table[name] = {
            "J4": J4(G, K, weights).value if siso else None,
            "J9": J9(G, K, weights).value,
        }
    table[Ctrl.K4_NP] = {
        "J4": J4(G, None, weights, K_s=K4_s).value,
        "J9": J9(G, None, weights, K_s=K4_s).value,
    }
    table[Ctrl.K9_NP] = {"J4": None, "J9": J9(G, None, weights, K_s=K9_s).value}
    return NominalDesign(
        K4, K9, K4_s, K9_s, float(r4.gamma), float(r9.gamma), r4, r9, table, weights
    )


# ---------------------------------------------------------------------- step responses
@dataclass(frozen=True)
class StepMetrics:
    """Step-response figures relative to the reference step (Fig. 4.11, 5.4).

    Attributes
    ----------
    overshoot_pct : float
        ``(peak - target) / step * 100`` (0 if the response never exceeds the target).
    settling_time_s : float
        Time after the step from which the response stays within 2 % of the step around
        the target (``inf`` if it is still outside at the end of the simulation).
    peak_m : float
        Largest value (for a positive step) after the step.
    final_m : float
        Value at the end of the simulation.
    steady_state_error_m : float
        ``final_m - target``.
    """

    overshoot_pct: float
    settling_time_s: float
    peak_m: float
    final_m: float
    steady_state_error_m: float


@dataclass(frozen=True, eq=False)
class StepResponse:
    """Simulated response to a step of ``r_z`` at ``t_step_s``.

    Attributes
    ----------
    t_s, r_z, z, y, u : ndarray
        Time (s), reference (m), performance and measured outputs (m), plant input (A).
    metrics_z, metrics_y : StepMetrics
    """

    t_s: NDArray[np.float64]
    r_z: NDArray[np.float64]
    z: NDArray[np.float64]
    y: NDArray[np.float64]
    u: NDArray[np.float64]
    metrics_z: StepMetrics
    metrics_y: StepMetrics


def step_metrics(
    t_s: NDArray[np.float64],
    x: NDArray[np.float64],
    *,
    step_m: float,
    t_step_s: float,
    band: float = 0.02,
    target_m: float | None = None,
) -> StepMetrics:
    """Overshoot and settling time of ``x`` for a step of ``step_m`` at ``t_step_s``.

    The target is ``target_m`` (default the step itself: tracking of ``r_z``); the settling
    band is ``band * |step_m|`` around it.

    Parameters
    ----------
    t_s, x : ndarray
        Time (s) and response (m), equal 1-D arrays.
    step_m : float
        Step height (non-zero).
    t_step_s : float
        Time of the step (s).
    band : float
        Relative settling band.
    target_m : float, optional
        Final value aimed at (default ``step_m``).

    Returns
    -------
    StepMetrics
        Overshoot, settling time, peak and final value.

    Raises
    ------
    ShapeError
        If ``t_s`` and ``x`` are not equal 1-D arrays.
    DataError
        For a zero step or a step after the end of the simulation.
    """
    t = np.asarray(t_s, dtype=float)
    xv = np.asarray(x, dtype=float)
    if t.shape != xv.shape or t.ndim != 1:
        raise ShapeError(f"t_s {t.shape} and x {xv.shape} must be equal 1-D arrays")
    if step_m == 0:
        raise DataError("step_m must be non-zero")
    target = step_m if target_m is None else float(target_m)
    after = t >= t_step_s
    if not np.any(after):
        raise DataError(f"the step at {t_step_s} s lies after the simulation end {t[-1]} s")
    sgn = np.sign(step_m)
    xa, ta = xv[after], t[after]
    k_pk = int(np.argmax(sgn * xa))
    peak = float(xa[k_pk])
    over = max(0.0, float(sgn * (peak - target) / abs(step_m) * 100.0))
    outside = np.abs(xa - target) > band * abs(step_m)
    if outside[-1]:
        settle = float("inf")
    elif not np.any(outside):
        settle = 0.0
    else:
        last = int(np.nonzero(outside)[0][-1])
        settle = float(ta[last + 1] - t_step_s)
    return StepMetrics(over, settle, peak, float(xv[-1]), float(xv[-1] - target))


def _sampled_loop(G: control.StateSpace, K: control.LTI, ts_s: float) -> control.StateSpace:
    tg, tk = timebase_of(G), timebase_of(K)
    if isinstance(tg, Continuous) and isinstance(tk, Continuous):
        return control.sample_system(inferential_loop(G, K), ts_s, method="zoh")
    if isinstance(tg, Continuous) and isinstance(tk, Discrete):
        Gd = control.sample_system(G, tk.ts_s, method="zoh")  # sampled-data loop, exact at samples
        return inferential_loop(Gd, K)
    if isinstance(tg, Discrete) and same_timebase(tg, tk):
        return inferential_loop(G, K)
    raise DataError(f"controller time base {tk} does not fit the plant time base {tg}")


def step_responses(
    G: control.StateSpace,
    controllers: Mapping[str, control.LTI],
    *,
    step_m: float = 5e-5,
    t_step_s: float = 0.1,
    t_end_s: float = 0.5,
    ts_s: float = 1e-3,
) -> dict[str, StepResponse]:
    """Simulate a step of ``r_z`` (0.05 mm at 0.1 s, Sec. 5.2) for each controller.

    Parameters
    ----------
    G : control.StateSpace
        Plant ``[Gz; Gy]``, continuous or discrete.
    controllers : mapping of name to controller
        SISO ``K`` (``K1 = K2 = K``, the reference enters as ``r_y = r_z``) or 1x2 ``[K1 K2]``.
    step_m, t_step_s, t_end_s : float
        Step height (m), step time (s), end of the simulation (s).
    ts_s : float
        Output sampling time.  A continuous loop (continuous ``G`` and ``K``) is
        discretized by zero-order hold at ``ts_s`` (exact for the piecewise-constant
        step); a continuous ``G`` with a discrete ``K`` is sampled by zero-order hold at
        the controller's rate (the sampled-data loop, exact at the samples); a discrete
        ``G`` needs controllers with the same sampling time.

    Returns
    -------
    dict of StepResponse
        The simulated responses per controller name.
    """
    ts = as_positive_float(ts_s, "ts_s")
    t_end = as_positive_float(t_end_s, "t_end_s")
    as_positive_float(t_step_s, "t_step_s", allow_zero=True)
    out: dict[str, StepResponse] = {}
    for name, K in controllers.items():
        cl = _sampled_loop(G, K, ts)
        dt = float(cl.dt)
        n = round(t_end / dt) + 1
        t = np.asarray(np.arange(n) * dt, dtype=float)
        r = np.where(t >= t_step_s - 1e-12 * dt, step_m, 0.0)
        u_in = np.zeros((3, n))
        u_in[0] = r
        res = control.forced_response(cl, T=t, U=u_in)
        yv = np.asarray(res.outputs)
        z, y, u = yv[0], yv[1], yv[2]
        out[name] = StepResponse(
            t, r, z, y, u,
            step_metrics(t, z, step_m=step_m, t_step_s=t_step_s),
            step_metrics(t, y, step_m=step_m, t_step_s=t_step_s),
        )
    return out
