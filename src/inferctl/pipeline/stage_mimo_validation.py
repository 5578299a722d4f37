"""Stage ``mimo_validation``: full-block dual-Youla validation and overbounds (issue 20 item 5).

The validation entries of the MIMO schedule (same lines, new random phases, new noise) run on the
plant; the dual-Youla parametrization of the identified model and ``K_exp`` on their lines
(eq. (6.1)-(6.27) for matrices, :func:`~inferctl.validate.mimo_youla.mimo_youla_grid`); per block
(``Delta_z`` ``q x m``, ``Delta_u`` ``p x m``) the consistent ellipsoid at ``[mimo]
probability`` (:func:`~inferctl.validate.mimo_consistent.mimo_ellipsoid`), optionally in
column-scaled coordinates for ``Delta_u`` (:func:`~inferctl.validate.mimo_consistent.column_scaling`),
its largest norm (:func:`~inferctl.robust.mimo_gamma.mimo_consistent_gamma`) and a scalar stable
minimum-phase overbound (:func:`~inferctl.validate.overbound.fit_overbound`).  On the twin the
true ``Delta`` (eq. 6.15) grades the set: fraction of lines with ``||Delta_true|| <= gamma`` and
``<= |W|``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from inferctl.experiment.mimo_frf import MimoClosedLoopFRF
from inferctl.experiment.mimo_rounding import drop_rounding_noise
from inferctl.experiment.mimo_schedule import run_mimo_group
from inferctl.pipeline import mimo_keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import MimoSection
from inferctl.pipeline.mimo_common import mimo_schedule_of
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.report.sections_mimo import mimo_validation_section
from inferctl.robust.mimo_gamma import MimoGammaResult, mimo_consistent_gamma
from inferctl.validate.mimo_consistent import (
    Quantile,
    column_scaling,
    mimo_block_problem,
    mimo_ellipsoid,
    mimo_validation_data,
)
from inferctl.validate.mimo_youla import MimoYoulaGrid, mimo_delta_from_plant, mimo_youla_grid
from inferctl.validate.overbound import Overbound, OverboundOptions, fit_overbound

__all__: list[str] = []

#: ``results.json`` key of each block.
_BLOCK_KEY = {"z": "delta_z", "u": "delta_u"}


@dataclass(frozen=True, eq=False)
class MimoBlock:
    """One uncertainty block of the validated set.

    Attributes
    ----------
    name : str
        ``"z"`` or ``"u"``.
    scale : ndarray or None
        Static column scaling ``s`` (``Delta = Delta' diag(s)``); ``None``: unscaled.
    gamma : MimoGammaResult
        Consistent gamma per line (of ``Delta'``).
    overbound : Overbound
        Scalar overbound ``|W| >= gamma.upper``.
    truth_norm : ndarray or None
        ``||Delta'_true||_2`` per line on the twin.
    """

    name: str
    scale: NDArray[np.float64] | None
    gamma: MimoGammaResult
    overbound: Overbound
    truth_norm: NDArray[np.float64] | None

    def magnitude(self) -> NDArray[np.float64]:
        """``|W|`` on the validation lines."""
        return np.asarray(self.overbound.magnitude(self.gamma.omega_rad_s))


@dataclass(frozen=True, eq=False)
class MimoValidationStage:
    """The validated model set.

    Attributes
    ----------
    frf : MimoClosedLoopFRF
        The validation data set's estimate.
    grid : MimoYoulaGrid
        The dual-Youla parametrization on its lines.
    blocks : tuple of MimoBlock
        ``Delta_z`` then ``Delta_u``.
    """

    frf: MimoClosedLoopFRF
    grid: MimoYoulaGrid
    blocks: tuple[MimoBlock, MimoBlock]


def _unscale(d: NDArray[np.complex128], s: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """``||Delta diag(s)^{-1}||_2`` per line."""
    x = d if s is None else d / s[None, None, :]
    return np.asarray(np.linalg.svd(x, compute_uv=False)[:, 0])


def compute_mimo_validation(inp: StageInputs) -> MimoValidationStage:
    """Run the validation experiments; ellipsoids, gammas and overbounds of both blocks."""
    pl = inp.get(mimo_keys.MIMO_PLANT)
    fit = inp.get(mimo_keys.MIMO_IDENTIFICATION).fit
    mi = inp.section(MimoSection)
    sched = mimo_schedule_of(inp.cfg, pl.channels.input_names, pl.plant.ts_s)
    val = drop_rounding_noise(run_mimo_group(pl.plant, pl.kexp.K, sched.group("validation")))
    w = val.closed_loop.omega_rad_s
    grid = mimo_youla_grid(fit.model, pl.kexp.K, pl.q, w)
    data = mimo_validation_data(val, "new_phases")
    truth = None if pl.truth is None else mimo_delta_from_plant(grid, pl.truth.frf(w))
    blocks = []
    for blk in ("z", "u"):
        el = mimo_ellipsoid(mimo_block_problem(grid, data, blk), probability=mi.probability,
                            quantile=cast(Quantile, mi.quantile))
        s = None
        if mi.column_scaling:
            s = column_scaling(el)
            el = el.column_scaled(s)
        g = mimo_consistent_gamma(el)
        ob = fit_overbound(w, g.upper, pl.plant.ts_s,
                           options=OverboundOptions(max_order=mi.overbound_max_order))
        tn = None
        if truth is not None:
            tn = _unscale(truth.delta_z if blk == "z" else truth.delta_u, s)
        blocks.append(MimoBlock(blk, s, g, ob, tn))
        inp.progress(len(blocks), 2)
    return MimoValidationStage(val, grid, (blocks[0], blocks[1]))


def mimo_validation_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """Return the ``mimo_validation`` section of ``results.json``."""
    st = mimo_keys.MIMO_VALIDATION.of(out)
    body: dict[str, Any] = {"n_lines": int(st.frf.freqs_hz.size), "noise_dof": st.frf.noise_dof}
    for b in st.blocks:
        mag = b.magnitude()
        g = b.gamma
        entry: dict[str, Any] = {
            "radius": float(g.ellipsoid.radius),
            "column_scale": None if b.scale is None else b.scale.tolist(),
            "gamma_upper_median": float(np.median(g.upper)),
            "gap_median": float(np.median(g.gap)), "gap_max": float(np.max(g.gap)),
            "kron_loss_max": float(np.max(g.kron_loss)),
            "overbound_order": int(b.overbound.order),
            "overbound_ratio_median": float(np.median(mag / np.maximum(g.upper, 1e-300))),
            "truth_in_gamma": None, "truth_in_overbound": None}
        if b.truth_norm is not None:
            entry["truth_in_gamma"] = float(np.mean(b.truth_norm <= g.upper))
            entry["truth_in_overbound"] = float(np.mean(b.truth_norm <= mag))
        body[_BLOCK_KEY[b.name]] = entry
    return {"mimo_validation": body}


MIMO_VALIDATION = Stage(
    name="mimo_validation", version="1", label="MIMO model validation (full blocks)",
    thesis="Ch. 6, eq. (6.1)-(6.32)",
    what="validation experiments (new phases, new noise), dual-Youla full blocks, consistent "
         "ellipsoids and their largest norms, scalar overbounds (Delta_u column-scaled), truth "
         "coverage",
    needs=("mimo_plant", "mimo_identification"), config=("seed", "mimo"),
    compute=compute_mimo_validation, results=mimo_validation_results,
    report=mimo_validation_section)
