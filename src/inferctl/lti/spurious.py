"""Remove spurious Nyquist poles of an identified discrete model (issue 20 item 6).

A frequency-domain fit on lines up to ``f_max < f_s / 2`` can place a pole at ``z ~ -1`` that
the data do not see (the identified 3x2 twin model of docs/mimo.md has ``z = -0.9999987``). Such
a pole is not the sampled image of a physical mode: a zero-order-hold sample of a real pole
``s`` is ``e^{s T} > 0``, and a lightly damped mode maps to ``-1`` only at exactly ``f_s / 2``,
above every line. An H-infinity synthesis on the model copies the pole into the controller, so
the loop on the real plant is stable only by the pole's distance ``1 - |z|`` from the unit
circle.

:func:`remove_nyquist_poles` takes a block-diagonal (modal) realization
(:func:`inferctl.lti.modal.modal_realization`) and truncates every block whose eigenvalues all
lie within ``radius`` of ``z = -1`` and whose residue ``||C_i B_i||_2`` is at most
``residue_rel_tol`` times the largest modal residue of the model. Truncation changes the
response by the removed part ``C_i (zI - A_i)^{-1} B_i``: for a real pole ``lambda < 0`` its
magnitude is largest at ``z = -1`` (Nyquist), ``||C_i B_i|| / (1 - |lambda|)``, and at a
frequency ``f`` it is ``||C_i B_i|| / |e^{j 2 pi f T} - lambda|``, both reported. The DC gain is
not matched (the removed part's DC gain is ``||C_i B_i|| / (1 - lambda) ~ ||C_i B_i|| / 2``,
reported too).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError, ShapeError
from inferctl.lti.modal import modal_realization
from inferctl.lti.ssops import ss_data

__all__ = ["NyquistPoleCleanup", "remove_nyquist_poles"]


@dataclass(frozen=True, eq=False)
class NyquistPoleCleanup:
    """Result of :func:`remove_nyquist_poles`.

    Attributes
    ----------
    system : control.StateSpace
        The model without the removed blocks (modal coordinates if anything was removed,
        else the input system unchanged).
    removed_poles : tuple of complex
        The removed eigenvalues.
    relative_residues : tuple of float
        ``||C_i B_i|| / max_k ||C_k B_k||`` of each removed block.
    gain_at_nyquist : float
        ``sigma_max`` of the removed part at ``z = -1`` (0 if nothing was removed).
    gain_at_dc : float
        ``sigma_max`` of the removed part at ``z = 1``.
    removed : control.StateSpace or None
        The removed part ``C_r (zI - A_r)^{-1} B_r`` (no feedthrough), ``None`` if nothing was
        removed: the model is ``system + removed``.
    """

    system: control.StateSpace
    removed_poles: tuple[complex, ...]
    relative_residues: tuple[float, ...]
    gain_at_nyquist: float
    gain_at_dc: float
    removed: control.StateSpace | None = None


def remove_nyquist_poles(sys: control.StateSpace, *, radius: float = 1e-3,
                         residue_rel_tol: float = 1e-2) -> NyquistPoleCleanup:
    """Truncate the modal blocks of a discrete model that sit at ``z ~ -1`` with small residue.

    Parameters
    ----------
    sys : control.StateSpace
        Discrete model (any numbers of inputs and outputs).
    radius : float
        A block is a candidate when every eigenvalue ``lambda`` has ``|lambda + 1| <= radius``
        (1e-3: within ``1e-3 f_s / (2 pi)`` Hz of Nyquist and that close to the unit circle).
    residue_rel_tol : float
        ...and ``||C_i B_i||_2 <= residue_rel_tol * max_k ||C_k B_k||_2``.

    Returns
    -------
    NyquistPoleCleanup
        The cleaned model and what was removed.

    Raises
    ------
    ShapeError
        If ``sys`` is continuous or not a state space.
    DataError
        If ``radius`` or ``residue_rel_tol`` is not in ``(0, 1]``.
    """
    if not isinstance(sys, control.StateSpace):
        raise ShapeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
    if not sys.dt:
        raise ShapeError("remove_nyquist_poles needs a discrete model (dt > 0)")
    for name, v in (("radius", radius), ("residue_rel_tol", residue_rel_tol)):
        if not (math.isfinite(v) and 0 < v <= 1):
            raise DataError(f"{name} must lie in (0, 1], got {v}")
    A, B, C, D = ss_data(sys)
    if A.shape[0] == 0:
        return NyquistPoleCleanup(sys, (), (), 0.0, 0.0)
    mr = modal_realization(A, B, C, D)
    res = [float(np.linalg.norm(mr.C[:, b.start:b.start + b.size] @ mr.B[b.start:b.start + b.size],
                                2)) for b in mr.blocks]
    top = max(res) if res else 0.0
    drop = [i for i, b in enumerate(mr.blocks)
            if np.all(np.abs(b.eigenvalues + 1) <= radius) and res[i] <= residue_rel_tol * top]
    if not drop:
        return NyquistPoleCleanup(sys, (), (), 0.0, 0.0)
    keep = np.ones(A.shape[0], bool)
    gone: NDArray[np.int64] = np.concatenate(
        [np.arange(mr.blocks[i].start, mr.blocks[i].start + mr.blocks[i].size) for i in drop])
    keep[gone] = False
    Ar, Br, Cr = mr.A[np.ix_(gone, gone)], mr.B[gone], mr.C[:, gone]

    def _gain(zp: float) -> float:
        g = Cr @ np.linalg.solve(zp * np.eye(gone.size) - Ar, Br)
        return float(np.linalg.norm(g, 2))

    cleaned = control.ss(mr.A[np.ix_(keep, keep)], mr.B[keep], mr.C[:, keep], mr.D, sys.dt)
    poles = tuple(complex(lam) for i in drop for lam in mr.blocks[i].eigenvalues)
    rel = tuple(res[i] / top for i in drop)
    removed = control.ss(Ar, Br, Cr, np.zeros_like(mr.D), sys.dt)
    return NyquistPoleCleanup(cleaned, poles, rel, _gain(-1.0), _gain(1.0), removed)
