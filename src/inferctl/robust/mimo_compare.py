"""What an extra actuator buys, measured on the twin's truth (issue 20 item 6).

:func:`compare_configurations` runs, for each channel configuration (``siso``, ``a1_a3``,
``over_actuated``; ``z = s2`` in all) with the same ``z`` specification (:class:`CompareSpec`:
the same ``Tr``, ``beta1``, ``beta2``, ``alpha`` and crossover target):

* the best achievable ``K9`` on the twin's own exact linear model (the MIMO analogue of
  :func:`inferctl.design.best.best_achievable`: the nine-block problem of eq. 3.12-3.14 solved on
  the plant itself, with the configuration's weights);
* the chain of the method (:mod:`inferctl.robust.mimo_compare_chain`) and ``K9_NP``/``K4_NP`` on
  the identified model, graded on the truth;
* ``J_WC`` of the nominal designs on the validated set and the robust ``K9_RP``, ``K4_RP``
  (skewed-mu D-K, eq. 7.6), with the guarantee ``J(truth) <= J_WC`` checked on the analysis grid;
* every controller's own spurious Nyquist poles removed before grading
  (:func:`inferctl.lti.spurious.remove_nyquist_poles`; the D-K controllers have real poles at
  ``-0.99994`` with relative residues below 1e-5, which leave the twin loop stable by 6e-5 only);
* per controller: its own criterion on the model and on the truth, the common figure of merit
  ``J_z`` (:mod:`inferctl.robust.mimo_compare_types`), the ``z`` step metrics with the DC
  prefilter ``[c K1, K2]`` (the thesis criterion leaves ``z`` short at DC: 0.26-0.38 of the step
  under ``K9_NP`` in MIMO, docs/mimo.md), and the peak and rms of every actuator current;
* a bandwidth scan: ``K9_NP`` designed on the identified model at each crossover target and its
  ``J_WC`` on the validated set; a finite ``J_WC`` proves that a robust design exists there
  (``K9_NP`` itself is one). With ``options.scan_dk`` a D-K ``K9_RP`` is also run at the targets
  where ``K9_NP`` is not robustly stable, up to the first target where it fails too.

All ``J`` on the truth are exact H-infinity norms of the twin's linear closed loop
(:func:`inferctl.lti.norms.hinf_norm`), except the guarantee check, which is on the validation
lines (the grid ``J_WC`` is certified there).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.mimo_nominal import design_nominal_mimo, mimo_J4, mimo_J9
from inferctl.design.mimo_problems import mimo_final_controller, mimo_nine_block_plant
from inferctl.design.mimo_weights import MimoWeights
from inferctl.design.step_metrics import step_metrics
from inferctl.errors import ConvergenceError, DataError, ShapeError
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import hinf_norm
from inferctl.lti.spurious import remove_nyquist_poles
from inferctl.lti.ssops import ss_data
from inferctl.plant.twin import DigitalTwin
from inferctl.plant.twin_channels import ChannelTwin
from inferctl.robust.dk import DKOptions
from inferctl.robust.mimo_analysis import mimo_worst_case
from inferctl.robust.mimo_compare_chain import ConfigurationChain, run_chain
from inferctl.robust.mimo_compare_types import (
    ActuatorComparison,
    CompareOptions,
    CompareSpec,
    ConfigurationResult,
    DesignFigures,
    ScanPoint,
)
from inferctl.robust.mimo_design import MimoRobustOptions, design_robust_mimo
from inferctl.robust.worst_case import WorstCase

__all__ = ["StepFigures", "closed_loop_rz", "compare_configurations", "grade_controller", "mimo_dc_prefilter",
           "scale_reference_mimo", "step_figures"]

Array = NDArray[np.float64]


def closed_loop_rz(G: control.StateSpace, K: control.StateSpace, n_z: int) -> control.StateSpace:
    """``r_z -> z`` of the loop ``u = K [r_z; -y]`` around ``G = [Gz; Gy]`` (state space).

    Parameters
    ----------
    G : control.StateSpace
        ``u -> [z; y]``, ``q + p`` by ``m``.
    K : control.StateSpace
        Final controller ``m x (q + p)`` (inputs ``[r_z; e_y]``), ``G``'s time base.
    n_z : int
        ``q``.

    Returns
    -------
    control.StateSpace
        ``Gz (I + K2 Gy)^{-1} K1``, ``q x q``.

    Raises
    ------
    ShapeError
        If the sizes do not fit.
    """
    q = int(n_z)
    A, B, C, D = ss_data(G)
    m = B.shape[1]
    p = C.shape[0] - q
    if K.ninputs != q + p or K.noutputs != m:
        raise ShapeError(f"K must be {m}x{q + p} for G {C.shape[0]}x{m}, got "
                         f"{K.noutputs}x{K.ninputs}")
    Z = np.zeros
    Bx = np.hstack([Z((A.shape[0], q)), B])
    Cx = np.vstack([C[:q], Z((q, A.shape[0])), -C[q:]])
    Dx = np.block([[Z((q, q)), D[:q]], [np.eye(q), Z((q, m))], [Z((p, q)), -D[q:]]])
    P = GeneralizedPlant(control.ss(A, Bx, Cx, Dx, G.dt), n_u=m, n_y=q + p)
    cl = lft_lower(P, K)
    assert isinstance(cl, control.StateSpace)
    return cl


def _dc(sys: control.StateSpace) -> NDArray[np.complex128]:
    A, B, C, D = ss_data(sys)
    n = A.shape[0]
    I = np.eye(n)
    return np.asarray(C @ np.linalg.solve((I if sys.dt else 0 * I) - A, B) + D, dtype=complex)


def mimo_dc_prefilter(G: control.StateSpace, K: control.StateSpace, n_z: int) -> Array:
    """``C = (Re T_{r_z z}(0))^{-1}`` (``q x q``): the static prefilter on ``K1`` for unit DC tracking.

    The MIMO form of :func:`inferctl.design.prefilter.dc_prefilter` (SISO ``K9_NP_dc``).

    Parameters
    ----------
    G : control.StateSpace
        Design model ``u -> [z; y]``.
    K : control.StateSpace
        Final controller with inputs ``[r_z; e_y]``.
    n_z : int
        ``q``.

    Returns
    -------
    ndarray, shape (q, q)
        ``C`` (the identity if the DC gain is singular).
    """
    T0 = _dc(closed_loop_rz(G, K, n_z)).real
    if not np.all(np.isfinite(T0)) or np.linalg.cond(T0) > 1e12:
        return np.eye(int(n_z))
    return np.asarray(np.linalg.inv(T0), dtype=float)


def scale_reference_mimo(K: control.StateSpace, C: Array, n_z: int) -> control.StateSpace:
    """``[K1 C, K2]``: the controller with its reference columns multiplied by ``C``.

    Parameters
    ----------
    K : control.StateSpace
        Inputs ``[r_z; e_y]``.
    C : ndarray, shape (q, q)
    n_z : int

    Returns
    -------
    control.StateSpace
    """
    q = int(n_z)
    S = np.eye(K.ninputs)
    S[:q, :q] = C
    A, B, Cc, D = ss_data(K)
    return control.ss(A, B @ S, Cc, D @ S, K.dt)


def _hinf(sys: control.StateSpace) -> float:
    A = ss_data(sys)[0]
    if A.size and np.max(np.abs(np.linalg.eigvals(A))) >= 1.0:
        return math.inf
    return float(hinf_norm(sys).value)


def grade_controller(ct: ChannelTwin, weights: MimoWeights, spec: CompareSpec, name: str,
                     K_s: control.StateSpace, *, design_model: control.StateSpace,
                     problem: str = "nine", K_s9: control.StateSpace | None = None,
                     worst_case: WorstCase | None = None,
                     omega_rad_s: Array | None = None) -> DesignFigures:
    """Grade one shaped controller on the twin's truth (module docstring).

    Parameters
    ----------
    ct : ChannelTwin
        The configuration on the twin.
    weights : MimoWeights
        The criterion's weights (``K = W1 K_s``).
    spec : CompareSpec
    name : str
        Label.
    K_s : control.StateSpace
        Shaped controller: ``m x (q + p)`` (nine) or ``m x p`` (four).
    design_model : control.StateSpace
        The model it was designed on (the DC prefilter is computed there).
    problem : {"nine", "four"}
        Its own criterion.
    K_s9 : control.StateSpace, optional
        For a four-block controller: ``[K4_s L, K4_s]`` (the step and ``J_z``).
    worst_case : WorstCase, optional
        Its ``J_WC`` on the validated set.
    omega_rad_s : ndarray, optional
        Analysis grid of the guarantee check (the validation lines).

    Returns
    -------
    DesignFigures
    """
    q = len(ct.performance_names)
    truth = ct.linear_model()
    if problem == "nine":
        jm = mimo_J9(design_model, weights, K_s, n_z=q).value
        jt = mimo_J9(truth, weights, K_s, n_z=q).value
        Ks9 = K_s
    elif problem == "four":
        if K_s9 is None:
            raise ShapeError("a four-block controller needs K_s9 = [K4_s L, K4_s] for its step")
        jm, jt, Ks9 = mimo_J4(design_model, weights, K_s).value, mimo_J4(truth, weights, K_s).value, K_s9
    else:
        raise ShapeError(f"problem must be 'nine' or 'four', got {problem!r}")
    K = mimo_final_controller(Ks9, weights)
    C = mimo_dc_prefilter(design_model, K, q)
    Kdc = scale_reference_mimo(K, C, q)
    ts = ct.ts_s
    tr = weights.tr_ss(q, ts)
    e = (spec.beta1 * spec.beta2 * spec.alpha) * (closed_loop_rz(truth, Kdc, q) - tr)
    jz = _hinf(control.ss(e))
    Tu = np.array([c.weights for c in ct.channels.inputs], dtype=float).T  # (3, m), A per A
    p = len(ct.output_names)
    cl = ct.linear_closed_loop(Kdc)  # the prefilter leaves the loop's poles as they are
    eig = np.linalg.eigvals(ss_data(cl)[0])
    top = complex(eig[int(np.argmax(np.abs(eig)))])
    margin = 1.0 - abs(top)
    fig = step_figures(cl, Tu, q, p, spec) if margin > 0 else None
    raw = step_figures(ct.linear_closed_loop(K), Tu, q, p, spec) if margin > 0 else None
    wc, wcl, guar, guar_x = math.nan, math.nan, None, None
    if worst_case is not None:
        wc, wcl = float(worst_case.value), float(worst_case.lower)
        if math.isfinite(wc) and omega_rad_s is not None:
            frt = ct.frf(omega_rad_s)
            jg = (mimo_J9(frt, weights, K_s, n_z=q) if problem == "nine"
                  else mimo_J4(frt, weights, K_s)).value
            guar, guar_x = bool(jg <= wc), bool(jt <= wc)
    nan3 = (math.nan, math.nan, math.nan)
    return DesignFigures(
        name, float(jm), float(jt), float(jz), wc, wcl, guar, guar_x, float(C[0, 0]),
        raw.z_end if raw else math.nan,
        fig.z_end if fig else math.nan, fig.final_ratio if fig else math.nan,
        fig.overshoot_pct if fig else math.nan, fig.rise_time_s if fig else math.nan,
        fig.settling_time_s if fig else math.nan, fig.u_peak_a if fig else nan3,
        fig.u_rms_a if fig else nan3, margin, (top.real, top.imag))


@dataclass(frozen=True)
class StepFigures:
    """``z`` step figures and actuator effort of one closed loop (:func:`step_figures`).

    Attributes
    ----------
    z_end : float
        ``z(t_end) / step``.
    final_ratio, overshoot_pct, rise_time_s, settling_time_s : float
        :func:`inferctl.design.step_metrics.step_metrics` (2 % band, 10-90 % rise).
    u_peak_a, u_rms_a : tuple of float
        Peak and rms after the step of each actuator current ``a = T_u u`` (A).
    """

    z_end: float
    final_ratio: float
    overshoot_pct: float
    rise_time_s: float
    settling_time_s: float
    u_peak_a: tuple[float, float, float]
    u_rms_a: tuple[float, float, float]


def step_figures(cl: control.StateSpace, T_u: Array, n_z: int, n_y: int,
                 spec: CompareSpec) -> StepFigures:
    """Step of ``r_z`` (the first input) through a discrete closed loop ``-> [z; y; u]``.

    Parameters
    ----------
    cl : control.StateSpace
        Closed loop with inputs ``[r_z; ...]`` and outputs ``[z (q); y (p); u (m); ...]``
        (e.g. :meth:`~inferctl.plant.twin_channels.ChannelTwin.linear_closed_loop`).
    T_u : ndarray, shape (3, m)
        Actuator currents per input (``a = T_u u``, A per A).
    n_z, n_y : int
        ``q`` and ``p``.
    spec : CompareSpec
        Step height and times (``r_z = step_m`` from the sample at ``t_step_s``).

    Returns
    -------
    StepFigures

    Raises
    ------
    DataError
        If the response is not finite (unstable loop).
    """
    ts = float(cl.dt)
    q, p = int(n_z), int(n_y)
    Tu = np.asarray(T_u, dtype=float)
    m = Tu.shape[1]
    t = np.arange(round(spec.t_end_s / ts) + 1) * ts
    r = np.where(t >= spec.t_step_s - ts / 2, spec.step_m, 0.0)
    U = np.zeros((cl.ninputs, t.size))
    U[0] = r
    y = np.asarray(control.forced_response(cl, T=t, U=U).outputs)
    z, a = y[0], Tu @ y[q + p:q + p + m]
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(a))):
        raise DataError("the closed loop's step response is not finite (unstable loop)")
    k0 = int(np.argmax(r > 0))
    sm = step_metrics(t, z, step=spec.step_m, t_step_s=float(t[k0]))
    after = a[:, k0:]
    peak = tuple(float(np.max(np.abs(row))) for row in after)
    rms = tuple(float(np.sqrt(np.mean(row ** 2))) for row in after)
    return StepFigures(float(z[-1] / spec.step_m), sm.final_ratio, sm.overshoot_pct,
                       sm.rise_time_s, sm.settling_time_s, peak, rms)  # type: ignore[arg-type]


def _scan(chain: ConfigurationChain, spec: CompareSpec, opt: CompareOptions) -> tuple[ScanPoint, ...]:
    vs, q = chain.valset, chain.n_z
    w = vs.omega_rad_s
    mz, mu = vs.overbound_z.magnitude(w), vs.overbound_u.magnitude(w)
    truth = chain.ct.linear_model()
    out = []
    dk_alive = True
    for bw in spec.scan_hz:
        Wb = chain.weights_at(spec, bw)
        try:
            res = hinfsyn(mimo_nine_block_plant(chain.model, Wb, n_z=q),
                          gamma_rel_tol=opt.gamma_rel_tol)
        except ConvergenceError:
            out.append(ScanPoint(float(bw), math.inf, math.inf, math.inf, math.nan))
            continue
        Ks = res.controller
        jt = mimo_J9(truth, Wb, Ks, n_z=q).value
        wc = mimo_worst_case(vs.grid, Wb, Ks, mz, mu, model=chain.model, problem="nine",
                             scale_z=vs.scale_z, scale_u=vs.scale_u)
        wc_rp = math.nan
        if opt.scan_dk and not math.isfinite(wc.value) and dk_alive:
            wc_rp = _dk_at(chain, Wb, opt, mz, mu)
            dk_alive = math.isfinite(wc_rp)  # stop the D-K scan at its first failure
        out.append(ScanPoint(float(bw), float(res.gamma), float(jt), float(wc.value), wc_rp))
    return tuple(out)


def _dk_at(chain: ConfigurationChain, W: MimoWeights, opt: CompareOptions, mz: Array,
           mu: Array) -> float:
    """``J_WC`` of a D-K ``K9_RP`` (spurious Nyquist poles removed) at the weights ``W``."""
    vs, q = chain.valset, chain.n_z
    w = vs.omega_rad_s
    try:
        des = design_nominal_mimo(chain.model, W, n_z=q, gamma_rel_tol=opt.gamma_rel_tol)
        rd = design_robust_mimo(
            chain.model, chain.K_exp, q, W, vs.overbound_z, vs.overbound_u, w, nominal=des,
            options=MimoRobustOptions(
                dk=DKOptions(max_iter=opt.dk_iter, max_order=opt.dk_max_order,
                             gamma_rel_tol=1e-2),
                problems=("nine",), dk_stride=opt.dk_stride),
            scale_z=vs.scale_z, scale_u=vs.scale_u)
    except ConvergenceError:
        return math.inf
    Ks = rd.shaped["K9_RP"]
    Kc = remove_nyquist_poles(Ks).system if opt.clean_nyquist_poles else Ks
    return float(mimo_worst_case(vs.grid, W, Kc, mz, mu, model=chain.model, problem="nine",
                                 scale_z=vs.scale_z, scale_u=vs.scale_u).value)


def _with_reference(K4_s: control.StateSpace, L: Array) -> control.StateSpace:
    """``[K4_s L, K4_s]``: a feedback controller with the static reference map (``K4_s9``)."""
    A, B, C, D = ss_data(K4_s)
    return control.ss(A, np.hstack([B @ L, B]), C, np.hstack([D @ L, D]), K4_s.dt)


def _configuration(twin: DigitalTwin, name: str, spec: CompareSpec, opt: CompareOptions
                   ) -> ConfigurationResult:
    t0 = time.perf_counter()
    ch = run_chain(twin, name, spec, opt)
    ct, W, q, vs = ch.ct, ch.weights, ch.n_z, ch.valset
    truth = ct.linear_model()
    w = vs.omega_rad_s
    mz, mu = vs.overbound_z.magnitude(w), vs.overbound_u.magnitude(w)
    best = design_nominal_mimo(truth, W, n_z=q, gamma_rel_tol=opt.gamma_rel_tol)
    des = design_nominal_mimo(ch.model, W, n_z=q, gamma_rel_tol=opt.gamma_rel_tol)
    L = des.reference_map
    removed: list[tuple[str, int]] = []

    def clean(label: str, Ks: control.StateSpace) -> control.StateSpace:
        if not opt.clean_nyquist_poles:
            return Ks
        out = remove_nyquist_poles(Ks)
        removed.append((label, len(out.removed_poles)))
        return out.system

    def graded(label: str, Ks: control.StateSpace, problem: str, model: control.StateSpace,
               robust: bool = True) -> DesignFigures:
        Kc = clean(label, Ks)
        wc = (mimo_worst_case(vs.grid, W, Kc, mz, mu, model=ch.model, problem=problem,
                              scale_z=vs.scale_z, scale_u=vs.scale_u) if robust else None)
        return grade_controller(ct, W, spec, label, Kc, design_model=model, problem=problem,
                                K_s9=_with_reference(Kc, L) if problem == "four" else None,
                                worst_case=wc, omega_rad_s=w if robust else None)

    designs = [graded("best", best.K9_s, "nine", truth, robust=False),
               graded("K9_NP", des.K9_s, "nine", ch.model),
               graded("K4_NP", des.K4_s, "four", ch.model)]
    if opt.robust:
        problems = ("nine", "four") if opt.four_rp else ("nine",)
        try:
            rd = design_robust_mimo(
                ch.model, ch.K_exp, q, W, vs.overbound_z, vs.overbound_u, w, nominal=des,
                options=MimoRobustOptions(
                    dk=DKOptions(max_iter=opt.dk_iter, max_order=opt.dk_max_order,
                                 gamma_rel_tol=1e-2),
                    problems=problems, dk_stride=opt.dk_stride),
                scale_z=vs.scale_z, scale_u=vs.scale_u)
        except ConvergenceError:
            rd = None
        if rd is not None:
            designs.append(graded("K9_RP", rd.shaped["K9_RP"], "nine", ch.model))
            if "K4_RP" in rd.shaped:
                designs.append(graded("K4_RP", rd.shaped["K4_RP"], "four", ch.model))
    scan = _scan(ch, spec, opt)
    ok: list[float] = []
    for pt in sorted(scan, key=lambda x: x.bandwidth_hz):  # contiguous from the lowest target
        if not (math.isfinite(pt.J_wc) or math.isfinite(pt.J_wc_rp)):
            break
        ok.append(pt.bandwidth_hz)
    return ConfigurationResult(
        name, ct.input_names, ct.output_names, ct.performance_names, int(ch.model.nstates),
        tuple(float(np.real(z)) for z in ch.cleanup.removed_poles), int(truth.nstates),
        tuple(designs), scan, max(ok) if ok else math.nan, float(np.mean(vs.truth_inside)),
        time.perf_counter() - t0, tuple(removed))


def compare_configurations(twin: DigitalTwin,
                           configs: Sequence[str] = ("siso", "a1_a3", "over_actuated"),
                           spec: CompareSpec | None = None,
                           options: CompareOptions | None = None) -> ActuatorComparison:
    """Compare channel configurations of the twin under one ``z`` specification (module docstring).

    Parameters
    ----------
    twin : DigitalTwin
        The twin (linear bracket recommended: the truth is its exact linear model).
    configs : sequence of str
        Channel presets, each with ``z = s2`` (``siso``, ``a1_a3``, ``over_actuated``).
    spec : CompareSpec, optional
        The common specification (default: the thesis's 60 Hz, ``Tr`` 60 Hz).
    options : CompareOptions, optional
        Identification, validation and D-K settings.

    Returns
    -------
    ActuatorComparison

    Raises
    ------
    DataError
        For an empty or repeated configuration list, a configuration without an order, or a
        performance variable other than one ``z``.
    """
    sp = spec or CompareSpec()
    opt = options or CompareOptions()
    names = tuple(configs)
    if not names or len(set(names)) != len(names):
        raise DataError(f"configs must be distinct preset names, got {names}")
    for n in names:
        opt.order_of(n)
        if len(twin.with_channels(n).performance_names) != 1:
            raise DataError(f"configuration {n!r} must have one performance variable z")
    return ActuatorComparison(sp, tuple(_configuration(twin, n, sp, opt) for n in names))
