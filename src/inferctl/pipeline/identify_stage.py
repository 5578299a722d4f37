"""Control-relevant identification stage (thesis Ch. 4): a thin call of the library.

The method lives in :mod:`inferctl.identify` (:func:`~inferctl.identify.identify_control_relevant`);
this stage feeds it the experiment, ``K_exp`` and the weights of the run.
"""

from __future__ import annotations

from collections.abc import Callable

from inferctl.design.loop_controller import InLoopController
from inferctl.design.weights import Weights
from inferctl.identify import (
    ControlRelevantIdentification,
    FitOptions,
    IdentificationOptions,
    LawsonOptions,
    controller_row,
    identify_control_relevant,
    model_factors_shaped,
    shaped_closed_loop,
)
from inferctl.pipeline.stages import IdentificationExperiment

__all__ = ["controller_row", "model_factors_shaped", "shaped_closed_loop"]

#: Result of the identification stage (the library's result type).
IdentificationStage = ControlRelevantIdentification


def identification_stage(
    exp: IdentificationExperiment,
    kexp: InLoopController,
    weights: Weights,
    *,
    order: int | str,
    n_lawson: int,
    order_range: tuple[int, int] | None,
    progress: Callable[[float, float], None] | None = None,
) -> IdentificationStage:
    """Identify the control-relevant model (Sec. 4.4): factors (4.8), fit (4.9)-(4.10).

    Parameters
    ----------
    exp : IdentificationExperiment
        Closed-loop FRF of the experiment with ``K_exp``.
    kexp : ExperimentalController or LoopController
        The controller used in the experiment (discrete, at the twin's rate): eq. (4.4)'s
        ``K_exp``, or the controller of the previous step of an iteration (issue 21).
    weights : Weights
        The weights of the synthesis (same ``W1`` gain).
    order : int or "auto"
        Model order (thesis: 9), or ``"auto"``: the order chosen by the order scan
        (:func:`~inferctl.identify.select_order`: the smallest order whose H-infinity fit error
        is within a factor 1.2 of the best over ``order_range``, stabilized by ``K_exp``).
    n_lawson : int
        Lawson iterations (thesis: 50).
    order_range : tuple of int, optional
        ``(lo, hi)`` orders for the order-selection diagnostic (fits of at most 50 Lawson
        iterations each, stopped by the convergence test; see ``IdentificationOptions.scan``).
    progress : callable, optional
        ``progress(done, total)``, called per fitted order.

    Returns
    -------
    IdentificationStage
        :class:`~inferctl.identify.ControlRelevantIdentification`.
    """
    options = IdentificationOptions(
        order_range=order_range, fit=FitOptions(lawson=LawsonOptions(n_lawson=n_lawson))
    )
    return identify_control_relevant(exp.frf, kexp, weights, order,  # type: ignore[arg-type]
                                     options, progress=progress)
