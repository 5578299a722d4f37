"""The method's chain for one channel configuration of the twin (issue 20 item 6).

Steps, all from the MIMO library (docs/mimo.md): ``K_exp`` of eq. (4.19) per loop
(:func:`kexp_per_loop`), orthogonal multisine experiments in closed loop, the control-relevant
RMFD fit at a given order, the spurious Nyquist-pole cleanup
(:func:`inferctl.lti.spurious.remove_nyquist_poles`), the weights from the measured plant FRF,
one validation data set (new phases, new noise), the full-block consistent gammas (Hotelling)
and their scalar overbounds, with static column scalings of ``Delta_z`` and ``Delta_u`` when
``m > p`` (the over-actuated case: the columns of ``Delta_u`` differ by 4-5 decades in physical
units, docs/mimo.md, and those of ``Delta_z`` likewise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.mimo_weights import MimoWeights, mimo_weights_for_plant
from inferctl.experiment.mimo_frf import MimoClosedLoopFRF, run_mimo_experiments
from inferctl.experiment.mimo_multisine import design_orthogonal_multisine
from inferctl.identify.lawson_update import LawsonOptions
from inferctl.identify.mimo_crfactors import mimo_control_relevant_factors
from inferctl.identify.mimo_fit import MimoFitOptions, fit_mimo_control_relevant
from inferctl.lti.spurious import NyquistPoleCleanup, remove_nyquist_poles
from inferctl.plant.twin import DigitalTwin
from inferctl.plant.twin_channels import ChannelTwin
from inferctl.robust.mimo_compare_types import CompareOptions, CompareSpec
from inferctl.robust.mimo_gamma import mimo_consistent_gamma
from inferctl.validate.mimo_consistent import (
    column_scaling,
    mimo_block_problem,
    mimo_ellipsoid,
    mimo_validation_data,
)
from inferctl.validate.mimo_youla import MimoYoulaGrid, mimo_delta_from_plant, mimo_youla_grid
from inferctl.validate.overbound import Overbound, fit_overbound

__all__ = ["ConfigurationChain", "ValidatedSet", "kexp_per_loop", "run_chain"]

Array = NDArray[np.float64]


def _kexp(twin: DigitalTwin) -> control.StateSpace:
    """Return ``K_exp`` of eq. (4.19) for the twin.

    Lead-lag 3.67/77 Hz, integrator with zero at 2.75 Hz, roll-off 121 Hz, Tustin, gain for an
    11 Hz crossover on the SISO ``Gy`` (the controller of tests/helpers/twin_kexp.py).
    """
    ts = twin.ts_s
    w = [2 * math.pi * f for f in (3.67, 77.0, 2.75, 121.0)]
    K = (control.tf([1 / w[0], 1], [1 / w[1], 1]) * control.tf([1 / w[2], 1], [1, 0])
         * control.tf([1], [1 / w[3], 1]))
    Kd = control.c2d(K, ts, "tustin")
    wc = 2 * math.pi * 11.0
    gy = twin.frf(np.array([wc])).response("y", "u")[0]
    return control.ss(Kd * (1 / abs(gy * Kd(np.exp(1j * wc * ts)))))


def kexp_per_loop(twin: DigitalTwin, ct: ChannelTwin) -> control.StateSpace:
    """``K_exp`` per measured output: each ``s_i`` feeds the actuator beside it, others get none.

    Parameters
    ----------
    twin : DigitalTwin
        The twin (its SISO ``Gy`` sets the gain).
    ct : ChannelTwin
        The configuration: ``siso`` (1x1), or measured ``s1, s3`` with inputs among ``a1, a2, a3``
        (``a1 <- s1``, ``a3 <- s3``, ``a2`` without feedback).

    Returns
    -------
    control.StateSpace
        ``m x p`` controller, ``u = -K y + r_u``.
    """
    K = _kexp(twin)
    if ct.input_names == ("u",) or len(ct.input_names) == 1:
        return K
    n_y = len(ct.output_names)
    Kn = control.append(*([K] * n_y))
    A, B, C, D = (np.asarray(M) for M in (Kn.A, Kn.B, Kn.C, Kn.D))
    Cm, Dm = np.zeros((len(ct.input_names), C.shape[1])), np.zeros((len(ct.input_names), n_y))
    for j, y in enumerate(ct.output_names):
        a = "a" + y[-1]
        if a in ct.input_names:
            i = ct.input_names.index(a)
            Cm[i], Dm[i] = C[j], D[j]
    return control.ss(A, B, Cm, Dm, twin.ts_s)


@dataclass(frozen=True, eq=False)
class ValidatedSet:
    """The validated model set of one configuration on the analysis grid.

    Attributes
    ----------
    grid : MimoYoulaGrid
    omega_rad_s : ndarray
        Validation lines (rad/s).
    overbound_z, overbound_u : Overbound
        Scalar overbounds of ``||Delta_z diag(s_z)^{-1}||``, ``||Delta_u diag(s_u)^{-1}||``.
    scale_z, scale_u : ndarray or None
        Static column scalings ``s_z``, ``s_u`` of the blocks (``None``: unscaled; used when
        ``m > p``).
    truth_inside : ndarray of bool
        Per line: the twin's true ``Delta`` inside both overbounds.
    """

    grid: MimoYoulaGrid
    omega_rad_s: Array
    overbound_z: Overbound
    overbound_u: Overbound
    scale_z: Array | None
    scale_u: Array | None
    truth_inside: NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class ConfigurationChain:
    """Everything a configuration's designs need (:func:`run_chain`).

    Attributes
    ----------
    ct : ChannelTwin
    K_exp : control.StateSpace
    ident : MimoClosedLoopFRF
        Identification data.
    model_raw, model : control.StateSpace
        Identified model, before and after the Nyquist-pole cleanup.
    cleanup : NyquistPoleCleanup
    weights : MimoWeights
        At ``spec.bandwidth_hz``.
    valset : ValidatedSet
    n_z : int
    """

    ct: ChannelTwin
    K_exp: control.StateSpace
    ident: MimoClosedLoopFRF
    model_raw: control.StateSpace
    model: control.StateSpace
    cleanup: NyquistPoleCleanup
    weights: MimoWeights
    valset: ValidatedSet
    n_z: int

    def weights_at(self, spec: CompareSpec, bandwidth_hz: float) -> MimoWeights:
        """Return the weights of the spec at another crossover target (same ``Tr``, ``beta``, ``alpha``).

        Parameters
        ----------
        spec : CompareSpec
        bandwidth_hz : float
            Crossover target (Hz).

        Returns
        -------
        MimoWeights
        """
        return mimo_weights_for_plant(self.ident.plant, n_y=len(self.ct.output_names),
                                      bandwidth_hz=bandwidth_hz, model=self.model,
                                      alpha=spec.alpha, tr_fb_hz=spec.tr_fb_hz,
                                      beta1=spec.beta1, beta2=spec.beta2)


def _matrix(m: int) -> str:
    return "hadamard" if m in (2, 4) else "dft"


def _validated_set(ct: ChannelTwin, K: control.StateSpace, model: control.StateSpace, q: int,
                   opt: CompareOptions) -> ValidatedSet:
    m, p = len(ct.input_names), len(ct.output_names)
    d = design_orthogonal_multisine(ct.input_names, ts_s=ct.ts_s, period_s=opt.val_period_s,
                                    f_min_hz=1.0 / opt.val_period_s,
                                    f_max_hz=opt.ident_f_max_hz - 3.0, rms=0.9,
                                    seed=opt.seed + 1, matrix=_matrix(m))
    val = run_mimo_experiments(ct, K, d, n_periods=opt.val_periods + 2, n_transient=2,
                               seed=100 * opt.seed + 50)
    w = val.closed_loop.omega_rad_s
    grid = mimo_youla_grid(model, K, q, w)
    data = mimo_validation_data(val, "new_phases")
    truth = mimo_delta_from_plant(grid, ct.frf(w))
    el_z = mimo_ellipsoid(mimo_block_problem(grid, data, "z"), probability=opt.probability,
                          quantile="hotelling")
    el_u = mimo_ellipsoid(mimo_block_problem(grid, data, "u"), probability=opt.probability,
                          quantile="hotelling")
    s = column_scaling(el_u) if m > p else None
    sz = column_scaling(el_z) if m > p else None
    if s is not None and sz is not None:
        el_u, el_z = el_u.column_scaled(s), el_z.column_scaled(sz)
    ob_z = fit_overbound(w, mimo_consistent_gamma(el_z).upper, ct.ts_s)
    ob_u = fit_overbound(w, mimo_consistent_gamma(el_u).upper, ct.ts_s)
    du = truth.delta_u if s is None else truth.delta_u / s[None, None, :]
    dz = truth.delta_z if sz is None else truth.delta_z / sz[None, None, :]
    nz = np.linalg.svd(dz, compute_uv=False)[:, 0]
    nu = np.linalg.svd(du, compute_uv=False)[:, 0]
    inside = (nz <= ob_z.magnitude(w)) & (nu <= ob_u.magnitude(w))
    return ValidatedSet(grid, w, ob_z, ob_u, sz, s, inside)


def run_chain(twin: DigitalTwin, name: str, spec: CompareSpec, opt: CompareOptions
              ) -> ConfigurationChain:
    """Experiments, fit, cleanup, weights and validated set of configuration ``name``.

    Parameters
    ----------
    twin : DigitalTwin
        The twin (its channels are selected by the preset ``name``).
    name : str
        ``"siso"``, ``"a1_a3"`` or ``"over_actuated"`` (any preset of ``Channels.preset``).
    spec : CompareSpec
        The common specification.
    opt : CompareOptions
        Identification and validation settings.

    Returns
    -------
    ConfigurationChain
    """
    ct = twin.with_channels(name)
    K = kexp_per_loop(twin, ct)
    m, p, q = len(ct.input_names), len(ct.output_names), len(ct.performance_names)
    d = design_orthogonal_multisine(ct.input_names, ts_s=ct.ts_s, period_s=opt.ident_period_s,
                                    f_min_hz=1.0 / opt.ident_period_s,
                                    f_max_hz=opt.ident_f_max_hz, rms=0.9, seed=opt.seed,
                                    matrix=_matrix(m))
    ident = run_mimo_experiments(ct, K, d, n_periods=opt.n_periods, n_transient=opt.n_transient,
                                 seed=100 * opt.seed + 5, noise_bins=0)
    fit = fit_mimo_control_relevant(
        mimo_control_relevant_factors(ident.closed_loop, K, q), order=opt.order_of(name),
        options=MimoFitOptions(lawson=LawsonOptions(n_lawson=opt.n_lawson, max_gn=10),
                               weighting="covariance"), input_names=ct.input_names)
    raw = fit.model
    cleanup = (remove_nyquist_poles(raw) if opt.clean_nyquist_poles
               else NyquistPoleCleanup(raw, (), (), 0.0, 0.0))
    model = cleanup.system
    W = mimo_weights_for_plant(ident.plant, n_y=p, bandwidth_hz=spec.bandwidth_hz, model=model,
                               alpha=spec.alpha, tr_fb_hz=spec.tr_fb_hz, beta1=spec.beta1,
                               beta2=spec.beta2)
    vs = _validated_set(ct, K, model, q, opt)
    return ConfigurationChain(ct, K, ident, raw, model, cleanup, W, vs, q)
