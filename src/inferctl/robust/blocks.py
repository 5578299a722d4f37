"""Block structures of the structured singular value (thesis Def. 3.2, eq. (3.9), (3.10), (7.2)).

A structure is a block-diagonal set ``Delta = diag(Delta_1, ..., Delta_k)``.  Each block is
either a repeated complex scalar ``delta_j I_r`` or a full complex matrix.  The closed loop is
``M`` (``n_z x n_w``) with ``Delta: z -> w``, so block ``j`` reads ``n_z_j`` consecutive outputs
of ``M`` and drives ``n_w_j`` consecutive inputs of ``M``; ``Delta_j`` is an ``n_w_j x n_z_j``
matrix (MATLAB ``mussv`` writes ``[R C] = [n_w_j, n_z_j]``).  Robust stability of the loop
``det(I - M Delta) = 0`` is what ``mu`` measures (eq. (3.8)).

Blocks may be marked *fixed*: their size bound is the validated uncertainty bound (``sigma(Delta)
< 1`` after weighting) and not a free level; the other blocks are the performance blocks of
skewed ``mu`` (Def. 7.1, eq. (7.2)).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError, ShapeError

__all__ = ["Block", "BlockStructure", "as_matrix_stack", "full_block", "repeated_scalar"]


@dataclass(frozen=True)
class Block:
    """One block of a structure.

    Attributes
    ----------
    kind : {"full", "repeated"}
        Full complex matrix, or repeated complex scalar ``delta I``.
    n_z : int
        Number of outputs of ``M`` (rows) the block reads.
    n_w : int
        Number of inputs of ``M`` (columns) the block drives; equal to ``n_z`` for ``"repeated"``.
    fixed : bool
        True for an uncertainty block with a fixed (unit) bound in skewed ``mu`` (eq. (7.2)).
    """

    kind: str
    n_z: int
    n_w: int
    fixed: bool = False

    def __post_init__(self) -> None:
        if self.kind not in ("full", "repeated"):
            raise ShapeError(f"block kind must be 'full' or 'repeated', got {self.kind!r}")
        for name in ("n_z", "n_w"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
                raise ShapeError(f"block size {name} must be an integer >= 1, got {v!r}")
        if self.kind == "repeated" and self.n_z != self.n_w:
            raise ShapeError(
                f"a repeated scalar block delta*I is square; got n_z={self.n_z}, n_w={self.n_w}"
            )

    @property
    def n_params(self) -> int:
        """Number of real parameters of its D-scaling ``X = D^H D`` (1 or ``r^2``)."""
        return 1 if self.kind == "full" else self.n_z * self.n_z

    @property
    def scale_size(self) -> int:
        """Size of the scaling block (1 for a full block, ``r`` for ``delta I_r``)."""
        return 1 if self.kind == "full" else self.n_z


def full_block(n_z: int, n_w: int | None = None, *, fixed: bool = False) -> Block:
    """Full complex block ``Delta_j`` of size ``n_w x n_z`` (square if ``n_w`` is omitted).

    Parameters
    ----------
    n_z : int
        Outputs of ``M`` read by the block.
    n_w : int, optional
        Inputs of ``M`` driven by the block (default ``n_z``).
    fixed : bool
        Mark as a fixed-bound uncertainty block (skewed ``mu``, eq. (7.2)).

    Returns
    -------
    Block
    """
    return Block("full", int(n_z), int(n_z if n_w is None else n_w), fixed)


def repeated_scalar(r: int, *, fixed: bool = False) -> Block:
    """Repeated complex scalar block ``delta I_r`` (eq. (3.9)).

    Parameters
    ----------
    r : int
        Repetition.
    fixed : bool
        Mark as a fixed-bound uncertainty block.

    Returns
    -------
    Block
    """
    return Block("repeated", int(r), int(r), fixed)


@dataclass(frozen=True)
class BlockStructure:
    """A block-diagonal uncertainty structure (eq. (3.9)); blocks in the order of ``M``'s channels.

    Parameters
    ----------
    blocks : sequence of Block
        The blocks; block ``j`` owns the next ``n_z_j`` rows and ``n_w_j`` columns of ``M``.
    """

    blocks: tuple[Block, ...]

    def __post_init__(self) -> None:
        blocks = tuple(self.blocks)
        if not blocks:
            raise ShapeError("a block structure needs at least one block")
        for b in blocks:
            if not isinstance(b, Block):
                raise ShapeError(f"blocks must be Block instances (full_block, repeated_scalar), "
                                 f"got {type(b).__name__}")
        object.__setattr__(self, "blocks", blocks)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_mussv(cls, blk: Sequence[Sequence[int]], fixed: Sequence[int] = ()) -> BlockStructure:
        """Build from MATLAB ``mussv`` rows ``[R, C]``: ``[r, 0]`` is ``delta I_r``, else full ``R x C``.

        Parameters
        ----------
        blk : sequence of (int, int)
            Rows ``[R, C]``; real blocks (negative ``R``) are not supported.
        fixed : sequence of int
            Indices of fixed-bound blocks.

        Returns
        -------
        BlockStructure
        """
        out = []
        for j, row in enumerate(blk):
            if len(row) != 2:
                raise ShapeError(f"mussv block row {j} must have two entries [R, C], got {row!r}")
            r, c = int(row[0]), int(row[1])
            if r < 0:
                raise ShapeError(f"block {j}: real uncertainty [{r}, {c}] is not supported "
                                 "(complex blocks only)")
            fx = j in fixed
            out.append(repeated_scalar(r, fixed=fx) if c == 0 else full_block(c, r, fixed=fx))
        return cls(tuple(out))

    # ------------------------------------------------------------------ sizes
    @property
    def n_blocks(self) -> int:
        """Number of blocks."""
        return len(self.blocks)

    @property
    def n_z(self) -> int:
        """Rows of ``M`` (outputs entering ``Delta``)."""
        return sum(b.n_z for b in self.blocks)

    @property
    def n_w(self) -> int:
        """Columns of ``M`` (inputs driven by ``Delta``)."""
        return sum(b.n_w for b in self.blocks)

    @property
    def has_fixed(self) -> bool:
        """True if some block has a fixed bound (skewed ``mu``)."""
        return any(b.fixed for b in self.blocks)

    def row_slices(self) -> tuple[slice, ...]:
        """Row ranges of ``M`` per block."""
        return _slices([b.n_z for b in self.blocks])

    def col_slices(self) -> tuple[slice, ...]:
        """Column ranges of ``M`` per block."""
        return _slices([b.n_w for b in self.blocks])

    def indices(self, fixed: bool) -> tuple[int, ...]:
        """Return the indices of the fixed (``True``) or the free (``False``) blocks."""
        return tuple(j for j, b in enumerate(self.blocks) if b.fixed == fixed)

    def sub(self, idx: Sequence[int], *, unfix: bool = False) -> BlockStructure:
        """Structure of the blocks ``idx`` (in order); ``unfix`` clears their fixed marks."""
        bl = [self.blocks[j] for j in idx]
        if unfix:
            bl = [Block(b.kind, b.n_z, b.n_w, False) for b in bl]
        return BlockStructure(tuple(bl))

    def row_index(self, idx: Sequence[int]) -> NDArray[np.intp]:
        """Row indices of ``M`` that belong to the blocks ``idx``."""
        rs = self.row_slices()
        return np.concatenate([np.arange(rs[j].start, rs[j].stop) for j in idx]).astype(np.intp)

    def col_index(self, idx: Sequence[int]) -> NDArray[np.intp]:
        """Column indices of ``M`` that belong to the blocks ``idx``."""
        cs = self.col_slices()
        return np.concatenate([np.arange(cs[j].start, cs[j].stop) for j in idx]).astype(np.intp)

    def check(self, M: NDArray[np.complex128], name: str = "M") -> None:
        """Raise :class:`ShapeError` unless ``M`` (``(..., n_z, n_w)``) matches the structure."""
        if M.ndim < 2 or M.shape[-2:] != (self.n_z, self.n_w):
            raise ShapeError(
                f"{name} has shape {M.shape} but the block structure "
                f"{self.describe()} needs matrices of {self.n_z} x {self.n_w} "
                f"(rows = sum of n_z, columns = sum of n_w), frequency first: (n_freq, "
                f"{self.n_z}, {self.n_w}); fix the structure or the channel order of {name}"
            )

    def describe(self) -> str:
        """Short text such as ``[full 1x1 fixed, full 2x2]`` (sizes ``n_z x n_w``)."""
        parts = []
        for b in self.blocks:
            s = f"{b.kind} {b.n_z}x{b.n_w}" if b.kind == "full" else f"repeated {b.n_z}"
            parts.append(s + (" fixed" if b.fixed else ""))
        return "[" + ", ".join(parts) + "]"


def _slices(sizes: Sequence[int]) -> tuple[slice, ...]:
    out, k = [], 0
    for s in sizes:
        out.append(slice(k, k + s))
        k += s
    return tuple(out)


def as_matrix_stack(M: object, structure: BlockStructure, name: str = "M") -> NDArray[np.complex128]:
    """Return ``M`` as a finite complex array ``(n_freq, n_z, n_w)``, checked against ``structure``.

    Parameters
    ----------
    M : array_like, shape (n_z, n_w) or (n_freq, n_z, n_w), or FrequencyResponse
        Matrix or matrices (frequency first).
    structure : BlockStructure
        The structure.
    name : str
        Name used in error messages.

    Returns
    -------
    ndarray, shape (n_freq, n_z, n_w)

    Raises
    ------
    ShapeError
        Wrong shape.
    DataError
        NaN or inf.
    """
    data = getattr(M, "data", M)
    A = np.asarray(data, dtype=complex)
    if A.ndim == 2:
        A = A[None]
    if A.ndim != 3:
        raise ShapeError(f"{name} must be a matrix or a stack (n_freq, n_z, n_w), got shape {A.shape}")
    structure.check(A, name)
    if not np.all(np.isfinite(A)):
        bad = np.unique(np.nonzero(~np.isfinite(A))[0])
        raise DataError(f"{name} contains NaN or inf at frequency indices {bad[:10].tolist()}")
    return A
