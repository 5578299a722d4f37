r"""Smallest and consistent perturbation per frequency, exactly, for 1x1 blocks (Sec. 6.2.3).

For a data set and the parametrization on its grid, the closed-loop column of a plant in the
set is ``[Nz + Delta_z; Ny + Dk Delta_u; D - Nk Delta_u] Dk`` (eq. 6.45).  The rows that
depend on one block are affine in it, so the validation equation (6.46, 6.47) per frequency is::

    0 = c - a Delta - T_v diag(delta) vbar,     |delta_q| <= 1,

``Delta_u``: rows ``(y, u)``, ``c = [y; u]_data - [Ny; D] Dk``, ``a = [Dk; -Nk] Dk``;
``Delta_z``: row ``z``, ``c = z_data - Nz Dk``, ``a = Dk``.  The weight ``W`` scales the rows of
the data, the model and the disturbance alike and cancels.  In the rotated coordinates
``T_v^*`` component ``q`` reads ``|c~_q - a~_q Delta| <= vbar_q``: a disc with centre
``c~_q / a~_q`` and radius ``vbar_q / |a~_q|``.  A component with ``a~_q ~ 0`` (for instance the
noise-free combination ``K y + u = r`` of closed-loop data) does not involve ``Delta``: it holds
or contradicts the model set outright.

* ``gamma_smallest`` -- ``min |Delta|`` over the intersection of the discs: the smallest
  ``gamma(w_i)`` that does not invalidate the model (the thesis's quantity, Prop. 6.1).
* ``gamma_consistent`` -- ``max |Delta|`` over it: every perturbation consistent with the data
  and the disturbance model has at most this size (beyond the thesis).

If the discs do not intersect (the noise left the disturbance model), all radii are inflated by
the smallest common factor ``kappa > 1`` that makes them meet; ``kappa`` is reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError, ShapeError
from inferctl.validate.discs import farthest_modulus, inflation, nearest_modulus
from inferctl.validate.disturbance import DisturbanceModel, ValidationData, disturbance_model
from inferctl.validate.youla import YoulaGrid

__all__ = ["BLOCK_ROWS", "BlockProblem", "DiscSet", "GammaResult", "block_problem", "disc_set",
           "exact_gamma"]

Block = Literal["u", "z"]
CArray = NDArray[np.complex128]
FArray = NDArray[np.float64]

#: Rows of the data column used by each block.
BLOCK_ROWS: dict[str, tuple[str, ...]] = {"u": ("y", "u"), "z": ("z",)}


@dataclass(frozen=True, eq=False)
class BlockProblem:
    """The affine validation equation of one block on one data set's grid (eq. 6.46 / 6.47).

    Attributes
    ----------
    block : {"u", "z"}
        ``Delta_u`` or ``Delta_z``.
    dataset : str
        Data set name.
    omega_rad_s : ndarray, shape (F,)
        Grid in rad/s.
    c, a : ndarray, shape (F, n)
        Residual of the nominal model and the direction of ``Delta`` in the block's rows.
    disturbance : DisturbanceModel
        Disturbance model of those rows.
    """

    block: str
    dataset: str
    omega_rad_s: FArray
    c: CArray
    a: CArray
    disturbance: DisturbanceModel

    def rotated(self) -> tuple[CArray, CArray, FArray]:
        """``(T_v^* c, T_v^* a, vbar)``, shapes (F, n)."""
        Th = np.conj(np.swapaxes(self.disturbance.Tv, 1, 2))
        return (np.einsum("fij,fj->fi", Th, self.c), np.einsum("fij,fj->fi", Th, self.a),
                self.disturbance.radius)


def block_problem(grid: YoulaGrid, data: ValidationData, block: Block, *,
                  probability: float = 0.99, simultaneous: bool = False) -> BlockProblem:
    """Assemble the validation equation of ``block`` from a data set in the parametrization's coordinates.

    Parameters
    ----------
    grid : YoulaGrid
        The parametrization on the data set's grid.
    data : ValidationData
        The data set, already in the parametrization's coordinates (see
        :meth:`ValidationData.shaped`).
    block : {"u", "z"}
        Which perturbation.
    probability, simultaneous
        Passed to :func:`~inferctl.validate.disturbance.disturbance_model`.

    Returns
    -------
    BlockProblem

    Raises
    ------
    ShapeError
        Unknown block or grids that differ.
    """
    if block not in BLOCK_ROWS:
        raise ShapeError(f"block must be 'u' or 'z', got {block!r}")
    w = data.omega_rad_s
    if w.shape != grid.omega_rad_s.shape or not np.allclose(w, grid.omega_rad_s, rtol=1e-9, atol=0):
        raise ShapeError(f"data set {data.name!r} and the parametrization are on different grids")
    dk = grid.Ne[:, 2]  # signal into Delta for r_u (= Dk), top rows of eq. (6.26)
    if block == "u":
        c = data.column[:, 1:] - np.stack([grid.Ny, grid.D], axis=1) * dk[:, None]
        a = np.stack([grid.Dk, -grid.Nk], axis=1) * dk[:, None]
    else:
        c = data.column[:, :1] - (grid.Nz * dk)[:, None]
        a = dk[:, None].astype(complex)
    dist = disturbance_model(data, BLOCK_ROWS[block], probability=probability,
                             simultaneous=simultaneous)
    return BlockProblem(block, data.name, w, c, a, dist)


@dataclass(frozen=True, eq=False)
class DiscSet:
    """The consistent set per frequency: discs ``|Delta - centre_q| <= radius_q`` (F, n).

    Attributes
    ----------
    centres, radii : ndarray, shape (F, n)
        Discs; ``radius = inf`` for a component that does not involve ``Delta``.
    kappa : ndarray, shape (F,)
        Inflation of the disturbance model needed for a nonempty set (1 if consistent).
    degenerate_violation : ndarray of bool, shape (F,)
        A component without ``Delta`` violates its disturbance bound (``kappa`` covers it).
    """

    centres: CArray
    radii: FArray
    kappa: FArray
    degenerate_violation: NDArray[np.bool_]


def disc_set(problem: BlockProblem, *, degenerate_tol: float = 1e-6,
             radius_floor: float = 1e-12) -> DiscSet:
    """Discs of the validation equation in the rotated coordinates (SPEC stage 7 geometry).

    Parameters
    ----------
    problem : BlockProblem
        The validation equation.
    degenerate_tol : float
        A component with ``|a~_q| <= degenerate_tol ||a~||`` does not involve ``Delta``; it is
        consistent when ``|c~_q| <= vbar_q + degenerate_tol ||c~||``.
    radius_floor : float
        Radii below ``radius_floor * max|centre|`` are raised to it (noise-free data give zero
        radii; the floor keeps the inflation well defined when they disagree by rounding).

    Returns
    -------
    DiscSet

    Raises
    ------
    DataError
        If at some frequency no component involves ``Delta`` (``a = 0``: the data cannot
        determine the perturbation there).
    """
    ct, at, vb = problem.rotated()
    anorm = np.linalg.norm(at, axis=1)
    if np.any(anorm == 0):
        k = int(np.argmax(anorm == 0))
        raise DataError(f"data set {problem.dataset!r}: Delta_{problem.block} does not enter the "
                        f"data at {problem.omega_rad_s[k] / (2 * np.pi):.6g} Hz")
    deg = np.abs(at) <= degenerate_tol * anorm[:, None]
    cnorm = np.linalg.norm(ct, axis=1)
    excess = np.abs(ct) - degenerate_tol * cnorm[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        k_deg = np.where(deg & (excess > vb), np.where(vb > 0, excess / vb, np.inf), 1.0)
    safe = np.where(deg, 1.0, at)
    centres = np.where(deg, 0.0, ct / safe)
    radii = np.where(deg, np.inf, vb / np.abs(safe))
    scale = np.max(np.where(deg, 0.0, np.abs(centres)), axis=1)
    floor = radius_floor * np.maximum(scale, 1e-300)
    radii = np.where(deg, np.inf, np.maximum(radii, floor[:, None]))
    kappa = inflation(centres, radii)
    kappa_all = np.maximum(kappa, np.max(k_deg, axis=1))
    return DiscSet(centres, radii * kappa[:, None], kappa_all, np.any(k_deg > 1, axis=1))


@dataclass(frozen=True, eq=False)
class GammaResult:
    """Exact smallest and consistent ``|Delta|`` of one block on one data set.

    Attributes
    ----------
    block, dataset : str
        Which block, which data set.
    omega_rad_s : ndarray, shape (F,)
        The data set's grid.
    smallest : ndarray, shape (F,)
        ``gamma(w_i)``: smallest perturbation that does not invalidate the model.
    consistent : ndarray, shape (F,)
        Largest perturbation consistent with the data and the disturbance model.
    kappa : ndarray, shape (F,)
        Disturbance inflation needed (1 where the data are consistent with the model set).
    discs : DiscSet
        The discs.
    """

    block: str
    dataset: str
    omega_rad_s: FArray
    smallest: FArray
    consistent: FArray
    kappa: FArray
    discs: DiscSet

    @property
    def freqs_hz(self) -> FArray:
        """Grid in Hz."""
        return self.omega_rad_s / (2 * np.pi)


def exact_gamma(problem: BlockProblem, **kwargs: float) -> GammaResult:
    """Smallest and consistent ``|Delta(w_i)|`` by the disc geometry (exact, per frequency).

    Parameters
    ----------
    problem : BlockProblem
        The validation equation.
    **kwargs : float
        ``degenerate_tol``, ``radius_floor`` of :func:`disc_set`.

    Returns
    -------
    GammaResult
    """
    ds = disc_set(problem, **kwargs)
    return GammaResult(problem.block, problem.dataset, problem.omega_rad_s,
                       nearest_modulus(ds.centres, ds.radii), farthest_modulus(ds.centres, ds.radii),
                       ds.kappa, ds)
