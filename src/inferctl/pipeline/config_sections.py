"""Typed sections of the run configuration, one frozen dataclass per top-level table (issue 19).

Each class mirrors one section of the schema table
(:data:`inferctl.pipeline.config_schema.KEYS`, defaults in ``config/default.toml``): one field
per key, of the key's type, with the default as its default.  ``tests/pipeline/
test_config_sections.py`` compares the fields with the schema's keys per section (names, types,
defaults), so a key cannot exist in one and not in the other.

A stage reads its configuration as ``inp.section(WeightsSection)``
(:meth:`inferctl.pipeline.stage.StageInputs.section`): the typed view is built from the
stage's declared sections only (``Stage.config``), the very sections its cache key is made of,
so what a stage can read is what its key covers.  A results function, which sees the whole
configuration, reads ``StepSection.of(cfg)``.  Frequencies in Hz, times in s, as in the file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar, TypeVar

from inferctl.pipeline.config import RunConfig

__all__: list[str] = []

S = TypeVar("S", bound="ConfigSection")


@dataclass(frozen=True)
class ConfigSection:
    """Base of the typed sections: :meth:`of` reads the section ``NAME`` of a configuration."""

    NAME: ClassVar[str] = ""

    @classmethod
    def from_mapping(cls: type[S], data: Mapping[str, Any]) -> S:
        """Build the section from its table (validated by the schema: values of their type).

        Parameters
        ----------
        data : Mapping
            The section's table, e.g. ``cfg.data["weights"]``.

        Returns
        -------
        ConfigSection
            The typed section (lists become tuples).
        """
        kw = {f.name: tuple(v) if isinstance(v := data[f.name], list) else v for f in fields(cls)}
        return cls(**kw)

    @classmethod
    def of(cls: type[S], cfg: RunConfig) -> S:
        """Read the section from a configuration (or a stage's view of it).

        Parameters
        ----------
        cfg : RunConfig
            The configuration; a stage's view raises ``KeyError`` for an undeclared section.

        Returns
        -------
        ConfigSection
            The typed section.
        """
        return cls.from_mapping(cfg.data[cls.NAME])


@dataclass(frozen=True)
class TwinSection(ConfigSection):
    """``[twin]``: the digital twin's noise and nonlinearity switches and its parameters.

    Attributes
    ----------
    noise, nonlinearity : bool
        Sensor noise, quantization and drift; hardening bracket spring.
    params : Mapping
        ``[twin.params]`` overrides of :class:`~inferctl.plant.twin.TwinParams` (open table,
        checked against :data:`~inferctl.plant.twin_config.TWIN_PARAM_SPECS`).
    """

    NAME: ClassVar[str] = "twin"
    noise: bool = True
    nonlinearity: bool = True
    params: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ExperimentSection(ConfigSection):
    """``[experiment]``: the multisine experiments (Sec. 2.2.3).

    The schedule's own view, with the seed and the validation periods, is
    :class:`~inferctl.experiment.schedule.ExperimentConfig`.

    Attributes
    ----------
    period_s, duration_s : float
        Multisine period and identification length (s).
    n_transient_periods : int
        Leading periods dropped.
    f_min_hz, f_max_hz : float
        Excited band (Hz).
    rms_a : float
        RMS of the excitation of ``r_u`` (A).
    phases : str
        ``"random"``, ``"schroeder"`` or ``"crest"``.
    frf_error_f_max_hz : float
        Upper frequency of the FRF error against the truth (Hz).
    n_realizations : int
        Random-phase realizations averaged to the BLA.
    detection_duration_s : float
        Distortion detection experiment (s; 0: none).
    distortion_ratio_max, min_amplitude_scale : float
        Shaping of distorted lines (ratio; smallest amplitude factor).
    """

    NAME: ClassVar[str] = "experiment"
    period_s: float = 1.0
    duration_s: float = 1200.0
    n_transient_periods: int = 10
    f_min_hz: float = 1.0
    f_max_hz: float = 499.0
    rms_a: float = 1.25
    phases: str = "random"
    frf_error_f_max_hz: float = 400.0
    n_realizations: int = 8
    detection_duration_s: float = 1200.0
    distortion_ratio_max: float = 4.0
    min_amplitude_scale: float = 0.05


@dataclass(frozen=True)
class KexpSection(ConfigSection):
    """``[kexp]``: the experimental controller ``K_exp`` (eq. 4.19, Sec. 4.5.2) and its pilot.

    Attributes
    ----------
    fz_hz, fp_hz, fi_hz, fr_hz : float
        Lead zero, lead pole, integrator zero, roll-off pole (Hz).
    crossover_hz : float
        First crossover of ``|Gy K_exp|`` (Hz).
    min_gain_margin_db, min_phase_margin_deg, max_sensitivity_db : float
        Accepted margins (dB, deg, dB).
    pilot_assumed_delay_samples : float
        Extra delay assumed on the FEM model for the pilot gain (samples).
    pilot_min_gain_margin_db : float
        Gain margin of the pilot on the FEM model (dB).
    min_crossover_ratio : float
        Lowest accepted crossover, fraction of ``crossover_hz``.
    pilot_max_abs_u : float
        A pilot with a larger ``|u|`` is unbounded (A).
    pilot_periodicity_tol : float
        Relative rms change between the last two periods of a periodic pilot.
    max_pilot_attempts : int
        Pilots tried (each failure halves the gain).
    """

    NAME: ClassVar[str] = "kexp"
    fz_hz: float = 3.67
    fp_hz: float = 77.0
    fi_hz: float = 2.75
    fr_hz: float = 121.0
    crossover_hz: float = 11.0
    min_gain_margin_db: float = 6.0
    min_phase_margin_deg: float = 15.0
    max_sensitivity_db: float = 12.0
    pilot_assumed_delay_samples: float = 2.0
    pilot_min_gain_margin_db: float = 3.0
    min_crossover_ratio: float = 0.4
    pilot_max_abs_u: float = 50.0
    pilot_periodicity_tol: float = 0.2
    max_pilot_attempts: int = 4


@dataclass(frozen=True)
class WeightsSection(ConfigSection):
    """``[weights]``: the control-relevant weights (Sec. 4.5.2, eq. 3.14).

    Attributes
    ----------
    w1_fz_hz, w1_fp_hz, w1_fi_hz, w1_fr_hz : float
        Corners of ``W1`` (Hz).
    w1_bandwidth_hz : float
        Crossover the ``W1`` gain is set for (Hz).
    alpha : float
        Scaling of the ``r_y`` channel.
    tr_fb_hz : float
        Bandwidth of the reference filter ``Tr`` (Hz).
    beta1, beta2 : float
        ``W`` and ``V`` scalings.
    criterion : str
        ``"tracking"`` or ``"thesis"``.
    tracking_corner_hz : float
        Corner of the reference weight ``W_r`` (Hz).
    tracking_dc_gain : float
        DC gain of ``W_r``.
    """

    NAME: ClassVar[str] = "weights"
    w1_fz_hz: float = 20.0
    w1_fp_hz: float = 180.0
    w1_fi_hz: float = 15.0
    w1_fr_hz: float = 480.0
    w1_bandwidth_hz: float = 60.0
    alpha: float = 1.0
    tr_fb_hz: float = 60.0
    beta1: float = 1.25
    beta2: float = 1.25
    criterion: str = "tracking"
    tracking_corner_hz: float = 5.0
    tracking_dc_gain: float = 1000.0


@dataclass(frozen=True)
class SynthesisSection(ConfigSection):
    """``[synthesis]``: the nominal H-infinity syntheses.

    Attributes
    ----------
    gamma_rel_tol : float
        Relative tolerance of the gamma bisection.
    """

    NAME: ClassVar[str] = "synthesis"
    gamma_rel_tol: float = 1e-4


@dataclass(frozen=True)
class IdentificationSection(ConfigSection):
    """``[identification]``: the control-relevant fit (Ch. 4).

    Attributes
    ----------
    order : int or str
        Model order or ``"auto"`` (order scan).
    n_lawson : int
        Lawson iterations of the final fit (eq. 4.10).
    order_range : tuple of int
        ``(lo, hi)`` orders of the scan, or ``()``.
    """

    NAME: ClassVar[str] = "identification"
    order: int | str = "auto"
    n_lawson: int = 50
    order_range: tuple[int, ...] = (5, 14)


@dataclass(frozen=True)
class StepSection(ConfigSection):
    """``[step]``: the reference step of the step responses (Fig. 5.4).

    Attributes
    ----------
    step_m : float
        Step height in ``r_z`` (m).
    t_step_s, t_end_s : float
        Time of the step and end of the simulation (s).
    """

    NAME: ClassVar[str] = "step"
    step_m: float = 5e-5
    t_step_s: float = 0.1
    t_end_s: float = 1.0


@dataclass(frozen=True)
class ValidationSection(ConfigSection):
    """``[validation]``: model validation for robust control (Ch. 6).

    Attributes
    ----------
    probability : float
        Probability level of the disturbance model (eq. 6.32).
    bound : str
        ``"consistent"`` or ``"smallest"`` (Prop. 6.1).
    combine : str
        ``"intersection"`` or ``"envelope"`` (how the data sets' consistent sets combine).
    between_lines_zeta_safety : float
        Damping factor of the between-lines bound near light modes (0, the default: off).
    n_periods : int
        Periods per validation data set (Sec. 6.2.2).
    disturbance_variance : str
        ``"noise"`` or ``"noise+distortion"``.
    dense_period_s : float
        Period of the dense fifth data set (s; 0: none).
    dense_f_max_hz : float
        Its highest line (Hz).
    low_amplitude : float
        Amplitude of the low-amplitude sixth data set relative to the identification input
        (0: none).
    max_order_u, max_order_z : int
        Highest orders of the overbounds ``W_u``, ``W_z``.
    tightness_target : float
        Median ``|W| / gamma`` reported as met.
    overbound_warp, overbound_slack_margin : float
        Warp and feasibility margin of the overbound fits (0, 0: off).
    """

    NAME: ClassVar[str] = "validation"
    probability: float = 0.99
    bound: str = "consistent"
    combine: str = "intersection"
    between_lines_zeta_safety: float = 0.0
    n_periods: int = 1200
    disturbance_variance: str = "noise+distortion"
    dense_period_s: float = 20.0
    dense_f_max_hz: float = 30.0
    low_amplitude: float = 0.0
    max_order_u: int = 8
    max_order_z: int = 15
    tightness_target: float = 1.5
    overbound_warp: float = 0.0
    overbound_slack_margin: float = 0.0


@dataclass(frozen=True)
class RobustSection(ConfigSection):
    """``[robust]``: robust synthesis by skewed-mu D-K iteration (Ch. 7, eq. 7.6).

    Attributes
    ----------
    dk_max_iter : int
        Bound on D-K iterations per design.
    dscale_max_order : int
        Highest order of a fitted D-scale.
    dscale_fit_loss_tol : float
        D-step fit-loss tolerance.
    dk_rel_tol : float
        Convergence tolerance of the peak.
    dk_max_stall : int
        Iterations without improvement before stopping.
    kstep_gamma_rel_tol : float
        Gamma bisection tolerance of each K-step.
    kstep_suboptimal : float
        Each K-step's central controller at this factor times its bracket's upper end.
    n_freq : int
        Points of the analysis grid.
    dc_tracking, reduce, certify : bool
        Grade ``K9_RP_dc``; reduce the controllers; certify ``J_WC`` over all frequencies.
    reduce_rel_tol : float
        Reduced ``J_WC`` within this of the full controller's.
    """

    NAME: ClassVar[str] = "robust"
    dk_max_iter: int = 10
    dscale_max_order: int = 8
    dscale_fit_loss_tol: float = 0.001
    dk_rel_tol: float = 0.005
    dk_max_stall: int = 2
    kstep_gamma_rel_tol: float = 0.001
    kstep_suboptimal: float = 1.01
    n_freq: int = 120
    dc_tracking: bool = True
    reduce: bool = True
    reduce_rel_tol: float = 0.02
    certify: bool = True


@dataclass(frozen=True)
class PlantSection(ConfigSection):
    """``[plant]``: the plant of the run (issue 10).

    Attributes
    ----------
    kind : str
        ``"twin"`` or ``"recorded"``.
    data_dir : str
        Plan folder with ``records/`` (resolved against the config file's folder).
    """

    NAME: ClassVar[str] = "plant"
    kind: str = "twin"
    data_dir: str = ""
    channels: str | dict[str, Any] = "siso"

    @property
    def is_siso(self) -> bool:
        """Whether the run is the thesis's SISO loop (the SISO graph; issue 20)."""
        return self.channels == "siso"


@dataclass(frozen=True)
class MimoSection(ConfigSection):
    """``[mimo]``: the MIMO method of the graph :data:`~inferctl.pipeline.mimo_graph.MIMO_STAGES` (issue 20).

    Attributes
    ----------
    period_s : float
        Multisine period (s).
    f_min_hz, f_max_hz : float
        Excited band (Hz).
    rms_a : float
        rms of each input's excitation (A).
    matrix : str
        ``"dft"`` or ``"hadamard"``.
    n_periods, n_transient_periods, validation_n_periods : int
        Periods per identification experiment, dropped, per validation experiment.
    nu_range : tuple of int
        Column degrees ``[lo, hi]`` of the order scan (orders ``m nu``).
    n_lawson, max_gn : int
        Lawson iterations per fit; LM iterations per Lawson step.
    bandwidth_hz : float
        Crossover of each decoupled loop's weight (Hz).
    null_scale : float
        Static weight of the null directions.
    gamma_rel_tol : float
        Gamma tolerance of the nominal designs.
    probability : float
        Probability of the consistent ellipsoids.
    quantile : str
        ``"hotelling"`` or ``"chi2"``.
    overbound_max_order : int
        Order cap of the scalar overbounds.
    column_scaling : bool
        Static column scaling of ``Delta_u``.
    dk_max_iter, dk_max_order, dk_stride : int
        D-K iterations, D-scale order, grid stride.
    compare : bool
        Also run the comparison of the configurations (stage ``mimo_comparison``).
    robust_problems : str
        ``"both"``, ``"nine"`` (``K9_RP`` only) or ``"four"`` (``K4_RP`` only).
    """

    NAME: ClassVar[str] = "mimo"
    period_s: float = 0.25
    f_min_hz: float = 4.0
    f_max_hz: float = 496.0
    rms_a: float = 0.9
    matrix: str = "dft"
    n_periods: int = 6
    n_transient_periods: int = 2
    validation_n_periods: int = 10
    nu_range: tuple[int, ...] = (6, 7)
    n_lawson: int = 8
    max_gn: int = 10
    bandwidth_hz: float = 60.0
    null_scale: float = 0.03
    gamma_rel_tol: float = 0.01
    probability: float = 0.99
    quantile: str = "hotelling"
    overbound_max_order: int = 8
    column_scaling: bool = True
    dk_max_iter: int = 3
    dk_max_order: int = 4
    dk_stride: int = 2
    robust_problems: str = "both"
    compare: bool = False


#: Every typed section, in the order of ``config/default.toml``.
SECTIONS: tuple[type[ConfigSection], ...] = (
    TwinSection, ExperimentSection, KexpSection, WeightsSection, SynthesisSection,
    IdentificationSection, ValidationSection, RobustSection, StepSection, PlantSection, MimoSection)
