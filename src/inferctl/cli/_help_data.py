"""What ``inferctl --help`` shows without loading the numerical stack: a snapshot of the graph.

``inferctl --help`` and ``inferctl SUB --help`` must answer in well under a second, so the
parser cannot import :mod:`inferctl.pipeline.graph` (its stages load numpy, scipy and
python-control).  This module holds the few values the parser needs.  The test
``tests/cli/test_cli_startup.py`` checks each against its source and, when the graph
changes, fails with the regenerated text to paste here.
"""

from __future__ import annotations

__all__ = ["DEFAULT_CACHE_MAX_MB", "MIMO_STAGE_NAMES", "PLANT_KINDS", "STAGE_NAMES", "STAGE_TABLE_TEXT"]

#: :func:`inferctl.pipeline.graph.stage_names`.
STAGE_NAMES: tuple[str, ...] = (
    "plant",
    "kexp",
    "bla",
    "experiment",
    "kexp_margins",
    "weights",
    "fem_design",
    "identification",
    "best_achievable",
    "nominal",
    "checks",
    "validation",
    "robust",
)

#: ``stage_names(MIMO_STAGES)`` (:mod:`inferctl.pipeline.mimo_graph`; issue 20).
MIMO_STAGE_NAMES: tuple[str, ...] = (
    "mimo_plant",
    "mimo_experiment",
    "mimo_identification",
    "mimo_nominal",
    "mimo_validation",
    "mimo_robust",
    "mimo_truth",
    "mimo_comparison",
)

#: :func:`inferctl.pipeline.graph.stage_table_text`.
STAGE_TABLE_TEXT = "\n".join((
    "  1. plant            Ch. 2                     needs: -",
    "                      twin and engineer's FEM model",
    "  2. kexp             Sec. 4.5.2, eq. (4.19)    needs: plant",
    "                      K_exp: pilot experiment and tuning",
    "  3. bla              (not in the thesis; Pintelon and Schoukens 2012, Sec. 3.4)  needs: plant, kexp",
    "                      nonlinear-distortion detection",
    "  4. experiment       Sec. 2.2.3                needs: plant, kexp, bla",
    "                      identification experiment",
    "  5. kexp_margins     Sec. 4.5.2, Table 4.1     needs: plant, kexp, experiment",
    "                      K_exp margins",
    "  6. weights          Sec. 4.5.2, eq. (4.18)    needs: experiment",
    "                      weights",
    "  7. fem_design       Sec. 4.5.2                needs: plant, kexp, experiment, weights",
    "                      K4_NP, K9_NP on the FEM model",
    "  8. identification   Ch. 4                     needs: kexp, experiment, weights",
    "                      control-relevant identification",
    "  9. best_achievable  (not in the thesis)       needs: plant, weights",
    "                      best achievable on the twin's own model",
    "  10. nominal          Ch. 5                     needs: plant, kexp, experiment, weights, identification",  # noqa: E501
    "                      K4_NP, K9_NP on the identified model",
    "  11. checks           Ch. 4-5 (diagnostics)     needs: kexp, kexp_margins, identification, nominal",
    "                      checks and warnings",
    "  12. validation       Ch. 6, App. B             needs: plant, kexp, bla, experiment, weights, identification",  # noqa: E501
    "                      model validation (its data sets)",
    "  13. robust           Ch. 7, Table 7.1          needs: plant, kexp, experiment, weights, identification, nominal, validation",  # noqa: E501
    "                      K4_RP, K9_RP by skewed-mu D-K",
))

#: :data:`inferctl.pipeline.config_schema.PLANT_KINDS`.
PLANT_KINDS: tuple[str, ...] = ("twin", "recorded")

#: :data:`inferctl.pipeline.store.DEFAULT_CACHE_MAX_MB`.
DEFAULT_CACHE_MAX_MB = 500.0
