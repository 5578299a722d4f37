"""Pickling of the library's results, python-control state-space systems included.

python-control's ``StateSpace`` keeps closures for its signal names and does not pickle; these
helpers pickle it by its matrices, time base and labels (a local dispatch table, no global
change).  Used by the stage cache (:mod:`inferctl.pipeline.store`) and to send tasks to a worker
process (:mod:`inferctl._parallel`).
"""

from __future__ import annotations

import copyreg
import io
import pickle
from typing import Any

import control
import numpy as np

__all__ = ["dumps"]


def _rebuild_ss(
    A: Any, B: Any, C: Any, D: Any, dt: Any, inputs: list[str], outputs: list[str], states: list[str]
) -> control.StateSpace:
    return control.ss(A, B, C, D, dt, inputs=inputs, outputs=outputs, states=states)


def _reduce_ss(sys: control.StateSpace) -> tuple[Any, tuple[Any, ...]]:
    """Pickle a python-control ``StateSpace`` by its matrices (its I/O closures do not pickle)."""
    return _rebuild_ss, (np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D),
                         sys.dt, list(sys.input_labels), list(sys.output_labels),
                         list(sys.state_labels))


class _Pickler(pickle.Pickler):
    """Pickler that knows python-control state-space systems (local dispatch table, no global change)."""

    dispatch_table = copyreg.dispatch_table.copy()
    dispatch_table[control.StateSpace] = _reduce_ss


def dumps(obj: Any) -> bytes:
    """Pickle ``obj`` (python-control systems included).

    Parameters
    ----------
    obj : object
        A stage result.

    Returns
    -------
    bytes
        The pickle.
    """
    buf = io.BytesIO()
    _Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(obj)
    return buf.getvalue()


