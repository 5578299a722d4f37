"""Run configuration: TOML file merged over the thesis's defaults (``config/default.toml``).

All frequencies in the configuration are in Hz, times in s (the user-facing surface);
stages convert to rad/s inside.  Every key is checked against a typed schema
(:mod:`inferctl.pipeline.config_schema`) before anything is computed: strict types (no bool,
string or float where an integer goes; no NaN or infinity), ranges, and the cross-field rules
(band below Nyquist, crossover inside the excited grid, enough periods for a covariance, the
model order within the grid).  Every message names the key, the value, the rule and a fix.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from inferctl.errors import DataError
from inferctl.pipeline.config_schema import check_config, describe_key, resolve_plant_dir

__all__ = ["ConfigError", "RunConfig", "default_config", "load_config"]

_DEFAULT = "default.toml"


class ConfigError(DataError):
    """An invalid configuration: one message per problem, each naming key, value, rule and fix.

    Parameters
    ----------
    problems : sequence of str
        The problems found (at least one).

    Attributes
    ----------
    problems : tuple of str
        The problems, in the order of the keys.
    """

    def __init__(self, problems: tuple[str, ...] | list[str]) -> None:
        self.problems = tuple(problems)
        more = f" (and {len(self.problems) - 1} more problem(s))" if len(self.problems) > 1 else ""
        super().__init__(self.problems[0] + more)


def _default_text() -> str:
    return resources.files("inferctl.config").joinpath(_DEFAULT).read_text(encoding="utf-8")


def default_config() -> dict[str, Any]:
    """Return the default configuration (the thesis's setup).

    Returns
    -------
    dict
        The nested dict of ``config/default.toml``.
    """
    return tomllib.loads(_default_text())


def _fmt(val: Any) -> str:
    """Show a value as TOML would (short)."""
    if isinstance(val, bool):
        return "true" if val else "false"
    if isinstance(val, str):
        return f'"{val}"'
    if isinstance(val, dict):
        return "a table"
    return repr(val)


def _merge(base: dict[str, Any], over: dict[str, Any], problems: list[str], path: str = "") -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, val in over.items():
        where = f"{path}.{key}" if path else key
        if key not in base:
            problems.append(f"{where} = {_fmt(val)}: unknown configuration key; fix: use one of "
                            f"{sorted(base)} here (see 'inferctl config')")
            continue
        if isinstance(base[key], dict):
            if not isinstance(val, dict):
                problems.append(f"{where} = {_fmt(val)}: must be a table [{where}]; fix: write it as "
                                f"a [{where}] section")
                continue
            # twin.params (and any empty default table) is open: its keys are checked by the schema
            if where == "twin.params" or not base[key]:
                out[key] = {**copy.deepcopy(base[key]), **copy.deepcopy(val)}
            else:
                out[key] = _merge(base[key], val, problems, where)
        elif isinstance(val, dict) and where != "plant.channels":  # a table of channels (issue 20)
            problems.append(f"{where} = a table: must be a value, not a table; fix: write "
                            f"{where} = {_fmt(base[key])}")
        else:
            out[key] = val
    return out


@dataclass(frozen=True)
class RunConfig:
    """A validated configuration (build it with :func:`load_config`).

    Attributes
    ----------
    data : dict
        The merged nested dict (read-only by convention); values are of their schema's type
        (integers given for a float key are converted to float).
    warnings : tuple of str
        Valid but doubtful settings (e.g. few periods for the FRF covariance).
    """

    data: dict[str, Any]
    warnings: tuple[str, ...] = ()

    def section(self, name: str) -> dict[str, Any]:
        """Return a copy of one top-level section.

        Parameters
        ----------
        name : str
            Section name, e.g. ``"weights"``.

        Returns
        -------
        dict
            A deep copy.
        """
        return copy.deepcopy(self.data[name])

    @property
    def seed(self) -> int:
        """Master seed of the run."""
        return int(self.data["seed"])


def _read_toml(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    if not p.is_file():
        raise ConfigError([(f"configuration file {str(p)!r} does not exist (or is not a file); fix: "
                            "pass an existing TOML file ('inferctl config > my.toml' writes one)")])
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError([(f"configuration file {str(p)!r} is not valid TOML ({exc}); fix: correct "
                            "the syntax (compare with 'inferctl config')")]) from exc
    except OSError as exc:
        raise ConfigError([(f"configuration file {str(p)!r} cannot be read ({exc.strerror}); fix: "
                            "check its permissions")]) from exc


def load_config(path: str | Path | None = None, *, overrides: dict[str, Any] | None = None) -> RunConfig:
    """Load a TOML configuration merged over the defaults, and validate it.

    Parameters
    ----------
    path : str or Path, optional
        User TOML file; unknown keys are errors.
    overrides : dict, optional
        Further overrides (e.g. from the command line), merged last.

    Returns
    -------
    RunConfig
        The validated configuration.

    Raises
    ------
    ConfigError
        For a missing or invalid file, unknown keys, wrong types, values out of range or
        inconsistent values (a :class:`~inferctl.errors.DataError`).

    Examples
    --------
    >>> cfg = load_config(overrides={"weights": {"beta1": 2.0}})
    >>> cfg.data["weights"]["beta1"], cfg.data["kexp"]["crossover_hz"]
    (2.0, 11.0)
    """
    base = default_config()
    problems: list[str] = []
    cfg = base
    if path is not None:
        cfg = _merge(cfg, _read_toml(path), problems)
    if overrides:
        cfg = _merge(cfg, overrides, problems)
    if problems:
        raise ConfigError(problems)
    data, errors, warnings = check_config(cfg, base)
    if not errors:  # [plant] data_dir: relative to the config file's folder (issue 10)
        errors = resolve_plant_dir(data, None if path is None else Path(path).resolve().parent)
    if errors:
        raise ConfigError(errors)
    return RunConfig(data, tuple(warnings))


def default_config_text() -> str:
    """Return the default configuration as TOML with a comment per key (unit, meaning, range).

    ``[twin.params]`` lists every scalar parameter of the twin, commented out, with its
    default.

    Returns
    -------
    str
        TOML text; ``tomllib.loads`` of it equals :func:`default_config`.
    """
    lines: list[str] = []
    for raw in _default_text().splitlines():
        stripped = raw.strip()
        if not stripped or stripped.startswith(("[", "#")) or "=" not in raw:
            lines.append(raw)
            if stripped == "[twin.params]":
                lines.extend(describe_key("twin.params"))
            continue
        lines.append(raw)
    # key lines get their comment from the schema: rebuild with the section context
    out: list[str] = []
    section = ""
    for raw in lines:
        stripped = raw.strip()
        if stripped.startswith("[") and stripped.endswith("]"):
            section = stripped[1:-1]
        elif stripped and not stripped.startswith("#") and "=" in stripped:
            key = stripped.split("=", 1)[0].strip()
            full = f"{section}.{key}" if section else key
            doc = describe_key(full)
            if doc:
                out.extend(doc)
        out.append(raw)
    return "\n".join(out) + "\n"
