"""The pipeline's stage graph: every stage of the method in one ordered list, :data:`STAGES`.

The runner walks this list; the cache keys, ``results.json``, the report's sections, the
CLI's ``run --help`` and ``run --stages`` and the README's stage table
(:func:`stage_table_markdown`) are all derived from it.  A stage may read the results of
any stage before it.  Adding a stage is one module defining a :class:`~inferctl.pipeline.stage.Stage`
and one entry here (see ``docs/ARCHITECTURE.md``).
"""

from __future__ import annotations

from inferctl.errors import DataError
from inferctl.pipeline.stage import Stage
from inferctl.pipeline.stage_bla import BLA
from inferctl.pipeline.stage_checks import CHECKS
from inferctl.pipeline.stage_control import BEST, FEM_DESIGN, NOMINAL
from inferctl.pipeline.stage_experiment import EXPERIMENT, WEIGHTS
from inferctl.pipeline.stage_identification import IDENTIFICATION
from inferctl.pipeline.stage_kexp import KEXP, MARGINS
from inferctl.pipeline.stage_plant import STAGE as PLANT
from inferctl.pipeline.stage_robust import ROBUST
from inferctl.pipeline.stage_validation import VALIDATION

__all__ = ["STAGES", "stage_names", "stage_table_markdown"]

#: The method, in the order it runs.
STAGES: tuple[Stage, ...] = (
    PLANT,
    KEXP,
    BLA,
    EXPERIMENT,
    MARGINS,
    WEIGHTS,
    FEM_DESIGN,
    IDENTIFICATION,
    BEST,
    NOMINAL,
    CHECKS,
    VALIDATION,
    ROBUST,
)


def check_graph(stages: tuple[Stage, ...] = STAGES) -> None:
    """Check that names are unique and every stage needs only stages before it.

    Parameters
    ----------
    stages : tuple of Stage
        The graph.

    Returns
    -------
    None
        Nothing; raises on an inconsistent graph.

    Raises
    ------
    DataError
        On a duplicate name or a dependency on a later or unknown stage.
    """
    seen: set[str] = set()
    for st in stages:
        if st.name in seen:
            raise DataError(f"stage name {st.name!r} appears twice in the graph")
        missing = [n for n in st.needs if n not in seen]
        if missing:
            raise DataError(f"stage {st.name!r} needs {missing}, which do not run before it")
        seen.add(st.name)


def stage_names(stages: tuple[Stage, ...] = STAGES) -> tuple[str, ...]:
    """Names of the stages, in order.

    Parameters
    ----------
    stages : tuple of Stage
        The graph.

    Returns
    -------
    tuple of str
        The names.
    """
    return tuple(st.name for st in stages)


def stages_until(until: str | None, stages: tuple[Stage, ...] = STAGES) -> tuple[Stage, ...]:
    """Return the stages up to and including ``until`` (all of them for ``None``).

    Parameters
    ----------
    until : str or None
        Name of the last stage to run.
    stages : tuple of Stage
        The graph.

    Returns
    -------
    tuple of Stage
        A prefix of the graph.

    Raises
    ------
    DataError
        If ``until`` is not a stage name.
    """
    if until is None:
        return stages
    names = stage_names(stages)
    if until not in names:
        raise DataError(f"unknown stage {until!r}; the stages are {', '.join(names)}")
    return stages[: names.index(until) + 1]


def stage_table_markdown(stages: tuple[Stage, ...] = STAGES) -> str:
    """Render the README's stage table (markdown).

    Parameters
    ----------
    stages : tuple of Stage
        The graph.

    Returns
    -------
    str
        ``| stage | thesis | depends on | what |`` with one row per stage (no trailing newline).
    """
    rows = ["| stage | thesis | depends on | what |", "|---|---|---|---|"]
    for st in stages:
        deps = ", ".join(st.needs) or "-"
        what = st.what.replace("|", "\\|")
        rows.append(f"| `{st.name}` | {st.thesis} | {deps} | {what} |")
    return "\n".join(rows)


def stage_table_text(stages: tuple[Stage, ...] = STAGES) -> str:
    """Render the stage list as plain text (``inferctl run --stages`` and ``run --help``).

    Parameters
    ----------
    stages : tuple of Stage
        The graph.

    Returns
    -------
    str
        One line per stage: number, name, thesis reference, dependencies; then its label.
    """
    width = max(len(st.name) for st in stages)
    lines = []
    for k, st in enumerate(stages, 1):
        deps = ", ".join(st.needs) or "-"
        lines.append(f"  {k}. {st.name:<{width}}  {st.thesis:<24}  needs: {deps}")
        lines.append(f"     {'':<{width}}  {st.label}")
    return "\n".join(lines)

