"""The closed-loop MIMO FRF with the full covariance of ``vec(G)``, and the MIMO BLA (issue 20).

Experiments ``e = 1..n_exp`` excite the ``m`` inputs with ``r_u`` of an
:class:`~inferctl.experiment.mimo_multisine.OrthogonalMultisine`; each record holds
``x = [z; y; u]`` (``n_out = q + p + m`` channels).  Per excited line ``k``:

1. per experiment, :func:`~inferctl.experiment.frf.spectra` gives the period average
   ``X_e(k)`` (eq. (2.10)) of ``[r_u; x]`` and the covariance ``C_e(k)`` of the average of ``x``
   (eq. (2.12)-(2.13): the sample covariance of the period DFTs over ``M - 1``, divided by ``M``,
   with ``noise_bins=0``, or by default its estimate from the non-excited bins, docs/noise.md);
2. ``R(k) = [r_1 ... r_nexp]`` (``m x n_exp``, the known excitation: no noise, Sec. 2.2.3) and
   ``Y(k) = [x_1 ... x_nexp]`` (``n_out x n_exp``); the reference-based estimate is
   ``T_hat(k) = Y(k) R(k)^+`` (``R^{-1}`` for ``n_exp = m``; Pintelon and Schoukens 2012,
   Sec. 2.7 and 7.2), the closed loop ``r_u -> [z; y; u] = [Gz; Gy; I] S_i``,
   ``S_i = (I + K Gy)^{-1}`` (eq. (3.11) for vector signals);
3. the noise of different experiments is independent, so with ``vec`` the row-major stacking
   (the layout of :class:`~inferctl.lti.frd.FrequencyResponse`),
   ``Cov(vec T_hat) = (I ⊗ R^{+T}) blkdiag_e(C_e) (I ⊗ R^{+T})^H``, i.e.
   ``Cov(T_ik, T_jl) = sum_e R+[e, k] conj(R+[e, l]) C_e[i, j]`` (exact: ``R`` is known);
4. the plant ``G = [Gz; Gy] = T_zy T_u^{-1}`` (process sensitivity over input sensitivity) with
   the first-order covariance ``J Cov(vec T) J^H``, ``J = [I, -G] ⊗ T_u^{-T}``
   (``dG = [I, -G] dT T_u^{-1}`` and ``vec(A X B) = (A ⊗ B^T) vec X`` row-major).

For equal noise in the experiments, ``sum_{k} Var(T_ik) = C_ii tr((R R^H)^{-1})``; at a fixed
input power ``tr(R R^H)`` it is smallest, ``m^2 / tr(R R^H)``, when the eigenvalues of
``R R^H`` are equal (arithmetic-harmonic mean inequality), i.e. for an orthogonal design.

The MIMO BLA (:func:`mimo_bla`) averages the plant FRFs of random-phase realizations as
:mod:`inferctl.experiment.bla` does for SISO (same moments, per channel pair), and
:meth:`MimoBLA.distortion_ratio` applies the SISO detection
(:func:`~inferctl.experiment.shaping.distortion_ratio`) to every pair.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.experiment.bla import BestLinearApproximation, bla_moments
from inferctl.experiment.frf import Periodicity, PeriodSpectra, spectra
from inferctl.experiment.mimo_multisine import OrthogonalMultisine
from inferctl.experiment.mimo_records import MimoPlant, MimoSignalRecord, validate_mimo_record
from inferctl.experiment.protocol import check_ts
from inferctl.experiment.shaping import distortion_ratio
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import Discrete

__all__ = ["MimoBLA", "MimoClosedLoopFRF", "mimo_bla", "mimo_closed_loop_frf",
           "plant_from_mimo_closed_loop", "run_mimo_experiments"]

_COND_MAX = 1e8


@dataclass(frozen=True, eq=False)
class MimoClosedLoopFRF:
    """Closed-loop and plant FRF matrices from ``n_exp`` MIMO experiments, with covariance.

    Attributes
    ----------
    closed_loop : FrequencyResponse
        ``r_u -> [z; y; u]``, shape ``(F, q + p + m, m)``, full covariance of ``vec`` per line.
    plant : FrequencyResponse
        ``u -> [z; y]``, shape ``(F, q + p, m)``, first-order covariance.
    reference : ndarray, shape (F, m, n_exp)
        ``R(k)``, the period-averaged excitation spectra.
    n_periods_used, n_transient : int
        Periods averaged and dropped per experiment.
    spectra : tuple of PeriodSpectra
        Per experiment, the spectra of ``[r_u; z; y; u]``.
    """

    closed_loop: FrequencyResponse
    plant: FrequencyResponse
    reference: NDArray[np.complex128]
    n_periods_used: int
    n_transient: int
    spectra: tuple[PeriodSpectra, ...]

    @property
    def freqs_hz(self) -> NDArray[np.float64]:
        """Frequency grid in Hz."""
        return self.closed_loop.freqs_hz

    @property
    def noise_dof(self) -> int:
        """Complex samples behind each experiment's noise covariance (summed over experiments)."""
        return int(sum(s.noise_dof for s in self.spectra))


def _reference_inverse(R: NDArray[np.complex128], f_hz: NDArray[np.float64]) -> NDArray:
    """``R^+`` per line (``n_exp x m``), refusing a badly conditioned ``R``."""
    sv = np.linalg.svd(R, compute_uv=False)
    with np.errstate(divide="ignore"):
        cond = sv[:, 0] / sv[:, -1]
    bad = ~(cond <= _COND_MAX)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise DataError(f"the excitation matrix R is singular or ill-conditioned at "
                        f"{int(bad.sum())} line(s) (first {f_hz[k]:g} Hz, condition {cond[k]:.3g}):"
                        " the experiments do not separate the inputs; use an orthogonal design")
    return np.asarray(np.linalg.pinv(R), dtype=complex)


def plant_from_mimo_closed_loop(cl: FrequencyResponse, n_inputs: int) -> FrequencyResponse:
    """Plant ``G = T_zy T_u^{-1}`` from ``r_u -> [z; y; u]`` with first-order covariance.

    Parameters
    ----------
    cl : FrequencyResponse
        Shape ``(F, n_zy + m, m)``, the last ``m`` outputs ``u``, with covariance.
    n_inputs : int
        ``m``.

    Returns
    -------
    FrequencyResponse
        Shape ``(F, n_zy, m)``, outputs the first ``n_zy`` names of ``cl``, inputs the ``u`` names.

    Raises
    ------
    DataError
        Without covariance, a wrong shape, or a singular ``T_u`` at a line.
    """
    m = int(n_inputs)
    n_out, m_in = cl.shape
    if m_in != m or n_out <= m or cl.covariance is None:
        raise DataError(f"need the closed loop r_u -> [z; y; u] of shape (n_zy + {m}, {m}) with "
                        f"its covariance, got {cl.shape}")
    T = np.asarray(cl.data)
    nzy = n_out - m
    Tu = T[:, nzy:, :]
    if np.any(np.linalg.cond(Tu) > _COND_MAX):
        raise DataError("the input sensitivity T_u is singular at some line; the plant cannot be "
                        "obtained as T_zy T_u^{-1}")
    Tu_inv = np.linalg.inv(Tu)
    G = T[:, :nzy, :] @ Tu_inv
    A = np.concatenate([np.broadcast_to(np.eye(nzy), (*G.shape[:1], nzy, nzy)), -G], axis=2)
    J = np.einsum("fab,fdc->facbd", A, Tu_inv).reshape(T.shape[0], nzy * m, n_out * m)
    cov = J @ cl.covariance @ np.conj(np.swapaxes(J, 1, 2))
    return FrequencyResponse(cl.omega_rad_s, G, cl.outputs[:nzy], cl.outputs[nzy:], cl.timebase,
                             cov)


def mimo_closed_loop_frf(records: Sequence[object], design: OrthogonalMultisine, *,
                         n_transient: int, periodicity: Periodicity = "warn",
                         noise_bins: int | None = None) -> MimoClosedLoopFRF:
    """Estimate ``T_hat = Y R^+`` and the plant with their covariance (module docstring).

    Parameters
    ----------
    records : sequence of MIMO records
        One per experiment of ``design``, in order (``r_u`` columns named as the design's
        inputs; ``r_z = r_y = 0``).
    design : OrthogonalMultisine
        The excitation.
    n_transient : int
        Leading periods dropped per experiment.
    periodicity : {"warn", "raise", "ignore"}
        Transient check of :func:`~inferctl.experiment.frf.spectra`.
    noise_bins : int, optional
        ``0``: the period-to-period sample covariance (eq. (2.12)); default: the non-excited
        bins (:func:`~inferctl.experiment.frf.spectra`).

    Returns
    -------
    MimoClosedLoopFRF
        The FRFs and their covariance on the excited lines.

    Raises
    ------
    DataError
        Wrong number of records, channel names not the design's, nonzero ``r_z``/``r_y``,
        a record that is not its experiment's excitation, a singular ``R``.
    """
    recs = [validate_mimo_record(r, name=f"experiment {e}") for e, r in enumerate(records)]
    if len(recs) != design.n_experiments:
        raise DataError(f"the design has {design.n_experiments} experiments, got {len(recs)} "
                        "record(s)")
    r0: MimoSignalRecord = recs[0]
    for e, r in enumerate(recs):
        check_ts(r.ts_s, design.ts_s, f"experiment {e}", "design")
        if r.input_names != design.input_names:
            raise DataError(f"experiment {e}: inputs {list(r.input_names)} but the design excites "
                            f"{list(design.input_names)}")
        if (r.output_names, r.performance_names) != (r0.output_names, r0.performance_names):
            raise DataError(f"experiment {e}: outputs differ from experiment 0's")
        for sig in ("r_z", "r_y"):
            peak = float(np.max(np.abs(getattr(r, sig)), initial=0.0))
            if peak != 0.0:
                raise DataError(f"experiment {e}: {sig} must be zero (the excitation is r_u), "
                                f"max|{sig}| = {peak:.3g}")
    m, F = design.n_inputs, design.harmonics.size
    sps = []
    for e, r in enumerate(recs):
        x = np.hstack([r.r_u, r.z, r.y, r.u])
        sps.append(spectra(x, design.period_samples, design.harmonics, n_transient,
                           periodicity=periodicity, name=f"experiment {e}", noise_bins=noise_bins))
    R = np.stack([s.mean[:, :m] for s in sps], axis=2)           # (F, m, n_exp)
    want = design.reference_spectra()
    err = np.max(np.abs(R - want), axis=(0, 1)) / np.max(np.abs(want))
    if np.any(err > 1e-6):
        e = int(np.argmax(err))
        raise DataError(f"experiment {e}: r_u is not that experiment's excitation of the design "
                        f"(relative difference {err[e]:.3g}); records out of order?")
    Y = np.stack([s.mean[:, m:] for s in sps], axis=2)           # (F, n_out, n_exp)
    C = np.stack([s.covariance[:, m:, m:] for s in sps], axis=1)  # (F, n_exp, n_out, n_out)
    Rp = _reference_inverse(R, design.freqs_hz)                 # (F, n_exp, m)
    T = Y @ Rp
    n_out = T.shape[1]
    cov = np.einsum("fek,fel,feij->fikjl", Rp, np.conj(Rp), C).reshape(F, n_out * m, n_out * m)
    outs = (*r0.performance_names, *r0.output_names, *r0.input_names)
    cl = FrequencyResponse(design.omega_rad_s, T, outs, tuple(f"r_{n}" for n in r0.input_names),
                           Discrete(r0.ts_s), cov)
    plant = plant_from_mimo_closed_loop(cl, m)
    return MimoClosedLoopFRF(cl, plant, R, sps[0].n_periods_used, int(n_transient), tuple(sps))


def run_mimo_experiments(plant: MimoPlant, controller: object, design: OrthogonalMultisine, *,
                         n_periods: int, n_transient: int, seed: int,
                         periodicity: Periodicity = "warn",
                         noise_bins: int | None = None) -> MimoClosedLoopFRF:
    """Run the ``n_exp`` experiments of ``design`` (noise seeds ``seed + e``) and estimate the FRF.

    Parameters
    ----------
    plant : MimoPlant
        E.g. ``DigitalTwin.build().with_channels("a1_a3")``.
    controller : object
        The controller in the loop (``m`` outputs).
    design : OrthogonalMultisine
        The excitation; its input names must be the plant's.
    n_periods, n_transient : int
        Periods applied and dropped per experiment.
    seed : int
        Base noise seed.
    periodicity, noise_bins
        As :func:`mimo_closed_loop_frf`.

    Returns
    -------
    MimoClosedLoopFRF
        The estimate.

    Raises
    ------
    DataError
        For a design whose inputs are not the plant's, or as :func:`mimo_closed_loop_frf`.
    """
    if tuple(plant.input_names) != design.input_names:
        raise DataError(f"the design excites {list(design.input_names)} but the plant's inputs "
                        f"are {list(plant.input_names)}")
    recs = [plant.run_closed_loop(controller, r_u=design.signals(e, n_periods), seed=seed + e)
            for e in range(design.n_experiments)]
    return mimo_closed_loop_frf(recs, design, n_transient=n_transient, periodicity=periodicity,
                                noise_bins=noise_bins)


@dataclass(frozen=True, eq=False)
class MimoBLA:
    """The BLA of the plant ``u -> [z; y]`` per channel pair, with noise and total variances.

    Attributes
    ----------
    plant : FrequencyResponse
        ``G_bla``, shape ``(F, q + p, m)``.
    var_noise, var_total : ndarray, shape (F, q + p, m)
        Variance of ``G_bla`` from noise, and from noise and nonlinear distortions.
    n_realizations, n_periods, noise_dof : int
        As :class:`~inferctl.experiment.bla.BestLinearApproximation`.
    realizations : ndarray, shape (M, F, q + p, m)
        The per-realization plant FRFs.
    """

    plant: FrequencyResponse
    var_noise: NDArray[np.float64]
    var_total: NDArray[np.float64]
    n_realizations: int
    n_periods: int
    noise_dof: int
    realizations: NDArray[np.complex128]

    @property
    def var_distortion(self) -> NDArray[np.float64]:
        """Distortion part of the variance of ``G_bla`` (``var_total - var_noise``, clipped at 0)."""
        return np.maximum(self.var_total - self.var_noise, 0.0)

    def pair(self, output: int | str, input: int | str) -> BestLinearApproximation:  # noqa: A002
        """Return the SISO BLA of one channel pair (for the SISO detection and shaping tools).

        Parameters
        ----------
        output, input : int or str
            Output and input (index or name).

        Returns
        -------
        BestLinearApproximation
            With one output: ``plant`` (F, 1, 1) and variances (F, 1).
        """
        i = self.plant.outputs.index(output) if isinstance(output, str) else int(output)
        j = self.plant.inputs.index(input) if isinstance(input, str) else int(input)
        frd = self.plant.sel([i], [j])
        return BestLinearApproximation(frd, self.var_noise[:, i:i + 1, j],
                                       self.var_total[:, i:i + 1, j], self.n_realizations,
                                       self.n_periods, self.realizations[:, :, i:i + 1, j],
                                       self.noise_dof)

    def distortion_ratio(self, n_periods: int | None = None, *,
                         significance: float = 0.999) -> NDArray[np.float64]:
        """Per line and pair, the predicted ``(noise + distortion) / noise`` variance ratio.

        :func:`~inferctl.experiment.shaping.distortion_ratio` of every :meth:`pair` (ratios not
        significantly above 1 at the F-test level are 1).

        Parameters
        ----------
        n_periods : int, optional
            Periods per realization of the FRF the ratio is predicted for.
        significance : float
            Quantile of the no-distortion test.

        Returns
        -------
        ndarray, shape (F, q + p, m)
            The ratio (>= 1).
        """
        n_out, m = self.plant.shape
        return np.stack([np.stack([distortion_ratio(self.pair(i, j), n_periods,
                                                    significance=significance)
                                   for j in range(m)], axis=1) for i in range(n_out)], axis=1)


def mimo_bla(results: Sequence[MimoClosedLoopFRF]) -> MimoBLA:
    """Estimate the robust BLA from ``M >= 2`` random-phase realizations of a MIMO design (same lines).

    Parameters
    ----------
    results : sequence of MimoClosedLoopFRF
        One per realization (:meth:`OrthogonalMultisine.realization
        <inferctl.experiment.mimo_multisine.OrthogonalMultisine.realization>`).

    Returns
    -------
    MimoBLA
        Mean plant FRF and its variances per channel pair (moments of
        :func:`~inferctl.experiment.bla.bla_moments`).

    Raises
    ------
    DataError
        For fewer than two realizations or different grids or channels.
    """
    if len(results) < 2:
        raise DataError(f"the BLA needs at least 2 realizations, got {len(results)}")
    p0 = results[0].plant
    for r in results[1:]:
        if (r.plant.omega_rad_s.shape != p0.omega_rad_s.shape
                or not np.allclose(r.plant.omega_rad_s, p0.omega_rad_s)
                or (r.plant.outputs, r.plant.inputs) != (p0.outputs, p0.inputs)):
            raise DataError("BLA realizations must share the frequency grid and the channels")
    G = np.stack([r.plant.data for r in results])                 # (M, F, n, m)
    s2n = np.stack([r.plant.std() ** 2 for r in results])
    g_bla, var_total, var_noise = bla_moments(G, s2n)
    frd = FrequencyResponse(p0.omega_rad_s, g_bla, p0.outputs, p0.inputs, p0.timebase)
    dof = sum(r.noise_dof for r in results)
    return MimoBLA(frd, var_noise, var_total, len(results), results[0].n_periods_used, dof, G)
