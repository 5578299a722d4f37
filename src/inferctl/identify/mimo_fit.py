"""The MIMO control-relevant RMFD fit, the order scan and per-pair diagnostics (issue 20, item 3).

:func:`fit_mimo_control_relevant` fits ``[Nz; Ny; D](theta) = [C; B; A] (De A + Ne2 V2^{-1}
B)^{-1}`` (Sec. 4.4 with ``m x m`` matrix ``A``; :mod:`inferctl.identify.mimo_rational`) to the
factors of :func:`~inferctl.identify.mimo_crfactors.mimo_control_relevant_factors` by
Lawson + SK + LM (eq. (4.9), (4.10); :mod:`inferctl.identify.mimo_lawson`) and realizes the
plant ``u -> [z; y]`` in state space of order ``n = m nu``
(:func:`~inferctl.identify.mimo_model.realize_rmfd`).  :func:`pair_diagnostics` measures an
error per (output, input) pair in units of the estimate's std; :func:`select_mimo_order` is
the order scan with the rule of :func:`~inferctl.identify.order.choose_order`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.identify.lawson_update import LawsonOptions
from inferctl.identify.mimo_crfactors import MimoCRSetup
from inferctl.identify.mimo_lawson import mimo_lawson_fit
from inferctl.identify.mimo_model import (
    closed_loop_matrix,
    mimo_guard,
    observability_margin,
    realize_rmfd,
)
from inferctl.identify.mimo_rational import MimoRationalProblem
from inferctl.identify.model import plant_state_space, timebase_point
from inferctl.identify.order import OrderRule, choose_order
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.stability import stability_of_matrix
from inferctl.lti.timebase import Discrete

__all__ = ["MimoCRFit", "MimoFitOptions", "MimoOrderScan", "PairDiagnostics",
           "fit_mimo_control_relevant", "pair_diagnostics", "select_mimo_order"]


@dataclass(frozen=True)
class MimoFitOptions:
    """Options of :func:`fit_mimo_control_relevant`.

    Attributes
    ----------
    lawson : LawsonOptions
        Lawson / SK / LM options (as the SISO fit).
    relative_degree : int
        ``nu - deg [C; B]`` (0: proper).
    weighting : {"control_relevant", "covariance"}
        ``"control_relevant"``: the error ``W (F - F_hat)`` of eq. (4.9); ``"covariance"``:
        additionally divided entrywise by the std of the factor estimate (needs its covariance;
        entries with zero std get the weight of the smallest nonzero std).
    """

    lawson: LawsonOptions = field(default_factory=LawsonOptions)
    relative_degree: int = 0
    weighting: Literal["control_relevant", "covariance"] = "control_relevant"

    def __post_init__(self) -> None:
        if self.weighting not in ("control_relevant", "covariance"):
            raise DataError(f"weighting must be 'control_relevant' or 'covariance', got "
                            f"{self.weighting!r}")


@dataclass(frozen=True, eq=False)
class PairDiagnostics:
    """Error per (output, input) pair in units of the estimate's std.

    Attributes
    ----------
    outputs, inputs : tuple of str
        Names of the rows and columns.
    median : ndarray, shape (n_out, n_in)
        Median over the lines of ``|e| / std`` (``sqrt(ln 2) = 0.833`` for an error at the
        noise level with known std; ``nan`` where the std is zero).
    rms : ndarray, shape (n_out, n_in)
        ``sqrt(mean(|e|^2 / std^2))`` (1 at the noise level).
    frac_above_3 : ndarray, shape (n_out, n_in)
        Fraction of lines with ``|e| / std > 3`` (``exp(-9) = 1.2e-4`` for circular Gaussian noise).
    worst_hz : ndarray, shape (n_out, n_in)
        Frequency (Hz) of the largest ``|e| / std``.
    """

    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    median: NDArray[np.float64]
    rms: NDArray[np.float64]
    frac_above_3: NDArray[np.float64]
    worst_hz: NDArray[np.float64]

    def overall_median(self) -> float:
        """Median of all finite per-pair medians.

        Returns
        -------
        float
            ``nan`` if no pair has a finite median.
        """
        v = self.median[np.isfinite(self.median)]
        return float(np.median(v)) if v.size else float("nan")


def pair_diagnostics(estimate: FrequencyResponse, other: NDArray | FrequencyResponse
                     ) -> PairDiagnostics:
    """Per-pair ``|estimate - other| / std(estimate)`` summary (no whiteness test).

    Parameters
    ----------
    estimate : FrequencyResponse
        Estimate with covariance (the std of each entry is used).
    other : ndarray or FrequencyResponse
        Same shape ``(F, n_out, n_in)``: a model's values or the truth.

    Returns
    -------
    PairDiagnostics

    Raises
    ------
    DataError
        Without covariance or with mismatched shapes.
    """
    if estimate.covariance is None:
        raise DataError("the estimate has no covariance: no error in units of its std")
    o = other.data if isinstance(other, FrequencyResponse) else np.asarray(other)
    if o.shape != estimate.data.shape:
        raise DataError(f"shapes differ: estimate {estimate.data.shape}, other {o.shape}")
    s = estimate.std()
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(s > 0, np.abs(estimate.data - o) / s, np.nan)
    ok = np.any(np.isfinite(r), axis=0)
    med = np.full(r.shape[1:], np.nan)
    rms = np.full(r.shape[1:], np.nan)
    frac = np.full(r.shape[1:], np.nan)
    worst = np.full(r.shape[1:], np.nan)
    if np.any(ok):
        med[ok] = np.nanmedian(r[:, ok], axis=0)
        rms[ok] = np.sqrt(np.nanmean(r[:, ok] ** 2, axis=0))
        frac[ok] = np.nanmean(r[:, ok] > 3.0, axis=0)
        worst[ok] = estimate.freqs_hz[np.nanargmax(r[:, ok], axis=0)]
    return PairDiagnostics(estimate.outputs, estimate.inputs, med, rms, frac, worst)


@dataclass(frozen=True, eq=False)
class MimoCRFit:
    """Result of :func:`fit_mimo_control_relevant`.

    Attributes
    ----------
    model : control.StateSpace
        Identified plant ``u -> [z; y]`` of order ``m nu``.
    factors_model : FrequencyResponse
        Model factors ``[Nz; Ny; D](theta)`` on the grid.
    order, nu, n_par : int
        McMillan degree ``m nu``, column degree, free real parameters.
    sigma : ndarray, shape (N,)
        ``sigma_max`` of the weighted error per line.
    hinf_fit_error : float
        ``max sigma`` (grid H-infinity of eq. (4.9), in the chosen weighting).
    hinf_fit_freq_hz : float
        Where it occurs.
    criterion_per_iteration, hinf_per_iteration : ndarray
        ``J_w`` (4.10) and the max error per Lawson iteration.
    n_iter, best_iteration : int
        Lawson iterations run and that of the model.
    stop_reason : str
        Why Lawson's iteration stopped.
    condition_number : float
        Of the last SK regression.
    stable_under_K_exp : bool
        ``u = -K_exp y`` stabilizes the model.
    closed_loop_margin : float
        Closed-loop spectral radius (discrete) or largest real part (continuous).
    observability_margin : float
        PBH margin of the realization (minimal when > 0; :mod:`inferctl.identify.mimo_model`).
    factor_pairs : PairDiagnostics or None
        Data factors minus model factors in units of the factors' std (with covariance).
    """

    model: control.StateSpace
    factors_model: FrequencyResponse
    order: int
    nu: int
    n_par: int
    sigma: NDArray[np.float64]
    hinf_fit_error: float
    hinf_fit_freq_hz: float
    criterion_per_iteration: NDArray[np.float64]
    hinf_per_iteration: NDArray[np.float64]
    n_iter: int
    best_iteration: int
    stop_reason: str
    condition_number: float
    stable_under_K_exp: bool
    closed_loop_margin: float
    observability_margin: float
    factor_pairs: PairDiagnostics | None


def _problem(setup: MimoCRSetup, nu: int, opts: MimoFitOptions) -> MimoRationalProblem:
    F = setup.factors.data
    N = F.n_freq
    q, p, m = setup.n_z, setup.n_y, setup.n_u
    c = setup.Ne2.data @ np.linalg.inv(setup.V2)                     # (N, m, p)
    L = np.concatenate([np.zeros((N, m, q), dtype=complex), c, setup.De.data], axis=2)
    S = np.ones(F.data.shape)
    if opts.weighting == "covariance":
        if F.covariance is None:
            raise DataError("weighting='covariance' needs the covariance of the factors")
        s = F.std()
        if not np.any(s > 0):
            raise DataError("weighting='covariance' needs a nonzero std of the factors")
        # entries known exactly (std 0, e.g. the u row of an input without feedback) are
        # weighted as the most precise entry of the data
        S = 1.0 / np.where(s > 0, s, np.min(s[s > 0]))
    return MimoRationalProblem(timebase_point(F.timebase, F.omega_rad_s), F.data, L,
                               np.asarray(setup.factors.W, dtype=complex), S, int(nu), q + p,
                               opts.relative_degree)


def fit_mimo_control_relevant(setup: MimoCRSetup, *, order: int,
                              options: MimoFitOptions | None = None,
                              output_names: Sequence[str] | None = None,
                              input_names: Sequence[str] | None = None) -> MimoCRFit:
    """Fit the MIMO control-relevant coprime factors (eq. (4.9)) by Lawson + SK + LM.

    Parameters
    ----------
    setup : MimoCRSetup
        Factors, ``De``, ``Ne2``, ``V2`` and ``K_exp``.
    order : int
        McMillan degree ``n``; must be a multiple of ``m`` (common column degree ``nu = n / m``).
    options : MimoFitOptions, optional
        Lawson options, relative degree, weighting.
    output_names, input_names : sequence of str, optional
        Names of the model's outputs (default: factor names without ``N``) and inputs.

    Returns
    -------
    MimoCRFit

    Raises
    ------
    DataError
        An order that is not a positive multiple of ``m``, or too high for the grid.
    """
    opts = MimoFitOptions() if options is None else options
    m = setup.n_u
    if isinstance(order, bool) or int(order) != order or order < m or order % m:
        raise DataError(f"order must be a positive multiple of the number of inputs m = {m} "
                        f"(common column degree nu = order / m), got {order!r}")
    nu = int(order) // m
    prob = _problem(setup, nu, opts)
    F = setup.factors.data
    n_num = setup.n_z + setup.n_y
    guard = mimo_guard(setup.K, n_num, setup.n_y, F.timebase)
    res = mimo_lawson_fit(prob, opts.lawson, admissible=guard)
    best = res.best
    A, B, C, D = realize_rmfd(best.basis, best.theta, n_num)
    names = list(output_names) if output_names is not None else [
        o[1:] if o.startswith("N") else o for o in F.outputs[:n_num]]
    ins = list(input_names) if input_names is not None else [f"u{i}" for i in range(m)]
    model = plant_state_space(A, B, C, D, F.timebase, outputs=names, inputs=ins)
    Acl = closed_loop_matrix(A, B, C[n_num - setup.n_y :], D[n_num - setup.n_y :], setup.K)
    if Acl is None:
        stable, margin = False, float("inf")
    else:
        st = stability_of_matrix(Acl, F.timebase, margin=1e-9)
        stable = bool(st.stable)
        margin = float(st.spectral_radius if isinstance(F.timebase, Discrete) else st.max_real_part)
    fm = F.with_data(best.model, outputs=F.outputs, inputs=F.inputs)
    k = int(np.argmax(best.sigma))
    return MimoCRFit(
        model=model, factors_model=fm, order=m * nu, nu=nu, n_par=prob.n_par, sigma=best.sigma,
        hinf_fit_error=float(best.sigma[k]), hinf_fit_freq_hz=float(F.freqs_hz[k]),
        criterion_per_iteration=res.criterion, hinf_per_iteration=res.hinf, n_iter=res.n_iter,
        best_iteration=res.best_iteration, stop_reason=res.stop_reason,
        condition_number=res.condition_number, stable_under_K_exp=stable,
        closed_loop_margin=margin, observability_margin=observability_margin(A, C),
        factor_pairs=None if F.covariance is None else pair_diagnostics(F, best.model),
    )


@dataclass(frozen=True, eq=False)
class MimoOrderScan:
    """The order scan: criterion per order and the chosen order.

    Attributes
    ----------
    orders : ndarray of int
        Orders tried (multiples of ``m``).
    hinf_fit_error : ndarray
        Grid H-infinity criterion per order (``inf`` for a failed fit).
    stable_under_K_exp : list of bool
        Stability of each fit under ``K_exp``.
    chosen_order : int
        The smallest order within ``rule.factor`` of the best among the stabilized fits.
    reason : str
        Why.
    fits : dict[int, MimoCRFit]
        The fits by order.
    """

    orders: NDArray[np.int_]
    hinf_fit_error: NDArray[np.float64]
    stable_under_K_exp: list[bool | None]
    chosen_order: int
    reason: str
    fits: dict[int, MimoCRFit]


def select_mimo_order(setup: MimoCRSetup, orders: Sequence[int], *,
                      options: MimoFitOptions | None = None, rule: OrderRule | None = None,
                      output_names: Sequence[str] | None = None,
                      input_names: Sequence[str] | None = None) -> MimoOrderScan:
    """Fit every order and choose one by :func:`~inferctl.identify.order.choose_order`.

    Parameters
    ----------
    setup : MimoCRSetup
        The coordinates of the fit.
    orders : sequence of int
        Orders to try (each a multiple of ``m``).
    options : MimoFitOptions, optional
        Fit options.
    rule : OrderRule, optional
        Selection rule (default: factor 1.2 of the best, stabilized by ``K_exp``).
    output_names, input_names : sequence of str, optional
        Passed to :func:`fit_mimo_control_relevant`.

    Returns
    -------
    MimoOrderScan

    Raises
    ------
    DataError
        No orders, or an order that is not a multiple of ``m``.
    """
    ords = sorted({int(n) for n in orders})
    if not ords:
        raise DataError("the order scan needs at least one order")
    fits: dict[int, MimoCRFit] = {}
    errs: list[float] = []
    stab: list[bool | None] = []
    failures: list[str] = []
    r = OrderRule() if rule is None else rule
    for n in ords:
        try:
            f = fit_mimo_control_relevant(setup, order=n, options=options,
                                          output_names=output_names, input_names=input_names)
        except DataError as exc:
            if "multiple of the number of inputs" in str(exc):
                raise
            errs.append(np.inf)
            stab.append(None)
            failures.append(f"order {n}: {exc}")
            continue
        fits[n] = f
        eligible = f.stable_under_K_exp or not r.require_stable
        errs.append(f.hinf_fit_error if eligible else np.inf)
        stab.append(f.stable_under_K_exp)
    e = np.asarray(errs, dtype=float)
    if not np.any(np.isfinite(e)):
        raise DataError("no order of the scan gave an eligible fit"
                        + (": " + "; ".join(failures) if failures else
                           " (none stabilized by K_exp)"))
    arr = np.asarray(ords)
    floor = 1e-9 * float(np.max(np.abs(setup.factors.data.data)))
    i, reason = choose_order(arr, e, stab, r, floor=floor)
    return MimoOrderScan(arr, e, stab, int(arr[i]), reason, fits)
