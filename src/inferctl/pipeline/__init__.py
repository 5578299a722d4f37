"""inferctl.pipeline: the main job as a declarative stage graph, cached stage by stage.

- :data:`STAGES` (:mod:`~inferctl.pipeline.graph`): every stage of the method in one list of
  :class:`Stage` records; :func:`run_pipeline` walks it.
- :func:`load_config`, :class:`RunConfig`: the TOML configuration over the thesis's defaults.
- :class:`StageCache`: the on-disk cache keyed by each stage's inputs and the source digest.
"""

from inferctl.pipeline.config import RunConfig, default_config, load_config
from inferctl.pipeline.graph import STAGES, stage_names, stage_table_markdown, stage_table_text, stages_until
from inferctl.pipeline.run import RunResult, run_pipeline
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.store import StageCache

__all__ = [
    "STAGES",
    "RunConfig",
    "RunResult",
    "Stage",
    "StageCache",
    "StageInputs",
    "default_config",
    "load_config",
    "run_pipeline",
    "stage_names",
    "stage_table_markdown",
    "stage_table_text",
    "stages_until",
]
