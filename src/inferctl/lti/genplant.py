"""The generalized plant as a validated type (thesis Fig. 3.2, eq. (A.2)).

A :class:`GeneralizedPlant` is a state-space system with a partition of its
inputs into exogenous inputs ``w`` (first ``n_w``) and controls ``u`` (last
``n_u``) and of its outputs into performance outputs ``z`` (first ``n_z``) and
measurements ``y`` (last ``n_y``)::

        [ A  | B1   B2  ]
    P = [ C1 | D11  D12 ]          (A.2)
        [ C2 | D21  D22 ]

The partition is checked on construction; the blocks are read-only properties.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import ShapeError
from inferctl.lti.timebase import TimeBase, timebase_of


@dataclass(frozen=True, eq=False)
class GeneralizedPlant:
    """State-space generalized plant ``P: (w, u) -> (z, y)`` with a validated partition.

    Parameters
    ----------
    sys : control.StateSpace
        The plant with inputs ordered ``[w; u]`` and outputs ordered ``[z; y]``.
    n_u : int
        Number of control inputs (last ``n_u`` inputs).
    n_y : int
        Number of measured outputs (last ``n_y`` outputs).
    """

    sys: control.StateSpace
    n_u: int
    n_y: int

    def __post_init__(self) -> None:
        sys = self.sys
        if not isinstance(sys, control.StateSpace):
            try:
                sys = control.ss(sys)
            except Exception as exc:
                raise ShapeError(f"GeneralizedPlant needs a state-space system, got {type(sys)}") from exc
            object.__setattr__(self, "sys", sys)
        p, m = sys.noutputs, sys.ninputs
        if not (0 < self.n_u < m):
            raise ShapeError(
                f"n_u={self.n_u} must satisfy 0 < n_u < n_inputs={m} (P has shape {p}x{m}; "
                "inputs are ordered [w; u])"
            )
        if not (0 < self.n_y < p):
            raise ShapeError(
                f"n_y={self.n_y} must satisfy 0 < n_y < n_outputs={p} (P has shape {p}x{m}; "
                "outputs are ordered [z; y])"
            )
        timebase_of(sys)  # rejects dt=True

    # -------------------------------------------------------------- dimensions
    @property
    def n_states(self) -> int:
        """Number of states."""
        return int(self.sys.nstates)

    @property
    def n_w(self) -> int:
        """Number of exogenous inputs."""
        return int(self.sys.ninputs - self.n_u)

    @property
    def n_z(self) -> int:
        """Number of performance outputs."""
        return int(self.sys.noutputs - self.n_y)

    @property
    def timebase(self) -> TimeBase:
        """Time base of the plant."""
        return timebase_of(self.sys)

    # -------------------------------------------------------------- blocks
    @property
    def A(self) -> NDArray[np.float64]:
        """State matrix."""
        return np.asarray(self.sys.A)

    @property
    def B1(self) -> NDArray[np.float64]:
        """Input matrix of ``w``."""
        return np.asarray(self.sys.B)[:, : self.n_w]

    @property
    def B2(self) -> NDArray[np.float64]:
        """Input matrix of ``u``."""
        return np.asarray(self.sys.B)[:, self.n_w :]

    @property
    def C1(self) -> NDArray[np.float64]:
        """Output matrix of ``z``."""
        return np.asarray(self.sys.C)[: self.n_z]

    @property
    def C2(self) -> NDArray[np.float64]:
        """Output matrix of ``y``."""
        return np.asarray(self.sys.C)[self.n_z :]

    @property
    def D11(self) -> NDArray[np.float64]:
        """Feedthrough ``w -> z``."""
        return np.asarray(self.sys.D)[: self.n_z, : self.n_w]

    @property
    def D12(self) -> NDArray[np.float64]:
        """Feedthrough ``u -> z``."""
        return np.asarray(self.sys.D)[: self.n_z, self.n_w :]

    @property
    def D21(self) -> NDArray[np.float64]:
        """Feedthrough ``w -> y``."""
        return np.asarray(self.sys.D)[self.n_z :, : self.n_w]

    @property
    def D22(self) -> NDArray[np.float64]:
        """Feedthrough ``u -> y``."""
        return np.asarray(self.sys.D)[self.n_z :, self.n_w :]

    def blocks(
        self,
    ) -> tuple[NDArray[np.float64], ...]:
        """Return ``(A, B1, B2, C1, C2, D11, D12, D21, D22)``."""
        return (self.A, self.B1, self.B2, self.C1, self.C2, self.D11, self.D12, self.D21, self.D22)

    @classmethod
    def from_blocks(
        cls,
        A: NDArray[np.float64],
        B1: NDArray[np.float64],
        B2: NDArray[np.float64],
        C1: NDArray[np.float64],
        C2: NDArray[np.float64],
        D11: NDArray[np.float64],
        D12: NDArray[np.float64],
        D21: NDArray[np.float64],
        D22: NDArray[np.float64],
        *,
        dt: float = 0.0,
    ) -> GeneralizedPlant:
        """Assemble from the blocks of (A.2); ``dt`` is python-control's (0 continuous, else s)."""
        B = np.hstack([B1, B2])
        C = np.vstack([C1, C2])
        D = np.block([[D11, D12], [D21, D22]])
        try:
            sys = control.ss(A, B, C, D, dt)
        except ValueError as exc:
            raise ShapeError(
                f"inconsistent blocks: A {np.shape(A)}, B1 {np.shape(B1)}, B2 {np.shape(B2)}, "
                f"C1 {np.shape(C1)}, C2 {np.shape(C2)}, D11 {np.shape(D11)}, D12 {np.shape(D12)}, "
                f"D21 {np.shape(D21)}, D22 {np.shape(D22)}"
            ) from exc
        return cls(sys, n_u=np.shape(B2)[1], n_y=np.shape(C2)[0])

    def __repr__(self) -> str:
        return (
            f"GeneralizedPlant(n_states={self.n_states}, n_w={self.n_w}, n_u={self.n_u}, "
            f"n_z={self.n_z}, n_y={self.n_y}, {self.timebase})"
        )
