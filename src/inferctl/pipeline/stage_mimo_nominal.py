"""Stage ``mimo_nominal``: MIMO weights and the nominal designs ``K4_NP``, ``K9_NP`` (issue 20 item 4).

The weights from the measured plant FRF alone (static decoupling at the lowest lines, per-loop
eq. (4.19)-type weights, a static weight on the null directions of an over-actuated plant:
:func:`~inferctl.design.mimo_weights.mimo_weights_for_plant`), then the four- and nine-block
H-infinity designs on the identified model (eq. (3.4), (3.12)-(3.14) for vectors,
:func:`~inferctl.design.mimo_nominal.design_nominal_mimo`).  ``J4``/``J9`` on the model (state
space) and, on the twin, on the exact FRF (validation-free grid: a dense log grid to Nyquist)
with the stability of the twin's exact linear loop.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from inferctl.design.mimo_nominal import MimoNominalDesign, design_nominal_mimo, mimo_J4, mimo_J9
from inferctl.design.mimo_weights import MimoWeights, mimo_weights_for_plant
from inferctl.pipeline import mimo_keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import MimoSection
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stage_mimo_plant import spectral_radius
from inferctl.pipeline.stages import truth_grid_rad_s
from inferctl.report.sections_mimo import mimo_nominal_section

__all__: list[str] = []


@dataclass(frozen=True)
class MimoTruthJ:
    """The nominal designs graded on the twin's exact FRF (dense grid to Nyquist).

    Attributes
    ----------
    J4_K4, J9_K4, J9_K9 : float
        As :class:`~inferctl.design.mimo_nominal.MimoCriteria`, on the truth.
    rho_K4, rho_K9 : float
        Spectral radius of the twin's exact linear closed loop (``< 1``: stable).
    """

    J4_K4: float
    J9_K4: float
    J9_K9: float
    rho_K4: float
    rho_K9: float


@dataclass(frozen=True, eq=False)
class MimoNominalStage:
    """Weights and nominal designs.

    Attributes
    ----------
    weights : MimoWeights
        The synthesis weights.
    design : MimoNominalDesign
        ``K4_NP``, ``K9_NP`` (shaped and final) and ``J`` on the model.
    truth : MimoTruthJ or None
        ``J`` on the truth; ``None`` without truth.
    """

    weights: MimoWeights
    design: MimoNominalDesign
    truth: MimoTruthJ | None


def compute_mimo_nominal(inp: StageInputs) -> MimoNominalStage:
    """Weights from the measured plant FRF, ``K4_NP``/``K9_NP`` on the identified model."""
    pl, ex = inp.get(mimo_keys.MIMO_PLANT), inp.get(mimo_keys.MIMO_EXPERIMENT)
    fit = inp.get(mimo_keys.MIMO_IDENTIFICATION).fit
    mi = inp.section(MimoSection)
    W = mimo_weights_for_plant(ex.frf.plant, n_y=pl.p, model=fit.model,
                               bandwidth_hz=mi.bandwidth_hz, null_scale=mi.null_scale)
    des = design_nominal_mimo(fit.model, W, n_z=pl.q, gamma_rel_tol=mi.gamma_rel_tol)
    truth = None
    if pl.truth is not None:
        frt = pl.truth.frf(truth_grid_rad_s(1.0 / pl.plant.ts_s))
        truth = MimoTruthJ(mimo_J4(frt, W, des.K4_s).value,
                           mimo_J9(frt, W, des.K4_s9, n_z=pl.q).value,
                           mimo_J9(frt, W, des.K9_s, n_z=pl.q).value,
                           spectral_radius(pl.truth, des.K4), spectral_radius(pl.truth, des.K9))
    inp.progress(1, 1)
    return MimoNominalStage(W, des, truth)


def mimo_nominal_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """Return the ``mimo_nominal`` section of ``results.json``."""
    st = mimo_keys.MIMO_NOMINAL.of(out)
    d, c, t = st.design, st.design.criteria, st.truth
    body: dict[str, Any] = {
        "weights": {"decoupler": st.weights.decoupler.tolist(),
                    "null_directions": int(st.weights.null_basis.shape[1])
                    if st.weights.null_basis.size else 0,
                    "null_gain": st.weights.null_gain,
                    "loop_gains": [float(w.gain) for w in st.weights.loops]},
        "gamma": {"K4_NP": d.synthesis4.gamma, "K9_NP": d.synthesis9.gamma},
        "controller_order": {"K4_NP": int(d.K4.nstates), "K9_NP": int(d.K9.nstates)},
        "J_model": {"J4_K4": c.J4_K4, "J9_K4": c.J9_K4, "J9_K9": c.J9_K9},
        "J_truth": None if t is None else {"J4_K4": t.J4_K4, "J9_K4": t.J9_K4, "J9_K9": t.J9_K9},
        "truth_spectral_radius": None if t is None else {"K4_NP": t.rho_K4, "K9_NP": t.rho_K9}}
    return {"mimo_nominal": body}


MIMO_NOMINAL = Stage(
    name="mimo_nominal", version="1", label="MIMO weights and nominal designs",
    thesis="Sec. 4.5.2, Ch. 5, eq. (3.4), (3.12)-(3.14)",
    what="static decoupling and per-loop weights from the measured FRF, K4_NP and K9_NP by "
         "H-infinity synthesis on the identified model, J on the model and the truth",
    needs=("mimo_plant", "mimo_experiment", "mimo_identification"), config=("mimo",),
    compute=compute_mimo_nominal, results=mimo_nominal_results, report=mimo_nominal_section)
