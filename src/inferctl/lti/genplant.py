"""The generalized plant: one partitioned state-space type for every synthesis and LFT.

A :class:`GeneralizedPlant` is a state-space system whose inputs are split into exogenous
inputs ``w`` (first ``n_w``) and controls ``u`` (last ``n_u``), and whose outputs are split into
performance outputs ``z`` (first ``n_z``) and measurements ``y`` (last ``n_y``), thesis Fig. 3.2
and eq. (A.2)::

        [ A  | B1   B2  ]
    P = [ C1 | D11  D12 ]          (A.2)
        [ C2 | D21  D22 ]

The same type serves the H-infinity synthesis (:func:`inferctl.design.hinfsyn.hinfsyn`), the
LFTs and the star product (:mod:`inferctl.lti.lft`) and the problem builders of
:mod:`inferctl.design`.  Zero-size channels are allowed (a star-product partner without
exogenous channels); a synthesis checks the sizes it needs itself.

The exogenous channels can be subdivided into named groups (``w_groups``, ``z_groups``), e.g.
an uncertainty channel ``("delta", 2)`` next to the performance channel ``("w", 3)``, so that
later robust-control code can address ``P.inputs_of("delta")`` without a second plant type
(in the spirit of RobustAndOptimalControl.jl's ``ExtendedStateSpace``, whose single type
carries the ``w, u, z, y`` partition).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import ShapeError
from inferctl.lti.timebase import TimeBase, timebase_of

__all__ = ["GeneralizedPlant"]

Groups = tuple[tuple[str, int], ...]


def _check_groups(groups: Groups, total: int, what: str) -> Groups:
    out = tuple((str(name), int(size)) for name, size in groups)
    names = [name for name, _ in out]
    if len(set(names)) != len(names) or any(name in ("u", "y") for name in names):
        raise ShapeError(f"{what} group names must be unique and not 'u'/'y', got {names}")
    if any(size < 0 for _, size in out) or sum(size for _, size in out) != total:
        raise ShapeError(
            f"{what} groups {list(out)} must have non-negative sizes summing to {total}"
        )
    return out


@dataclass(frozen=True, eq=False)
class GeneralizedPlant:
    """State-space generalized plant ``P: (w, u) -> (z, y)`` with a validated partition.

    Parameters
    ----------
    sys : control.StateSpace
        The plant with inputs ordered ``[w; u]`` and outputs ordered ``[z; y]`` (a transfer
        function is converted).
    n_u : int
        Number of control inputs (the last ``n_u`` inputs), ``>= 0``.
    n_y : int
        Number of measured outputs (the last ``n_y`` outputs), ``>= 0``.
    w_groups, z_groups : tuple of (str, int), optional
        Named consecutive groups of the exogenous inputs / performance outputs, e.g.
        ``(("delta", 2), ("w", 1))``; default one group ``("w", n_w)`` / ``("z", n_z)``.

    Raises
    ------
    ShapeError
        If the sizes do not fit the system or ``sys`` is not convertible to state space.

    Examples
    --------
    >>> import control
    >>> G = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> P = GeneralizedPlant(control.ss(G.A, [[0.0, 1.0]], [[1.0], [-1.0]],
    ...                                 [[1.0, 0.0], [1.0, 0.0]]), n_u=1, n_y=1)
    >>> (P.n_w, P.n_u, P.n_z, P.n_y)
    (1, 1, 1, 1)
    >>> P.D11.tolist(), P.D21.tolist()
    ([[1.0]], [[1.0]])
    """

    sys: control.StateSpace
    n_u: int
    n_y: int
    w_groups: Groups = ()
    z_groups: Groups = ()

    def __post_init__(self) -> None:
        sys = self.sys
        if not isinstance(sys, control.StateSpace):
            try:
                sys = control.ss(sys)
            except (TypeError, ValueError) as exc:
                raise ShapeError(
                    f"GeneralizedPlant needs a state-space system, got {type(sys)}"
                ) from exc
            object.__setattr__(self, "sys", sys)
        timebase_of(sys)  # rejects dt=True
        p, m = sys.noutputs, sys.ninputs
        if int(self.n_u) != self.n_u or not (0 <= self.n_u <= m):
            raise ShapeError(
                f"n_u={self.n_u} must satisfy 0 <= n_u <= n_inputs={m} (P has shape {p}x{m}; "
                "inputs are ordered [w; u])"
            )
        if int(self.n_y) != self.n_y or not (0 <= self.n_y <= p):
            raise ShapeError(
                f"n_y={self.n_y} must satisfy 0 <= n_y <= n_outputs={p} (P has shape {p}x{m}; "
                "outputs are ordered [z; y])"
            )
        object.__setattr__(self, "n_u", int(self.n_u))
        object.__setattr__(self, "n_y", int(self.n_y))
        wg = self.w_groups or (("w", m - self.n_u),)
        zg = self.z_groups or (("z", p - self.n_y),)
        object.__setattr__(self, "w_groups", _check_groups(wg, m - self.n_u, "w"))
        object.__setattr__(self, "z_groups", _check_groups(zg, p - self.n_y, "z"))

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

    def inputs_of(self, group: str) -> slice:
        """Return the input indices of a group (``"u"`` or a name of :attr:`w_groups`).

        Parameters
        ----------
        group : str
            Group name.

        Returns
        -------
        slice
            Positions of the group's inputs.

        Raises
        ------
        KeyError
            If there is no such group.
        """
        return _group_slice(self.w_groups, "u", self.n_u, group, "input")

    def outputs_of(self, group: str) -> slice:
        """Return the output indices of a group (``"y"`` or a name of :attr:`z_groups`).

        Parameters
        ----------
        group : str
            Group name.

        Returns
        -------
        slice
            Positions of the group's outputs.

        Raises
        ------
        KeyError
            If there is no such group.
        """
        return _group_slice(self.z_groups, "y", self.n_y, group, "output")

    # -------------------------------------------------------------- blocks
    @property
    def A(self) -> NDArray[np.float64]:
        """State matrix."""
        n = self.n_states
        return np.asarray(self.sys.A, dtype=float).reshape(n, n)

    @property
    def B(self) -> NDArray[np.float64]:
        """Input matrix of ``[w; u]``."""
        return np.asarray(self.sys.B, dtype=float).reshape(self.n_states, self.sys.ninputs)

    @property
    def C(self) -> NDArray[np.float64]:
        """Output matrix of ``[z; y]``."""
        return np.asarray(self.sys.C, dtype=float).reshape(self.sys.noutputs, self.n_states)

    @property
    def D(self) -> NDArray[np.float64]:
        """Feedthrough ``[w; u] -> [z; y]``."""
        return np.asarray(self.sys.D, dtype=float).reshape(self.sys.noutputs, self.sys.ninputs)

    @property
    def B1(self) -> NDArray[np.float64]:
        """Input matrix of ``w``."""
        return self.B[:, : self.n_w]

    @property
    def B2(self) -> NDArray[np.float64]:
        """Input matrix of ``u``."""
        return self.B[:, self.n_w :]

    @property
    def C1(self) -> NDArray[np.float64]:
        """Output matrix of ``z``."""
        return self.C[: self.n_z]

    @property
    def C2(self) -> NDArray[np.float64]:
        """Output matrix of ``y``."""
        return self.C[self.n_z :]

    @property
    def D11(self) -> NDArray[np.float64]:
        """Feedthrough ``w -> z``."""
        return self.D[: self.n_z, : self.n_w]

    @property
    def D12(self) -> NDArray[np.float64]:
        """Feedthrough ``u -> z``."""
        return self.D[: self.n_z, self.n_w :]

    @property
    def D21(self) -> NDArray[np.float64]:
        """Feedthrough ``w -> y``."""
        return self.D[self.n_z :, : self.n_w]

    @property
    def D22(self) -> NDArray[np.float64]:
        """Feedthrough ``u -> y``."""
        return self.D[self.n_z :, self.n_w :]

    def blocks(self) -> tuple[NDArray[np.float64], ...]:
        """Return the blocks of eq. (A.2).

        Returns
        -------
        tuple of ndarray
            ``(A, B1, B2, C1, C2, D11, D12, D21, D22)``.
        """
        return (self.A, self.B1, self.B2, self.C1, self.C2, self.D11, self.D12, self.D21, self.D22)

    def block(self, outputs: str, inputs: str) -> control.StateSpace:
        """Return the sub-system from an input group to an output group (all states kept).

        Parameters
        ----------
        outputs : str
            ``"z"``, ``"y"`` or a name of :attr:`z_groups`.
        inputs : str
            ``"w"``, ``"u"`` or a name of :attr:`w_groups`.

        Returns
        -------
        control.StateSpace
            E.g. ``block("z", "u")`` is ``P12``; ``block("y", "u")`` the plant seen by ``K``.
        """
        rows = slice(0, self.n_z) if outputs == "z" else self.outputs_of(outputs)
        cols = slice(0, self.n_w) if inputs == "w" else self.inputs_of(inputs)
        return control.StateSpace(
            self.A, self.B[:, cols], self.C[rows], self.D[rows, cols], self.sys.dt
        )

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
        """Assemble a plant from the blocks of eq. (A.2).

        Parameters
        ----------
        A, B1, B2, C1, C2, D11, D12, D21, D22 : ndarray
            Blocks with consistent sizes.
        dt : float
            python-control's time base: ``0`` continuous, else the sampling time in s.

        Returns
        -------
        GeneralizedPlant
            Partition ``n_u = B2.shape[1]``, ``n_y = C2.shape[0]``.

        Raises
        ------
        ShapeError
            If the block sizes are inconsistent.
        """
        B = np.hstack([B1, B2])
        C = np.vstack([C1, C2])
        try:
            D = np.block([[D11, D12], [D21, D22]])
            sys = control.ss(A, B, C, D, dt)
        except ValueError as exc:
            raise ShapeError(
                f"inconsistent blocks: A {np.shape(A)}, B1 {np.shape(B1)}, B2 {np.shape(B2)}, "
                f"C1 {np.shape(C1)}, C2 {np.shape(C2)}, D11 {np.shape(D11)}, D12 {np.shape(D12)}, "
                f"D21 {np.shape(D21)}, D22 {np.shape(D22)}"
            ) from exc
        return cls(sys, n_u=np.shape(B2)[1], n_y=np.shape(C2)[0])

    def with_partition(self, n_u: int, n_y: int) -> GeneralizedPlant:
        """Return the same system with another partition (groups reset to ``w``, ``z``).

        Parameters
        ----------
        n_u, n_y : int
            New numbers of control inputs and measured outputs.

        Returns
        -------
        GeneralizedPlant
            The re-partitioned plant (``self`` if the partition is unchanged).
        """
        if (n_u, n_y) == (self.n_u, self.n_y):
            return self
        return GeneralizedPlant(self.sys, n_u, n_y)

    def __repr__(self) -> str:
        groups = ""
        if len(self.w_groups) > 1 or len(self.z_groups) > 1:
            groups = f", w_groups={list(self.w_groups)}, z_groups={list(self.z_groups)}"
        return (
            f"GeneralizedPlant(n_states={self.n_states}, n_w={self.n_w}, n_u={self.n_u}, "
            f"n_z={self.n_z}, n_y={self.n_y}{groups}, {self.timebase})"
        )


def _group_slice(groups: Groups, last: str, n_last: int, name: str, what: str) -> slice:
    start = 0
    for g, size in groups:
        if g == name:
            return slice(start, start + size)
        start += size
    if name == last:
        return slice(start, start + n_last)
    raise KeyError(f"no {what} group {name!r}; groups are {[g for g, _ in groups] + [last]}")
