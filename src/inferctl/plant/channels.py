"""Configurable inputs, measured outputs and performance variables of the beam (issue 20, item 1).

The setup has three voice-coil actuators a1, a2, a3 and three displacement sensors s1, s2, s3
(thesis Sec. 2.1, Fig. 2.4).  The thesis uses one loop (Fig. 1.5): input ``u = a1 = a3``,
measured ``y = (s1 + s3)/2``, performance ``z = s2``.  A :class:`Channels` selection generalizes
this to ``m`` inputs, ``p`` measured outputs and ``q`` performance variables:

* input ``j`` drives the actuator currents ``a = T_u[:, j] u_j`` (``T_u`` of shape (3, m), A per A);
* measured output ``i`` is ``y_i = C_y[i, :] s`` (``C_y`` of shape (p, 3) over the measured
  sensors ``s1, s2, s3``, m per m);
* a performance variable is either a sensor combination (a row over ``s1, s2, s3``, like
  ``z = s2``) or the beam's motion at a point, expressed with the mode shapes
  (:class:`PointMotion`: the deflection ``w(x) = sum_r W_r(x) q_r`` in m, or the slope
  ``w'(x) = sum_r W_r'(x) q_r`` in rad, the rotation of the beam at ``x``; eq. (2.15)-(2.20) for
  the shapes).  A point motion is not a sensor: the twin reports it noise-free.

The preset ``"siso"`` is the thesis's loop, with exactly the twin's arithmetic for ``u = a1 = a3``
and ``y = (s1 + s3)/2`` (:meth:`DigitalTwin.frf <inferctl.plant.twin.DigitalTwin.frf>`);
``"a1_a3"`` is the two-input, two-output loop (a1, a3 in; s1, s3 measured) and
``"over_actuated"`` adds a2 at the centre (a1, a2, a3 in; s1, s3 measured), both with
``z = s2`` (issue 20, configurations (b) and (c)).  Units: inputs in A, outputs in m (rad for a
slope).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError

__all__ = ["ACTUATORS", "CHANNEL_PRESETS", "SENSORS", "Channels", "Combination", "PointMotion",
           "channels_from_mapping"]

ACTUATORS: tuple[str, str, str] = ("a1", "a2", "a3")
"""The twin's actuators, in the order of the input matrix's rows."""
SENSORS: tuple[str, str, str] = ("s1", "s2", "s3")
"""The twin's sensors, in the order of the output rows' columns."""

PointKind = Literal["translation", "rotation"]


def _weights(w: Sequence[float], what: str) -> tuple[float, float, float]:
    try:
        t = tuple(float(v) for v in w)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{what}: weights must be three numbers, got {w!r}") from exc
    if len(t) != 3:
        raise DataError(f"{what}: weights must have 3 entries (one per actuator a1, a2, a3 or "
                        f"sensor s1, s2, s3), got {len(t)}")
    if not all(math.isfinite(v) for v in t):
        raise DataError(f"{what}: weights must be finite, got {t}")
    if not any(t):
        raise DataError(f"{what}: weights are all zero; the channel would carry no signal")
    return (t[0], t[1], t[2])


@dataclass(frozen=True)
class Combination:
    """A named linear combination of the three actuators (an input) or sensors (an output).

    Parameters
    ----------
    name : str
        Channel name (``"u"``, ``"a1"``, ``"y"``, ``"s1"``, ...).
    weights : tuple of 3 float
        Weights on ``(a1, a2, a3)`` for an input (A per A of the input) or on
        ``(s1, s2, s3)`` for an output (m per m).
    unit : str
        ``"A"`` for an input, ``"m"`` for an output.
    """

    name: str
    weights: tuple[float, float, float]
    unit: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise DataError(f"a channel needs a non-empty name, got {self.name!r}")
        object.__setattr__(self, "weights", _weights(self.weights, f"channel {self.name!r}"))


@dataclass(frozen=True)
class PointMotion:
    """The beam's deflection (m) or slope (rad) at a point, from the mode shapes.

    Parameters
    ----------
    name : str
        Channel name.
    kind : {"translation", "rotation"}
        ``w(x)`` in m or ``w'(x)`` in rad (the small rotation of the beam at ``x``).
    x_m : float
        Position along the beam in m (``0 <= x_m <= L``; the twin checks the range).
    """

    name: str
    kind: PointKind
    x_m: float

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise DataError(f"a performance variable needs a non-empty name, got {self.name!r}")
        if self.kind not in ("translation", "rotation"):
            raise DataError(f"performance variable {self.name!r}: kind must be 'translation' or "
                            f"'rotation', got {self.kind!r}")
        x = float(self.x_m)
        if not math.isfinite(x) or x < 0:
            raise DataError(f"performance variable {self.name!r}: x_m must be a finite position "
                            f">= 0 in m, got {self.x_m!r}")
        object.__setattr__(self, "x_m", x)

    @property
    def unit(self) -> str:
        """``"m"`` (translation) or ``"rad"`` (rotation)."""
        return "m" if self.kind == "translation" else "rad"


def _independent(rows: NDArray[np.float64], names: Sequence[str], what: str) -> None:
    """Raise naming the first channel that is a linear combination of the ones before it."""
    for k in range(1, rows.shape[0] + 1):
        if np.linalg.matrix_rank(rows[:k], tol=1e-9 * max(1.0, float(np.abs(rows).max()))) < k:
            raise DataError(f"{what} {names[k - 1]!r} is a linear combination of "
                            f"{list(names[:k - 1])}; the {what}s must be linearly independent "
                            "(a dependent channel cannot be identified separately)")


@dataclass(frozen=True)
class Channels:
    """The selected inputs ``u`` (m), measured outputs ``y`` (p) and performance variables ``z`` (q).

    Parameters
    ----------
    name : str
        Name of the selection (``"siso"``, ``"a1_a3"``, ...).
    inputs : tuple of Combination
        Inputs in A; input ``j`` drives ``a = weights_j * u_j``.
    outputs : tuple of Combination
        Measured outputs in m, rows over ``s1, s2, s3``.
    performance : tuple of Combination or PointMotion
        Performance variables (sensor rows, or point motions from the mode shapes).

    Raises
    ------
    DataError
        No input, output or performance variable; repeated names; linearly dependent inputs or
        outputs; wrong units.
    """

    name: str
    inputs: tuple[Combination, ...]
    outputs: tuple[Combination, ...]
    performance: tuple[Combination | PointMotion, ...]

    def __post_init__(self) -> None:
        for what, group in (("input", self.inputs), ("output", self.outputs),
                            ("performance variable", self.performance)):
            if not isinstance(group, tuple) or not group:
                raise DataError(f"channels {self.name!r}: give at least one {what} as a tuple")
        for c in self.inputs:
            if not isinstance(c, Combination) or c.unit != "A":
                raise DataError(f"channels {self.name!r}: input {getattr(c, 'name', c)!r} must be "
                                "a Combination of a1, a2, a3 in A")
        for c in self.outputs:
            if not isinstance(c, Combination) or c.unit != "m":
                raise DataError(f"channels {self.name!r}: measured output "
                                f"{getattr(c, 'name', c)!r} must be a Combination of s1, s2, s3 "
                                "in m")
        for v in self.performance:
            if not isinstance(v, (Combination, PointMotion)) or (
                    isinstance(v, Combination) and v.unit != "m"):
                raise DataError(f"channels {self.name!r}: performance variable "
                                f"{getattr(v, 'name', v)!r} must be a sensor Combination in m or "
                                "a PointMotion")
        names = [*self.input_names, *self.output_names, *self.performance_names]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise DataError(f"channels {self.name!r}: channel names must be unique, {dup} repeat "
                            "(inputs, outputs and performance variables share one name space)")
        _independent(self.input_matrix.T, self.input_names, "input")
        _independent(self.output_matrix, self.output_names, "measured output")

    # ------------------------------------------------------------------ sizes and names
    @property
    def n_inputs(self) -> int:
        """Number ``m`` of inputs."""
        return len(self.inputs)

    @property
    def n_outputs(self) -> int:
        """Number ``p`` of measured outputs."""
        return len(self.outputs)

    @property
    def n_performance(self) -> int:
        """Number ``q`` of performance variables."""
        return len(self.performance)

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the inputs."""
        return tuple(c.name for c in self.inputs)

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the measured outputs."""
        return tuple(c.name for c in self.outputs)

    @property
    def performance_names(self) -> tuple[str, ...]:
        """Names of the performance variables."""
        return tuple(c.name for c in self.performance)

    @property
    def units(self) -> dict[str, str]:
        """Unit of every channel by name (A, m or rad)."""
        return {c.name: c.unit for c in (*self.inputs, *self.outputs, *self.performance)}

    @property
    def input_matrix(self) -> NDArray[np.float64]:
        """``T_u`` of shape (3, m): actuator currents ``a = T_u u`` (A per A)."""
        return np.array([c.weights for c in self.inputs], dtype=float).T

    @property
    def output_matrix(self) -> NDArray[np.float64]:
        """``C_y`` of shape (p, 3): measured outputs ``y = C_y s`` (m per m)."""
        return np.array([c.weights for c in self.outputs], dtype=float)

    @property
    def is_siso(self) -> bool:
        """True for one input, one measured output and one performance variable."""
        return self.n_inputs == self.n_outputs == self.n_performance == 1

    # ------------------------------------------------------------------ presets
    @classmethod
    def preset(cls, name: str) -> Channels:
        """Return a named selection: ``"siso"``, ``"a1_a3"`` or ``"over_actuated"`` (:data:`CHANNEL_PRESETS`).

        Parameters
        ----------
        name : str
            The preset.

        Returns
        -------
        Channels
            The selection.

        Raises
        ------
        DataError
            For an unknown name (the message lists the presets).

        Examples
        --------
        >>> ch = Channels.preset("over_actuated")
        >>> ch.input_names, ch.output_names, ch.performance_names
        (('a1', 'a2', 'a3'), ('s1', 's3'), ('z',))
        """
        try:
            return CHANNEL_PRESETS[name]
        except (KeyError, TypeError):
            raise DataError(f"unknown channel preset {name!r}; choose one of "
                            f"{sorted(CHANNEL_PRESETS)} or give the channels as a table") from None


def _actuator(name: str) -> Combination:
    return Combination(name, tuple(float(a == name) for a in ACTUATORS), "A")  # type: ignore[arg-type]


def _sensor(name: str, as_name: str | None = None) -> Combination:
    return Combination(as_name or name, tuple(float(s == name) for s in SENSORS), "m")  # type: ignore[arg-type]


_SISO_U = Combination("u", (1.0, 0.0, 1.0), "A")
_SISO_Y = Combination("y", (0.5, 0.0, 0.5), "m")
_Z_S2 = _sensor("s2", "z")

CHANNEL_PRESETS: dict[str, Channels] = {
    "siso": Channels("siso", (_SISO_U,), (_SISO_Y,), (_Z_S2,)),
    "a1_a3": Channels("a1_a3", (_actuator("a1"), _actuator("a3")),
                      (_sensor("s1"), _sensor("s3")), (_Z_S2,)),
    "over_actuated": Channels("over_actuated", tuple(_actuator(a) for a in ACTUATORS),
                              (_sensor("s1"), _sensor("s3")), (_Z_S2,)),
}
"""The thesis's loop (u = a1 = a3, y = (s1 + s3)/2, z = s2) and issue 20's configurations (b), (c)."""


def _parse_item(item: Any, what: str, kind: Literal["input", "output", "performance"]
                ) -> Combination | PointMotion:
    names = ACTUATORS if kind == "input" else SENSORS
    unit = "A" if kind == "input" else "m"
    if isinstance(item, str):
        if item in names:
            return _actuator(item) if kind == "input" else _sensor(item)
        raise DataError(f"{what}: unknown channel {item!r}; name one of {list(names)} or give a "
                        "table {name, weights}" + (" or {name, kind, x_m}"
                                                   if kind == "performance" else ""))
    if not isinstance(item, Mapping):
        raise DataError(f"{what}: a channel is a name or a table, got {type(item).__name__}")
    keys = set(item)
    if kind == "performance" and {"kind", "x_m"} <= keys:
        extra = keys - {"name", "kind", "x_m"}
        if extra:
            raise DataError(f"{what}: unknown key(s) {sorted(extra)} (allowed: name, kind, x_m)")
        return PointMotion(str(item.get("name", f"{item['kind']}@{item['x_m']}")), item["kind"],
                           float(item["x_m"]))
    if keys != {"name", "weights"}:
        raise DataError(f"{what}: a combination table has exactly the keys name, weights (over "
                        f"{list(names)}), got {sorted(keys)}")
    return Combination(str(item["name"]), item["weights"], unit)


def channels_from_mapping(table: Mapping[str, Any] | str) -> Channels:
    """Build a :class:`Channels` from a preset name or a table (the ``[plant.channels]`` form).

    Parameters
    ----------
    table : str or mapping
        A preset name, or a mapping with ``inputs``, ``outputs``, ``performance`` (lists of
        channel names such as ``"a1"``/``"s2"``, or tables ``{name, weights}``, or for a
        performance variable ``{name, kind, x_m}``) and optionally ``name``.

    Returns
    -------
    Channels
        The checked selection.

    Raises
    ------
    DataError
        Unknown preset or channel, missing or unknown keys, bad weights (each message names the
        entry).

    Examples
    --------
    >>> ch = channels_from_mapping({"inputs": ["a1", "a3"], "outputs": ["s1", "s3"],
    ...                             "performance": [{"name": "w_c", "kind": "translation",
    ...                                              "x_m": 0.25}]})
    >>> ch.input_matrix.tolist(), ch.units["w_c"]
    ([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]], 'm')
    """
    if isinstance(table, str):
        return Channels.preset(table)
    if not isinstance(table, Mapping):
        raise DataError(f"channels must be a preset name or a table, got {type(table).__name__}")
    extra = set(table) - {"name", "inputs", "outputs", "performance"}
    if extra:
        raise DataError(f"channels: unknown key(s) {sorted(extra)}; allowed: name, inputs, "
                        "outputs, performance")
    groups: dict[str, tuple[Any, ...]] = {}
    for key, kind in (("inputs", "input"), ("outputs", "output"), ("performance", "performance")):
        items = table.get(key)
        if isinstance(items, (str, Mapping)) or not isinstance(items, Sequence) or not items:
            raise DataError(f"channels.{key} must be a non-empty list of channels, got {items!r}")
        groups[key] = tuple(_parse_item(it, f"channels.{key}[{i}]", kind)  # type: ignore[arg-type]
                            for i, it in enumerate(items))
    return Channels(str(table.get("name", "custom")), groups["inputs"], groups["outputs"],
                    groups["performance"])
