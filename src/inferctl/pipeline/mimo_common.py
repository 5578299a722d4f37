"""What the MIMO stages, ``inferctl plan`` and the recorded run share (issue 20).

The channels of ``[plant] channels``, the MIMO ``K_exp`` (the SISO eq. (4.19) controller of
``[kexp]`` tuned on the engineer's FEM model, once per collocated loop:
:mod:`inferctl.design.mimo_kexp`), and the MIMO experiment schedule of ``[mimo]``
(:func:`inferctl.experiment.mimo_schedule.mimo_schedule`).  All are pure functions of the
configuration, so the twin run, the plan and the recorded run use the same controller and the
same excitations without storing them.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.kexp import ExperimentalController, design_kexp
from inferctl.design.mimo_kexp import collocated_pairs, kexp_per_loop
from inferctl.experiment.mimo_schedule import MimoExperimentOptions, MimoSchedule, mimo_schedule
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import KexpSection, MimoSection, PlantSection
from inferctl.pipeline.kexp_steps import kexp_params
from inferctl.plant.channels import Channels, channels_from_mapping
from inferctl.plant.fem import engineer_model

__all__: list[str] = []


def channels_of(cfg: RunConfig) -> Channels:
    """Return the channel selection of ``[plant] channels``.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[plant]``.

    Returns
    -------
    Channels
        The selection (checked by the configuration schema).
    """
    return channels_from_mapping(PlantSection.of(cfg).channels)


@dataclass(frozen=True, eq=False)
class MimoKexp:
    """The MIMO experimental controller.

    Attributes
    ----------
    siso : ExperimentalController
        The eq. (4.19) controller on the FEM model's ``y`` (the thesis loop), per loop.
    K : control.StateSpace
        ``m x p`` discrete controller, ``u = -K y + r_u``.
    pairs : tuple of (int, int)
        ``(input, output)`` of each loop.
    """

    siso: ExperimentalController
    K: control.StateSpace
    pairs: tuple[tuple[int, int], ...]


def mimo_kexp(cfg: RunConfig, channels: Channels, ts_s: float) -> MimoKexp:
    """``K_exp`` per collocated loop, tuned on the engineer's FEM model (no truth, no pilot).

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[kexp]`` (corners and crossover, Hz).
    channels : Channels
        The selection.
    ts_s : float
        Sampling time (s).

    Returns
    -------
    MimoKexp
        The controller.
    """
    kx = KexpSection.of(cfg)
    fem = engineer_model()
    siso = design_kexp(fem[1, 0], params=kexp_params(cfg), crossover_hz=kx.crossover_hz, ts_s=ts_s)
    pairs = collocated_pairs(channels)
    return MimoKexp(siso, kexp_per_loop(siso.K_discrete, pairs, channels.n_inputs,
                                        channels.n_outputs), pairs)


def mimo_schedule_of(cfg: RunConfig, input_names: tuple[str, ...], ts_s: float) -> MimoSchedule:
    """Return the MIMO experiment schedule of ``[mimo]`` and the seed.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[mimo]`` and ``seed``.
    input_names : tuple of str
        The inputs.
    ts_s : float
        Sampling time (s).

    Returns
    -------
    MimoSchedule
        Identification and validation experiments.
    """
    mi = MimoSection.of(cfg)
    opts = MimoExperimentOptions(mi.period_s, mi.f_min_hz, mi.f_max_hz, mi.rms_a, mi.matrix,
                                 mi.n_periods, mi.n_transient_periods, mi.validation_n_periods)
    return mimo_schedule(input_names, ts_s, opts, cfg.seed)


def exact_closed_loop(plant: FrequencyResponse, K: control.StateSpace) -> NDArray[np.complex128]:
    """``[G; I] (I + K Gy)^{-1}`` (``r_u -> [z; y; u]``) of an exact plant FRF ``G = [Gz; Gy]``.

    Parameters
    ----------
    plant : FrequencyResponse
        ``u -> [z; y]``, shape ``(F, q + p, m)`` (the truth's FRF).
    K : control.StateSpace
        ``m x p`` controller (same time base).

    Returns
    -------
    ndarray, shape (F, q + p + m, m)
        The closed loop (eq. (3.11) for vectors).
    """
    G = plant.data
    m = G.shape[2]
    p = K.ninputs
    Kf = FrequencyResponse.from_system(K, plant.omega_rad_s).data
    Si = np.linalg.inv(np.eye(m) + Kf @ G[:, G.shape[1] - p:, :])
    return np.asarray(np.concatenate([G @ Si, Si], axis=1))
