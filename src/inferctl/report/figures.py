"""Typed payloads of the controller figures: one ``to_json`` (the stages) and one ``from_json`` (the report).

The figures of the controllers (Fig. 4.9, 5.1, 7.1), their closed loops (Fig. 4.10, 5.2, 7.2)
and their step responses (Fig. 4.11, 5.4/5.5, 7.3/7.4) are written to ``results["figures"]``
by the stages and read back by the report sections.  Their flat keys (``K9_NP_K1``,
``K9_NP_rz_z_model``, ``K9_NP_z_twin``, ...) are spelled in this module only: a stage builds a
payload and calls :meth:`to_json`, a section calls :meth:`from_json` and reads typed fields.
Frequencies in Hz, times in s.

Two more payloads replace keys that were built by formatting strings: the fine-grid response
of a model (:class:`FineResponse`, Fig. 2.5 and 4.17: ``{"freqs_hz", "Gz", "Gy"}`` under one
key, instead of ``Gz_model_fine``) and the per-iteration snapshots of Lawson's iteration
(:class:`Snapshots`, Fig. 4.15/4.16: ``{"iterations": [k], "values": [array]}`` instead of
``it<k>`` keys).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

__all__ = ["ClosedLoopFigure", "ControllerFigure", "FigurePayload", "FineResponse", "Snapshots",
           "StepFigure"]

#: Suffixes of the flat keys.
_K1, _K2 = "_K1", "_K2"
_RZ_Z, _RZ_Y, _RZ_Z_TRUTH = "_rz_z_model", "_rz_y_model", "_rz_z_truth_mag"
_Z, _Y = "_z_", "_y_"


def _key(name: str, suffix: str) -> str:
    return name + suffix


P = TypeVar("P", bound="FigurePayload")


class FigurePayload:
    """Base of the payloads: :meth:`to_json` for the stages, :meth:`from_json` for the report.

    A payload class implements ``_write(self) -> dict`` and ``_read(cls, d) -> payload``;
    the two public methods are documented here once.
    """

    def _write(self) -> dict[str, Any]:  # pragma: no cover - every payload overrides it
        raise NotImplementedError

    @classmethod
    def _read(cls: type[P], d: Mapping[str, Any]) -> P:  # pragma: no cover - overridden
        raise NotImplementedError

    def to_json(self) -> dict[str, Any]:
        """Return the ``results.json`` form of the payload (arrays as they are).

        Returns
        -------
        dict
            The figure data (or the figure part) as the class docstring describes it.
        """
        return self._write()

    @classmethod
    def from_json(cls: type[P], d: Mapping[str, Any]) -> P:
        """Read the form of :meth:`to_json` back.

        Parameters
        ----------
        d : Mapping
            The figure data of ``results.json``.

        Returns
        -------
        FigurePayload
            The payload.
        """
        return cls._read(d)


@dataclass(frozen=True, eq=False)
class ControllerFigure(FigurePayload):
    """Frequency responses of controllers (Fig. 4.9, 5.1, 7.1).

    Attributes
    ----------
    freqs_hz : array_like
        Grid (Hz).
    responses : dict
        ``{name: K}`` for a one-input controller, ``{name: (K1, K2)}`` for ``[K1 K2]``.

    Its ``results.json`` form: ``freqs_hz`` and ``name`` or ``name_K1``, ``name_K2``.
    """

    freqs_hz: Any
    responses: dict[str, Any] = field(default_factory=dict)

    def _write(self) -> dict[str, Any]:
        out: dict[str, Any] = {"freqs_hz": self.freqs_hz}
        for name, K in self.responses.items():
            if isinstance(K, tuple):
                out[_key(name, _K1)], out[_key(name, _K2)] = K
            else:
                out[name] = K
        return out

    @classmethod
    def _read(cls, d: Mapping[str, Any]) -> ControllerFigure:
        resp: dict[str, Any] = {}
        for key, v in d.items():
            if key == "freqs_hz" or key.endswith(_K2):
                continue
            if key.endswith(_K1):
                name = key[: -len(_K1)]
                resp[name] = (v, d[_key(name, _K2)])
            else:
                resp[key] = v
        return cls(d["freqs_hz"], resp)


@dataclass(frozen=True, eq=False)
class ClosedLoopFigure(FigurePayload):
    """Closed loops ``r_z -> [z; y]`` of controllers on a model, and ``|r_z -> z|`` on the truth.

    Attributes
    ----------
    freqs_hz : array_like
        Grid (Hz).
    model : dict
        ``{name: (r_z -> z, r_z -> y)}`` on the model (complex).
    truth_mag : dict
        ``{name: |r_z -> z|}`` on the plant's exact FRF (empty without truth).

    Its ``results.json`` form: ``freqs_hz``, ``name_rz_z_model``, ``name_rz_y_model``,
    ``name_rz_z_truth_mag``.
    """

    freqs_hz: Any
    model: dict[str, tuple[Any, Any]] = field(default_factory=dict)
    truth_mag: dict[str, Any] = field(default_factory=dict)

    def _write(self) -> dict[str, Any]:
        out: dict[str, Any] = {"freqs_hz": self.freqs_hz}
        for name, (z, y) in self.model.items():
            out[_key(name, _RZ_Z)], out[_key(name, _RZ_Y)] = z, y
        for name, mag in self.truth_mag.items():
            out[_key(name, _RZ_Z_TRUTH)] = mag
        return out

    @classmethod
    def _read(cls, d: Mapping[str, Any]) -> ClosedLoopFigure:
        model = {k[: -len(_RZ_Z)]: (v, d[_key(k[: -len(_RZ_Z)], _RZ_Y)])
                 for k, v in d.items() if k.endswith(_RZ_Z)}
        truth = {k[: -len(_RZ_Z_TRUTH)]: v for k, v in d.items() if k.endswith(_RZ_Z_TRUTH)}
        return cls(d["freqs_hz"], model, truth)


@dataclass(frozen=True, eq=False)
class StepFigure(FigurePayload):
    """Step responses of controllers: simulated on the model, run on the twin.

    Attributes
    ----------
    t_s : array_like
        Time (s).
    runs : dict
        ``{where: {name: (z, y)}}`` with ``where`` ``"model"`` or ``"twin"``.

    Its ``results.json`` form: ``t_s``, ``name_z_model``, ``name_y_model``, ``name_z_twin``,
    ``name_y_twin``.
    """

    t_s: Any
    runs: dict[str, dict[str, tuple[Any, Any]]] = field(default_factory=dict)

    def on(self, where: str) -> dict[str, tuple[Any, Any]]:
        """Return ``{name: (z, y)}`` of the runs on ``where`` (``"model"`` or ``"twin"``)."""
        return dict(self.runs.get(where, {}))

    def _write(self) -> dict[str, Any]:
        out: dict[str, Any] = {"t_s": self.t_s}
        for where, runs in self.runs.items():
            out.update({_key(k, _Z + where): z for k, (z, _) in runs.items()})
            out.update({_key(k, _Y + where): y for k, (_, y) in runs.items()})
        return out

    @classmethod
    def _read(cls, d: Mapping[str, Any]) -> StepFigure:
        runs: dict[str, dict[str, tuple[Any, Any]]] = {}
        for where in ("model", "twin"):
            sz = _Z + where
            names = [k[: -len(sz)] for k in d if k.endswith(sz)]
            if names:
                runs[where] = {n: (d[_key(n, sz)], d[_key(n, _Y + where)]) for n in names}
        return cls(d["t_s"], runs)


@dataclass(frozen=True, eq=False)
class FineResponse(FigurePayload):
    """Response ``u -> [z; y]`` of a model on a fine log grid (Fig. 2.5, 4.17).

    The stages evaluate models on a fine grid so that a lightly damped peak between two data
    lines is drawn, not flattened.

    Attributes
    ----------
    freqs_hz : array_like
        The fine grid (Hz).
    Gz, Gy : array_like
        The complex responses ``u -> z`` and ``u -> y`` (m/A) on that grid.

    Its ``results.json`` form: ``{"freqs_hz", "Gz", "Gy"}`` (a figure's ``fine`` entry).
    """

    freqs_hz: Any
    Gz: Any
    Gy: Any

    def _write(self) -> dict[str, Any]:
        return {"freqs_hz": self.freqs_hz, "Gz": self.Gz, "Gy": self.Gy}

    @classmethod
    def _read(cls, d: Mapping[str, Any]) -> FineResponse:
        return cls(d["freqs_hz"], d["Gz"], d["Gy"])


@dataclass(frozen=True, eq=False)
class Snapshots(FigurePayload):
    """Per-iteration snapshots of a curve (Fig. 4.15 Lawson weights, Fig. 4.16 fit error).

    Attributes
    ----------
    iterations : tuple of int
        The iterations (1-based, increasing).
    values : tuple of array_like
        One curve per iteration, on the figure's ``freqs_hz``.

    Its ``results.json`` form: ``{"iterations": [k], "values": [curve]}`` (a figure's
    ``snapshots`` entry).
    """

    iterations: tuple[int, ...]
    values: tuple[Any, ...]

    @classmethod
    def of(cls, snaps: Mapping[int, Any], max_iteration: int | None = None) -> Snapshots:
        """Collect ``{k: curve}`` in increasing ``k``, keeping ``k <= max_iteration`` if given.

        Parameters
        ----------
        snaps : Mapping
            ``{iteration: curve}``.
        max_iteration : int, optional
            The last iteration that ran (snapshots of later ones are dropped).

        Returns
        -------
        Snapshots
            The payload.
        """
        ks = tuple(sorted(int(k) for k in snaps if max_iteration is None or int(k) <= max_iteration))
        return cls(ks, tuple(snaps[k] for k in ks))

    def items(self) -> list[tuple[int, Any]]:
        """Return ``[(iteration, curve)]`` in increasing iteration.

        Returns
        -------
        list of tuple
            The snapshots.
        """
        return list(zip(self.iterations, self.values, strict=True))

    def _write(self) -> dict[str, Any]:
        return {"iterations": list(self.iterations), "values": list(self.values)}

    @classmethod
    def _read(cls, d: Mapping[str, Any]) -> Snapshots:
        return cls(tuple(int(k) for k in d["iterations"]), tuple(d["values"]))
