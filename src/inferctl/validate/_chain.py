"""Feed-forward assembly of state-space interconnections (no algebraic loops, states shared once).

A :class:`Chain` starts from ``n_in`` external inputs.  Each :meth:`Chain.feed` appends one
subsystem driven by a linear combination of already available signals; every signal is kept
as a pair ``(C, D)`` over the current state and the external inputs, so sums, gains and
stacks of signals are plain matrix algebra.  Used to realize the dual-Youla interconnections
(thesis eq. 6.25, 6.26) without ``control.interconnect`` and without inverting any factor.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import ShapeError
from inferctl.lti.ssops import as_statespace, ss_data

__all__ = ["Chain", "Signal"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Signal:
    """A vector signal ``C x + D w`` (``C`` may be narrower than the chain's current state)."""

    C: Array
    D: Array

    @property
    def size(self) -> int:
        """Number of rows of the signal."""
        return int(self.D.shape[0])


class Chain:
    """Builder of a feed-forward interconnection with ``n_in`` external inputs.

    Parameters
    ----------
    n_in : int
        Number of external inputs.
    dt : float
        python-control time base of every subsystem (0 continuous, ``ts`` discrete).
    """

    def __init__(self, n_in: int, dt: float) -> None:
        self.n_in = int(n_in)
        self.dt = dt
        self.A = np.zeros((0, 0))
        self.B = np.zeros((0, self.n_in))

    @property
    def nx(self) -> int:
        """Current number of states."""
        return int(self.A.shape[0])

    def _pad(self, s: Signal) -> Array:
        return np.hstack([s.C, np.zeros((s.C.shape[0], self.nx - s.C.shape[1]))])

    def input(self, *idx: int) -> Signal:
        """External inputs ``idx`` as a signal."""
        D = np.zeros((len(idx), self.n_in))
        for r, j in enumerate(idx):
            D[r, j] = 1.0
        return Signal(np.zeros((len(idx), self.nx)), D)

    def combine(self, *terms: tuple[float | Array, Signal]) -> Signal:
        """Return ``sum_k G_k s_k`` for constant gains ``G_k`` (scalars or matrices)."""
        C = None
        D = None
        for gain, s in terms:
            g = np.atleast_2d(np.asarray(gain, dtype=float))
            if g.shape == (1, 1):
                g = g[0, 0] * np.eye(s.size)
            c, d = g @ self._pad(s), g @ s.D
            C = c if C is None else C + c
            D = d if D is None else D + d
        if C is None or D is None:
            raise ShapeError("combine needs at least one term")
        return Signal(C, D)

    def vstack(self, *signals: Signal) -> Signal:
        """Stack signals on top of each other."""
        return Signal(np.vstack([self._pad(s) for s in signals]), np.vstack([s.D for s in signals]))

    def feed(self, sys: object, drive: Signal, name: str = "subsystem") -> Signal:
        """Append ``sys`` driven by ``drive``; return its output signal.

        Raises
        ------
        ShapeError
            If the number of inputs of ``sys`` differs from the rows of ``drive``.
        """
        ss = as_statespace(sys, name)
        As, Bs, Cs, Ds = ss_data(ss)
        if Bs.shape[1] != drive.size:
            raise ShapeError(f"{name} has {Bs.shape[1]} inputs, driven by {drive.size} signal rows")
        Cu, Du = self._pad(drive), drive.D
        n0, ns = self.nx, As.shape[0]
        A = np.zeros((n0 + ns, n0 + ns))
        A[:n0, :n0] = self.A
        A[n0:, :n0] = Bs @ Cu
        A[n0:, n0:] = As
        self.A = A
        self.B = np.vstack([self.B, Bs @ Du])
        C = np.hstack([Ds @ Cu, Cs])
        return Signal(C, Ds @ Du)

    def system(self, out: Signal, *, inputs: list[str], outputs: list[str]) -> control.StateSpace:
        """Return the interconnection from the external inputs to ``out``."""
        return control.ss(self.A, self.B, self._pad(out), out.D, self.dt, inputs=inputs,
                          outputs=outputs)
