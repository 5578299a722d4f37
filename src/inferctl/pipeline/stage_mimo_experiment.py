"""Stage ``mimo_experiment``: orthogonal multisine experiments, FRF matrix with covariance (issue 20).

The identification entries of the MIMO schedule (:func:`~inferctl.pipeline.mimo_common.
mimo_schedule_of`: ``n_exp = m`` experiments of a DFT/Hadamard design) run on the plant under
``K_exp`` (:func:`~inferctl.experiment.mimo_schedule.run_mimo_group`); the covariance is the
period-to-period scatter (eq. (2.12)-(2.13)).  On the twin the estimate is graded against the
exact closed loop per channel pair in units of its std (``docs/mimo.md``: the median of
``|e|/std`` is ``c(nu) = sqrt(nu (2^(1/nu) - 1))`` for ``nu = n_exp (M - 1)`` samples).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from inferctl.experiment.mimo_frf import MimoClosedLoopFRF
from inferctl.experiment.mimo_rounding import drop_rounding_noise
from inferctl.experiment.mimo_schedule import run_mimo_group
from inferctl.identify.mimo_fit import PairDiagnostics, pair_diagnostics
from inferctl.pipeline import mimo_keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import MimoSection
from inferctl.pipeline.mimo_common import exact_closed_loop, mimo_schedule_of
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.report.sections_mimo import mimo_experiment_section

__all__: list[str] = []


@dataclass(frozen=True, eq=False)
class MimoExperimentStage:
    """The identification experiments.

    Attributes
    ----------
    frf : MimoClosedLoopFRF
        Closed loop ``r_u -> [z; y; u]`` and plant with covariance.
    matrix : str
        The orthogonal design across experiments.
    crest_factors : ndarray
        Per input and experiment.
    truth_pairs : PairDiagnostics or None
        ``|T_hat - T_true| / std`` per pair on the twin; ``None`` without truth.
    """

    frf: MimoClosedLoopFRF
    matrix: str
    crest_factors: np.ndarray
    truth_pairs: PairDiagnostics | None


def median_at_noise_level(nu: int) -> float:
    """Median of ``|e| / s`` for an estimated std with ``nu`` complex samples: ``sqrt(nu (2^(1/nu) - 1))``.

    Parameters
    ----------
    nu : int
        Complex samples behind the variance.

    Returns
    -------
    float
        The median (``sqrt(ln 2) = 0.833`` for ``nu -> inf``).
    """
    return float(np.sqrt(nu * (2.0 ** (1.0 / nu) - 1.0)))


def compute_mimo_experiment(inp: StageInputs) -> MimoExperimentStage:
    """Run the identification group of the MIMO schedule on the plant."""
    pl = inp.get(mimo_keys.MIMO_PLANT)
    sched = mimo_schedule_of(inp.cfg, pl.channels.input_names, pl.plant.ts_s)
    entries = sched.group("identification")
    # a channel without feedback (a2) is noise free: its rounding-level scatter set to 0
    res = drop_rounding_noise(run_mimo_group(pl.plant, pl.kexp.K, entries, noise_bins=0))
    diag = None
    if pl.truth is not None:
        T = exact_closed_loop(pl.truth.frf(res.closed_loop.omega_rad_s), pl.kexp.K)
        diag = pair_diagnostics(res.closed_loop, T)
    inp.progress(1, 1)
    return MimoExperimentStage(res, inp.section(MimoSection).matrix,
                               entries[0].design.crest_factors(), diag)


def pairs_json(d: PairDiagnostics) -> dict[str, Any]:
    """Return a :class:`PairDiagnostics` as JSON (``[output][input]`` nested lists)."""
    return {"outputs": list(d.outputs), "inputs": list(d.inputs), "median": d.median.tolist(),
            "rms": d.rms.tolist(), "frac_above_3": d.frac_above_3.tolist(),
            "worst_hz": d.worst_hz.tolist(), "overall_median": d.overall_median()}


def mimo_experiment_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """Return the ``mimo_experiment`` section of ``results.json``."""
    st = mimo_keys.MIMO_EXPERIMENT.of(out)
    f = st.frf.freqs_hz
    n_exp = st.frf.reference.shape[2]
    nu = n_exp * (st.frf.n_periods_used - 1)
    body: dict[str, Any] = {
        "n_experiments": int(n_exp), "matrix": st.matrix, "n_lines": int(f.size),
        "f_min_hz": float(f[0]), "f_max_hz": float(f[-1]),
        "n_periods_used": st.frf.n_periods_used, "n_transient": st.frf.n_transient,
        "crest_factor_max": float(np.max(st.crest_factors)),
        "noise_dof": nu, "median_at_noise_level": median_at_noise_level(nu),
        "truth": None if st.truth_pairs is None else pairs_json(st.truth_pairs)}
    return {"mimo_experiment": body}


MIMO_EXPERIMENT = Stage(
    name="mimo_experiment", version="1", label="MIMO closed-loop experiments",
    thesis="Sec. 2.2, eq. (2.10)-(2.13)",
    what="orthogonal random-phase multisines (DFT/Hadamard across m experiments) under K_exp, "
         "FRF matrix T = Y R^+ with its full covariance, graded per pair on the truth",
    needs=("mimo_plant",), config=("seed", "mimo"),
    compute=compute_mimo_experiment, results=mimo_experiment_results,
    report=mimo_experiment_section)
