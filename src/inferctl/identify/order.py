"""Model-order selection by the control-relevant criterion (thesis Sec. 4.5.3: order 9).

The grid H-infinity fit error of eq. (4.9) is computed for a range of orders; the chosen
order is the smallest one whose error is within ``factor`` of the best error over the range
(the point where more parameters stop paying), with the reason stated in the result.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.errors import DataError
from inferctl.identify.crfactors import CRFactors
from inferctl.identify.fit import CRFit, fit_control_relevant
from inferctl.lti.frd import FrequencyResponse


@dataclass(frozen=True, eq=False)
class OrderSelection:
    """Criterion against order and the chosen order.

    Attributes
    ----------
    orders : ndarray of int
        Orders tried.
    hinf_fit_error : ndarray
        Grid H-infinity fit error (eq. (4.9)) per order (``inf`` if the fit failed).
    stable_under_K_exp : list of bool or None
        Closed-loop stability of each fit with ``K_exp`` (``None`` if not checked).
    chosen_order : int
        Selected order.
    reason : str
        Why it was selected.
    fits : dict[int, CRFit]
        The fits, by order.
    """

    orders: NDArray[np.int_]
    hinf_fit_error: NDArray[np.float64]
    stable_under_K_exp: list[bool | None]
    chosen_order: int
    reason: str
    fits: dict[int, CRFit]


def select_order(
    factors: CRFactors,
    De: FrequencyResponse,
    Ne2: FrequencyResponse,
    V2: ArrayLike = 1.0,
    *,
    orders: Sequence[int],
    factor: float = 1.2,
    require_stable: bool = True,
    progress: Callable[[float, float], None] | None = None,
    **fit_kwargs: object,
) -> OrderSelection:
    """Fit every order in ``orders`` and choose the smallest one within ``factor`` of the best.

    Parameters
    ----------
    factors, De, Ne2, V2
        As for :func:`~inferctl.identify.fit.fit_control_relevant`.
    orders : sequence of int
        Orders to try (ascending after sorting).
    factor : float
        An order is acceptable when its error is ``<= factor * min(errors)`` (plus a round-off
        floor of 1e-9 times the largest data factor).
    require_stable : bool
        With ``K_exp`` in ``fit_kwargs``: only orders whose fit is stabilized by ``K_exp``
        are eligible.
    progress : callable, optional
        Called as ``progress(done, total)`` after each order.
    **fit_kwargs
        Passed to :func:`~inferctl.identify.fit.fit_control_relevant`.

    Raises
    ------
    DataError
        If no order could be fitted (each failure message is included).
    """
    ords = np.array(sorted({int(o) for o in orders}), dtype=int)
    if ords.size == 0:
        raise DataError("orders must contain at least one order")
    if factor < 1:
        raise DataError(f"factor must be >= 1, got {factor}")
    errs = np.full(ords.size, np.inf)
    stab: list[bool | None] = []
    fits: dict[int, CRFit] = {}
    failures: list[str] = []
    for i, n in enumerate(ords):
        try:
            f = fit_control_relevant(factors, De, Ne2, V2, order=int(n), **fit_kwargs)  # type: ignore[arg-type]
        except DataError as exc:
            failures.append(f"order {n}: {exc}")
            stab.append(None)
            continue
        fits[int(n)] = f
        stab.append(f.stable_under_K_exp_)
        if not (require_stable and f.stable_under_K_exp_ is False):
            errs[i] = f.hinf_fit_error_
        if progress is not None:
            progress(i + 1, ords.size + 1)
    if not np.any(np.isfinite(errs)):
        raise DataError("no order could be fitted (or none is stabilized by K_exp): " + "; ".join(failures))
    best = float(np.min(errs))
    # errors at round-off level are equal: an absolute floor of 1e-9 of the data scale keeps
    # the rule from preferring order n+1 over n for 8e-13 against 1.1e-12 on exact data
    floor = 1e-9 * float(np.max(np.abs(factors.data.data)))
    ok = np.flatnonzero(errs <= factor * best + floor)
    i = int(ok[0])
    n_best = int(ords[int(np.argmin(errs))])
    reason = (
        f"smallest order with grid H-infinity fit error {errs[i]:.4g} within a factor {factor:g} "
        f"of the best {best:.4g} (order {n_best}) over orders {ords.tolist()}"
    )
    if require_stable and any(s is False for s in stab):
        reason += "; orders not stabilized by K_exp were excluded"
    return OrderSelection(ords, errs, stab, int(ords[i]), reason, fits)
