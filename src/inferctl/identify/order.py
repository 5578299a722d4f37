"""Model-order selection by the control-relevant criterion (thesis Sec. 4.5.3: order 9).

The grid H-infinity fit error of eq. (4.9) is computed for a range of orders
(:func:`select_order`); the chosen order is the smallest one whose error is within a
factor of the best over the range, the point where more parameters stop paying
(:func:`choose_order`, rule :class:`OrderRule`), with the reason stated in the result.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.errors import DataError
from inferctl.identify.crfactors import CRFactors
from inferctl.identify.fit import CRFit, FitOptions, fit_control_relevant
from inferctl.lti.frd import FrequencyResponse

__all__ = ["RESTARTS", "OrderRule", "OrderSelection", "choose_order", "select_order"]

#: Errors below this fraction of the largest data factor count as equal (round-off level).
_ROUNDOFF_FLOOR = 1e-9


@dataclass(frozen=True)
class OrderRule:
    """The order-selection rule of :func:`choose_order`.

    Attributes
    ----------
    factor : float
        An order is acceptable when its error is ``<= factor * min(errors)`` (plus a
        round-off floor of 1e-9 times the largest data factor); ``>= 1``.
    require_stable : bool
        Only orders whose fit is stabilized by ``K_exp`` are eligible (when ``K_exp`` is given).
    monotone_tol : float
        An order whose error exceeds ``(1 + monotone_tol)`` times the best error of the lower
        orders is refitted from other starts (:data:`RESTARTS`) and the best fit kept: a model
        of order ``n`` is one of order ``n + 1`` with a cancelling pole-zero pair, so more
        parameters cannot fit worse at the optimum.
    """

    factor: float = 1.2
    require_stable: bool = True
    monotone_tol: float = 0.05

    def __post_init__(self) -> None:
        if not self.factor >= 1:
            raise DataError(f"factor must be >= 1, got {self.factor}")


@dataclass(frozen=True, eq=False)
class OrderSelection:
    """Criterion against order and the chosen order.

    Attributes
    ----------
    orders : ndarray of int
        Orders tried.
    hinf_fit_error : ndarray
        Grid H-infinity fit error (eq. (4.9)) per order (``inf`` if the fit failed or, with
        ``require_stable``, is not stabilized by ``K_exp``).
    stable_under_K_exp : list of bool or None
        Closed-loop stability of each fit with ``K_exp`` (``None`` if not checked).
    chosen_order : int
        Selected order.
    reason : str
        Why it was selected.
    fits : dict[int, CRFit]
        The fits, by order.
    restarted : tuple of int
        Orders refitted from other starts because they fitted worse than a lower order.
    non_monotone : tuple of int
        Orders still worse than a lower order after the restarts.
    """

    orders: NDArray[np.int_]
    hinf_fit_error: NDArray[np.float64]
    stable_under_K_exp: list[bool | None]
    chosen_order: int
    reason: str
    fits: dict[int, CRFit]
    restarted: tuple[int, ...] = ()
    non_monotone: tuple[int, ...] = ()


#: Other starts of a refit (changes of the Lawson options): a gentler exponent, extra SK
#: candidates in the warm-started iterations, and both with twice the iterations.
RESTARTS: tuple[dict[str, float], ...] = (
    {"exponent": 0.5},
    {"max_sk_inner": 5},
    {"exponent": 0.5, "max_sk_inner": 5, "n_lawson_factor": 2.0},
)


def _restart_options(options: FitOptions | None, change: dict[str, float]) -> FitOptions:
    o = FitOptions() if options is None else options
    kw: dict[str, float | int] = {k: v for k, v in change.items() if k != "n_lawson_factor"}
    if "max_sk_inner" in kw:
        kw["max_sk_inner"] = int(kw["max_sk_inner"])
    if "n_lawson_factor" in change:
        kw["n_lawson"] = int(o.lawson.n_lawson * change["n_lawson_factor"])
    return replace(o, lawson=replace(o.lawson, **kw))  # type: ignore[arg-type]


def choose_order(
    orders: NDArray[np.int_],
    errors: NDArray[np.float64],
    stable: Sequence[bool | None],
    rule: OrderRule,
    *,
    floor: float = 0.0,
) -> tuple[int, str]:
    """Apply the selection rule: the smallest order within ``rule.factor`` of the best error.

    Parameters
    ----------
    orders : ndarray of int
        Orders, ascending.
    errors : ndarray
        Error per order (``inf`` for ineligible orders); at least one finite.
    stable : sequence of bool or None
        Stability under ``K_exp`` per order (for the reason text).
    rule : OrderRule
        The rule.
    floor : float
        Absolute round-off floor added to the threshold.

    Returns
    -------
    index : int
        Index of the chosen order in ``orders``.
    reason : str
        Why it was chosen.
    """
    best = float(np.min(errors))
    ok = np.flatnonzero(errors <= rule.factor * best + floor)
    i = int(ok[0])
    n_best = int(orders[int(np.argmin(errors))])
    reason = (
        f"smallest order with grid H-infinity fit error {errors[i]:.4g} within a factor "
        f"{rule.factor:g} of the best {best:.4g} (order {n_best}) over orders {orders.tolist()}"
    )
    if rule.require_stable and any(s is False for s in stable):
        reason += "; orders not stabilized by K_exp were excluded"
    return i, reason


def select_order(
    factors: CRFactors,
    De: FrequencyResponse,
    Ne2: FrequencyResponse,
    V2: ArrayLike = 1.0,
    *,
    orders: Sequence[int],
    options: FitOptions | None = None,
    rule: OrderRule | None = None,
    K_exp: control.LTI | None = None,
    shaping: ArrayLike | None = None,
    output_names: Sequence[str] | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> OrderSelection:
    """Fit every order in ``orders`` and choose one by ``rule`` (:func:`choose_order`).

    Parameters
    ----------
    factors, De, Ne2, V2
        As for :func:`~inferctl.identify.fit.fit_control_relevant`.
    orders : sequence of int
        Orders to try (ascending after sorting).
    options : FitOptions, optional
        Options of every fit (default :class:`~inferctl.identify.fit.FitOptions`).
    rule : OrderRule, optional
        Selection rule (default :class:`OrderRule`: factor 1.2, stabilized fits only).
    K_exp, shaping, output_names
        Passed to :func:`~inferctl.identify.fit.fit_control_relevant`.
    progress : callable, optional
        Called as ``progress(done, total)`` after each order.

    Returns
    -------
    OrderSelection

    Raises
    ------
    DataError
        If ``orders`` is empty or no order could be fitted (each failure message is included).
    """
    r = OrderRule() if rule is None else rule
    ords = np.array(sorted({int(o) for o in orders}), dtype=int)
    if ords.size == 0:
        raise DataError("orders must contain at least one order")
    errs = np.full(ords.size, np.inf)
    stab: list[bool | None] = []
    fits: dict[int, CRFit] = {}
    failures: list[str] = []
    restarted: list[int] = []
    non_mono: list[int] = []

    def eligible(f: CRFit) -> bool:
        return not (r.require_stable and f.stable_under_K_exp is False)

    for i, n in enumerate(ords):
        try:
            f = fit_control_relevant(factors, De, Ne2, V2, order=int(n), options=options, K_exp=K_exp,
                                     shaping=shaping, output_names=output_names)
        except DataError as exc:
            failures.append(f"order {n}: {exc}")
            stab.append(None)
            continue
        lower = float(np.min(errs[:i])) if i else np.inf
        err = f.hinf_fit_error if eligible(f) else np.inf
        if np.isfinite(lower) and err > (1 + r.monotone_tol) * lower:
            restarted.append(int(n))
            for change in RESTARTS:  # best of several starts
                try:
                    g = fit_control_relevant(factors, De, Ne2, V2, order=int(n),
                                             options=_restart_options(options, change),
                                             K_exp=K_exp, shaping=shaping,
                                             output_names=output_names)
                except DataError:
                    continue
                if eligible(g) and g.hinf_fit_error < err:
                    f, err = g, g.hinf_fit_error
                if err <= (1 + r.monotone_tol) * lower:
                    break
            if err > (1 + r.monotone_tol) * lower:
                non_mono.append(int(n))
        fits[int(n)] = f
        stab.append(f.stable_under_K_exp)
        errs[i] = err
        if progress is not None:
            progress(i + 1, ords.size + 1)
    if not np.any(np.isfinite(errs)):
        raise DataError("no order could be fitted (or none is stabilized by K_exp): " + "; ".join(failures))
    # errors at round-off level are equal: an absolute floor of 1e-9 of the data scale keeps
    # the rule from preferring order n+1 over n for 8e-13 against 1.1e-12 on exact data
    floor = _ROUNDOFF_FLOOR * float(np.max(np.abs(factors.data.data)))
    i, reason = choose_order(ords, errs, stab, r, floor=floor)
    if non_mono:
        reason += f"; orders {non_mono} fit worse than a lower order even after restarts"
    return OrderSelection(ords, errs, stab, int(ords[i]), reason, fits, tuple(restarted),
                          tuple(non_mono))
