"""inferctl.pipeline: the main job as a declarative stage graph, cached stage by stage.

- :data:`STAGES` (:mod:`~inferctl.pipeline.graph`): every stage of the method in one list of
  :class:`Stage` records; :func:`run_pipeline` walks it.
- :func:`load_config`, :class:`RunConfig`: the TOML configuration over the thesis's defaults.
- :class:`StageCache`: the on-disk cache keyed by each stage's inputs and the source digest.

The names are loaded on first use (PEP 562 ``__getattr__``): importing a light submodule
(``inferctl.pipeline.progress``) does not load the whole numerical stack.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from inferctl.pipeline.config import RunConfig, default_config, load_config
    from inferctl.pipeline.graph import (
        STAGES,
        stage_names,
        stage_table_markdown,
        stage_table_text,
        stages_until,
    )
    from inferctl.pipeline.run import RunResult, run_pipeline
    from inferctl.pipeline.stage import Stage, StageInputs
    from inferctl.pipeline.store import StageCache

#: Public name -> the submodule that defines it (imported on first access).
_LAZY: dict[str, str] = {
    "STAGES": "inferctl.pipeline.graph",
    "RunConfig": "inferctl.pipeline.config",
    "RunResult": "inferctl.pipeline.run",
    "Stage": "inferctl.pipeline.stage",
    "StageCache": "inferctl.pipeline.store",
    "StageInputs": "inferctl.pipeline.stage",
    "default_config": "inferctl.pipeline.config",
    "load_config": "inferctl.pipeline.config",
    "run_pipeline": "inferctl.pipeline.run",
    "stage_names": "inferctl.pipeline.graph",
    "stage_table_markdown": "inferctl.pipeline.graph",
    "stage_table_text": "inferctl.pipeline.graph",
    "stages_until": "inferctl.pipeline.graph",
}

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


def __getattr__(name: str) -> Any:
    """Import a public name's submodule on first access (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'inferctl.pipeline' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
