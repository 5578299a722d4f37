"""Stage ``mimo_plant``: the channels, the MIMO plant and its ``K_exp`` per loop (issue 20).

The plant is the twin built from ``[twin]`` with the channels of ``[plant] channels``
(:class:`~inferctl.plant.twin_channels.ChannelTwin`, which is also its truth), or the
:class:`~inferctl.experiment.mimo_schedule.RecordedMimoPlant` given to the run (no truth).
``K_exp`` is the SISO eq. (4.19) controller tuned on the engineer's FEM model, once per
collocated loop (:func:`~inferctl.pipeline.mimo_common.mimo_kexp`); on the twin its closed loop
is checked stable before any experiment.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from inferctl.errors import DataError
from inferctl.experiment.mimo_records import MimoPlant
from inferctl.pipeline import mimo_keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.mimo_common import MimoKexp, channels_of, mimo_kexp
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stages import build_twin
from inferctl.plant.channels import Channels
from inferctl.plant.twin_channels import ChannelTwin
from inferctl.report.sections_mimo import mimo_plant_section

__all__: list[str] = []


@dataclass(frozen=True, eq=False)
class MimoPlantStage:
    """The MIMO plant of the run.

    Attributes
    ----------
    channels : Channels
        The selection.
    plant : MimoPlant
        Runs or serves the experiments.
    truth : ChannelTwin or None
        The twin's exact dynamics for the channels; ``None`` for recorded data.
    kexp : MimoKexp
        The experimental controller.
    kexp_spectral_radius : float or None
        Spectral radius of the twin's exact linear closed loop with ``K_exp`` (``< 1``: stable).
    record_checks : dict
        ``{record: controller residual (A)}`` of recorded data (empty on the twin).
    """

    channels: Channels
    plant: MimoPlant
    truth: ChannelTwin | None
    kexp: MimoKexp
    kexp_spectral_radius: float | None
    record_checks: dict[str, float]

    @property
    def q(self) -> int:
        """Number of performance variables."""
        return self.channels.n_performance

    @property
    def p(self) -> int:
        """Number of measured outputs."""
        return self.channels.n_outputs

    @property
    def m(self) -> int:
        """Number of inputs."""
        return self.channels.n_inputs


def spectral_radius(ct: ChannelTwin, K: Any) -> float:
    """Spectral radius of the twin's exact linear closed loop with ``K``.

    Parameters
    ----------
    ct : ChannelTwin
        The twin.
    K : control.StateSpace
        The controller (``e_y`` or ``[r_z; e_y]`` inputs).

    Returns
    -------
    float
        ``max |eig|`` (``< 1``: stable).
    """
    A = np.asarray(ct.linear_closed_loop(K).A)
    return float(np.max(np.abs(np.linalg.eigvals(A)), initial=0.0))


def compute_mimo_plant(inp: StageInputs) -> MimoPlantStage:
    """Build or take the plant, design ``K_exp`` per loop, check it on the truth."""
    ch = channels_of(inp.cfg)
    checks: dict[str, float] = {}
    if inp.source is None:
        ct = build_twin(inp.cfg).with_channels(ch)
        plant: MimoPlant = ct
        truth: ChannelTwin | None = ct
    else:
        plant, truth = inp.source.plant, None  # type: ignore[assignment]
        names = (tuple(plant.input_names), tuple(plant.output_names),
                 tuple(plant.performance_names))
        if names != (ch.input_names, ch.output_names, ch.performance_names):
            raise DataError(f"the records' channels {names} are not plant.channels "
                            f"{(ch.input_names, ch.output_names, ch.performance_names)}")
        checks = {k: float(getattr(v, "controller_residual_a", np.nan))
                  for k, v in getattr(plant, "checks", {}).items()}
    kx = mimo_kexp(inp.cfg, ch, plant.ts_s)
    rho = None
    if truth is not None:
        rho = spectral_radius(truth, kx.K)
        if rho >= 1.0:
            raise DataError(f"K_exp per loop does not stabilize the twin with channels {ch.name!r} "
                            f"(closed-loop spectral radius {rho:.6f}); lower kexp.crossover_hz")
    inp.progress(1, 1)
    return MimoPlantStage(ch, plant, truth, kx, rho, checks)


def mimo_plant_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """Return the ``mimo_plant`` section of ``results.json``."""
    st = mimo_keys.MIMO_PLANT.of(out)
    ch, kx = st.channels, st.kexp
    return {"mimo_plant": {
        "kind": "twin" if st.truth is not None else "recorded",
        "channels": ch.name, "inputs": list(ch.input_names), "outputs": list(ch.output_names),
        "performance": list(ch.performance_names),
        "input_matrix": ch.input_matrix.tolist(), "output_matrix": ch.output_matrix.tolist(),
        "kexp": {"pairs": [[ch.input_names[j], ch.output_names[i]] for j, i in kx.pairs],
                 "gain": kx.siso.k, "crossover_hz_fem": kx.siso.crossover_hz,
                 "n_states": int(kx.K.nstates),
                 "truth_spectral_radius": st.kexp_spectral_radius},
        "record_checks": dict(st.record_checks)}}


MIMO_PLANT = Stage(
    name="mimo_plant", version="1", label="MIMO plant and K_exp per loop",
    thesis="Sec. 2.1, eq. (4.19)",
    what="the twin with the channels of [plant] channels (or the records), K_exp of eq. (4.19) "
         "tuned on the FEM model once per collocated loop, checked stable on the truth",
    needs=(), config=("twin", "plant", "kexp"),
    compute=compute_mimo_plant, results=mimo_plant_results, report=mimo_plant_section,
    cached=False)
