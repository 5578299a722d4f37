"""Run configuration: TOML file merged over the thesis's defaults (``config/default.toml``).

All frequencies in the configuration are in Hz, times in s (the user-facing surface);
stages convert to rad/s inside.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from inferctl.errors import DataError

__all__ = ["RunConfig", "default_config", "load_config"]

_DEFAULT = "default.toml"


def default_config() -> dict[str, Any]:
    """Return the default configuration (the thesis's setup).

    Returns
    -------
    dict
        The nested dict of ``config/default.toml``.
    """
    text = resources.files("inferctl.config").joinpath(_DEFAULT).read_text(encoding="utf-8")
    return tomllib.loads(text)


def _merge(base: dict[str, Any], over: dict[str, Any], path: str = "") -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, val in over.items():
        where = f"{path}.{key}" if path else key
        if key not in base:
            raise DataError(
                f"unknown configuration key {where!r}; known keys here: {sorted(base)}"
            )
        if isinstance(base[key], dict):
            if not isinstance(val, dict):
                raise DataError(f"configuration key {where!r} must be a table")
            # an empty default table is open (e.g. twin.params): its keys are checked by the
            # stage that reads it
            out[key] = copy.deepcopy(val) if not base[key] else _merge(base[key], val, where)
        else:
            if isinstance(base[key], (int, float)) and not isinstance(base[key], bool):
                if isinstance(val, bool) or not isinstance(val, (int, float)):
                    raise DataError(f"configuration key {where!r} must be a number, got {val!r}")
            out[key] = val
    return out


@dataclass(frozen=True)
class RunConfig:
    """A validated configuration (build it with :func:`load_config`).

    Attributes
    ----------
    data : dict
        The merged nested dict (read-only by convention).
    """

    data: dict[str, Any]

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


def load_config(path: str | Path | None = None, *, overrides: dict[str, Any] | None = None) -> RunConfig:
    """Load a TOML configuration merged over the defaults.

    Parameters
    ----------
    path : str or Path, optional
        User TOML file; unknown keys raise :class:`~inferctl.errors.DataError`.
    overrides : dict, optional
        Further overrides (e.g. from the command line), merged last.

    Returns
    -------
    RunConfig
        The validated configuration.

    Raises
    ------
    DataError
        For a missing or invalid file, unknown keys or inconsistent values.

    Examples
    --------
    >>> cfg = load_config(overrides={"weights": {"beta1": 2.0}})
    >>> cfg.data["weights"]["beta1"], cfg.data["kexp"]["crossover_hz"]
    (2.0, 11.0)
    """
    cfg = default_config()
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise DataError(f"configuration file {str(p)!r} does not exist")
        try:
            user = tomllib.loads(p.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as exc:
            raise DataError(f"configuration file {str(p)!r} is not valid TOML: {exc}") from exc
        cfg = _merge(cfg, user)
    if overrides:
        cfg = _merge(cfg, overrides)
    _validate(cfg)
    return RunConfig(cfg)


def _validate(cfg: dict[str, Any]) -> None:
    ex = cfg["experiment"]
    n = ex["duration_s"] / ex["period_s"]
    if abs(n - round(n)) > 1e-9 or round(n) < 1:
        raise DataError(
            f"experiment.duration_s={ex['duration_s']} is not an integer number of periods of "
            f"experiment.period_s={ex['period_s']} ({n:.6g} periods)"
        )
    if round(n) <= ex["n_transient_periods"] + 1:
        raise DataError(
            f"experiment has {round(n)} periods; need more than n_transient_periods + 1 = "
            f"{ex['n_transient_periods'] + 1} to estimate a covariance"
        )
    if not 0 < ex["f_min_hz"] < ex["f_max_hz"]:
        raise DataError("experiment needs 0 < f_min_hz < f_max_hz")
    for sec, keys in {"kexp": ("fz_hz", "fp_hz", "fi_hz", "fr_hz", "crossover_hz"),
                      "weights": ("w1_fz_hz", "w1_fp_hz", "w1_fi_hz", "w1_fr_hz",
                                  "w1_bandwidth_hz", "tr_fb_hz", "alpha", "beta1", "beta2")}.items():
        for k in keys:
            if not cfg[sec][k] > 0:
                raise DataError(f"{sec}.{k} must be > 0, got {cfg[sec][k]!r}")
    ident = cfg["identification"]
    order = ident["order"]
    if order != "auto" and not (isinstance(order, int) and not isinstance(order, bool) and order >= 1):
        raise DataError(f'identification.order must be an integer >= 1 or "auto", got {order!r}')
    if order == "auto" and not ident["order_range"]:
        raise DataError('identification.order = "auto" needs identification.order_range = [lo, hi]')
    _validate_validation(cfg["validation"], int(ex["n_transient_periods"]))


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _validate_validation(v: dict[str, Any], n_transient: int) -> None:
    """Check the ``[validation]`` section (thesis Ch. 6)."""
    if not 0 < v["probability"] < 1:
        raise DataError(f"validation.probability must be in (0, 1), e.g. 0.99; got {v['probability']!r}")
    if v["bound"] not in ("consistent", "smallest"):
        raise DataError(f'validation.bound must be "consistent" or "smallest", got {v["bound"]!r}')
    if not _is_int(v["n_periods"]) or v["n_periods"] < n_transient + 2:
        raise DataError(f"validation.n_periods must be an integer >= experiment.n_transient_periods "
                        f"+ 2 = {n_transient + 2} (two periods for a covariance), got "
                        f"{v['n_periods']!r}")
    for k in ("max_order_u", "max_order_z"):
        if not _is_int(v[k]) or not 1 <= v[k] <= 30:
            raise DataError(f"validation.{k} must be an integer in 1..30, got {v[k]!r}")
    if not v["tightness_target"] >= 1:
        raise DataError(f"validation.tightness_target must be >= 1 (a ratio |W| / gamma), got "
                        f"{v['tightness_target']!r}")
