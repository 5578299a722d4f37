"""The MIMO stage graph, :data:`MIMO_STAGES` (issue 20): the method for any number of inputs and outputs.

``run_pipeline`` walks this tuple instead of :data:`~inferctl.pipeline.graph.STAGES` when
``[plant] channels`` is not ``"siso"`` (:func:`graph_for`), with the same runner, cache,
``results.json`` and report machinery; the SISO graph and its numbers are untouched::

    mimo_plant ── mimo_experiment ── mimo_identification ─┬─ mimo_nominal ──┬─ mimo_robust ── mimo_truth
                                                          └─ mimo_validation ┘

``mimo_truth`` grades on the twin's truth only (``truth_only``).  A comparison stage of the
configurations (SISO / ``a1_a3`` / ``over_actuated`` on the same ``z`` specification,
``robust/mimo_compare.py``, issue 20 item 6) goes after ``mimo_truth``: it needs
``mimo_plant`` and the designs of ``mimo_nominal``/``mimo_robust`` and is appended to
:data:`MIMO_STAGES` (its key in :mod:`inferctl.pipeline.mimo_keys`).
"""

from __future__ import annotations

from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import PlantSection
from inferctl.pipeline.graph import STAGES
from inferctl.pipeline.stage import Stage
from inferctl.pipeline.stage_mimo_comparison import MIMO_COMPARISON
from inferctl.pipeline.stage_mimo_experiment import MIMO_EXPERIMENT
from inferctl.pipeline.stage_mimo_identification import MIMO_IDENTIFICATION
from inferctl.pipeline.stage_mimo_nominal import MIMO_NOMINAL
from inferctl.pipeline.stage_mimo_plant import MIMO_PLANT
from inferctl.pipeline.stage_mimo_robust import MIMO_ROBUST, MIMO_TRUTH
from inferctl.pipeline.stage_mimo_validation import MIMO_VALIDATION

__all__ = ["MIMO_STAGES", "graph_for"]

#: The MIMO method, in the order it runs (the comparison stage of issue 20 item 6 goes last).
MIMO_STAGES: tuple[Stage, ...] = (
    MIMO_PLANT,
    MIMO_EXPERIMENT,
    MIMO_IDENTIFICATION,
    MIMO_NOMINAL,
    MIMO_VALIDATION,
    MIMO_ROBUST,
    MIMO_TRUTH,
    MIMO_COMPARISON,
)


def graph_for(cfg: RunConfig) -> tuple[Stage, ...]:
    """Return the stage graph of a configuration: SISO unless ``[plant] channels`` selects MIMO.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[plant] channels``.

    Returns
    -------
    tuple of Stage
        :data:`~inferctl.pipeline.graph.STAGES` or :data:`MIMO_STAGES`.

    Examples
    --------
    >>> from inferctl.pipeline.config import load_config
    >>> graph_for(load_config()) is STAGES
    True
    >>> graph_for(load_config(overrides={"plant": {"channels": "a1_a3"}}))[0].name
    'mimo_plant'
    """
    return STAGES if PlantSection.of(cfg).is_siso else MIMO_STAGES
