"""A small, self-consistent results dict with the sections the report's first screen and the
invariant check read (shapes of ``results.json``; the numbers are made up but consistent).
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

_STEPS_OK = {"final_ratio": 1.0, "overshoot_pct": 20.0, "settling_time_s": 0.2, "rise_time_s": 0.01,
             "peak_u": 2.0, "step": 5e-5, "band": 0.02, "tracks": True}
_STEPS_LOW = {**_STEPS_OK, "final_ratio": 0.26, "overshoot_pct": 0.0, "settling_time_s": math.inf,
              "rise_time_s": math.inf, "tracks": False}


def _cand(p9: float | None, p4: float | None, jm: float, jt: float | None, stable: bool,
          tracks: bool) -> dict[str, Any]:
    rs = (p9 is not None and math.isfinite(p9)) or (p4 is not None and math.isfinite(p4))
    return {"J_wc_P9": p9, "J_wc_P4": p4, "J_model": jm, "J_truth": jt, "stable_on_twin": stable,
            "final_ratio_model": 1.0 if tracks else 0.26, "final_ratio_twin": 1.0 if tracks else 0.26,
            "robustly_stable": rs, "tracks": tracks,
            "eligible": rs and stable and tracks, "export_file": ""}


def twin_results() -> dict[str, Any]:
    """A twin run's results: K9_RP_dc recommended (K9_RP does not track)."""
    f = np.linspace(1.0, 100.0, 100)
    nom = np.exp(-f / 50.0) + 0.1j
    cands = {
        "K_exp": _cand(155.0, 96.0, 154.0, 145.0, True, True),
        "K4_NP": _cand(math.inf, math.inf, 24.0, 24.3, True, True),
        "K9_NP": _cand(math.inf, None, 6.1, 6.4, True, False),
        "K4_RP": _cand(28.2, 3.67, 26.6, 26.9, True, True),
        "K9_RP": _cand(8.53, None, 8.38, 8.42, True, False),
        "K9_RP_dc": _cand(9.02, None, 8.82, 8.88, True, True),
    }
    J = {n: {"J_model": {"J4": c["J_wc_P4"] and c["J_model"] / 10 if c["J_wc_P4"] else None,
                         "J9": c["J_model"]},
             "J_wc": {"P4": c["J_wc_P4"], "P9": c["J_wc_P9"]},
             "J_truth": {"J4": None, "J9": c["J_truth"]}} for n, c in cands.items()}
    for n, c in cands.items():  # J4 on the model below J_WC(P4)
        if c["J_wc_P4"] is not None and math.isfinite(c["J_wc_P4"]):
            J[n]["J_model"]["J4"] = 0.99 * c["J_wc_P4"]
    return {
        "config": {"seed": 2010, "step": {"step_m": 5e-5, "t_step_s": 0.1}},
        "twin": {"modes_hz": [4.5]},
        "identification": {"order": 13},
        "kexp": {"margins": {"phase_margin_deg": 19.3}},
        "bla": {"n_realizations": 8, "n_periods": 140},
        "fem_design": {"stable_on_twin": {"K_exp": True, "K4_NP": False},
                       "J_truth": {"K_exp": {"J4": 90.0, "J9": 145.0}, "K4_NP": {"J4": None, "J9": None}},
                       "ratio_model": 2.9},
        "nominal": {"ratio_model": 3.94, "ratio_truth": 3.79,
                    "stable_on_twin": {"K_exp": True, "K4_NP": True, "K9_NP": True},
                    "J_truth": {"K_exp": {"J4": 90.0, "J9": 145.0}, "K4_NP": {"J4": 2.9, "J9": 24.3},
                                "K9_NP": {"J4": None, "J9": 6.4}}},
        "validation": {"coverage_truth": {"gamma_u_consistent": 0.995, "gamma_z_consistent": 0.993}},
        "robust": {"J": J, "ratio_wc": 28.2 / 8.53, "ratio_wc_np": None, "guarantee_holds": True,
                   "stable_on_twin": dict.fromkeys(cands, True), "warnings": [],
                   "guarantee": {"K9_RP_dc": {"holds": True, "applies": True}}},
        "summary": {
            "has_twin": True, "data": "twin",
            "recommended": {"name": "K9_RP_dc", "reason": "K9_RP_dc has the smallest guaranteed "
                            "worst case J_WC(P9) among the controllers that track z.",
                            "caveat": None, "tracks": True, "J_wc_P9": 9.02, "J_truth": 8.88,
                            "J_model": 8.82, "performance": 8.88,
                            "performance_label": "J9 measured on the twin's exact FRF",
                            "steps_model": dict(_STEPS_OK), "steps_twin": dict(_STEPS_OK),
                            "has_twin": True, "export_file": "controllers/K9_RP_dc_robust.json"},
            "candidates": cands,
            "headline": {"ratio_nominal": 3.94, "ratio_wc": 28.2 / 8.53, "ratio_wc_np": None,
                         "thesis": {"ratio_nominal": 4.16, "ratio_wc": 4.55, "ratio_wc_np": 6.48}},
        },
        "figures": {
            "fig6_10": {"freqs_hz": f, "Nz": {"nominal": nom, "mag_min": 0.9 * np.abs(nom),
                                              "mag_max": 1.1 * np.abs(nom)}},
            "fig_bla": {"freqs_hz": f, "std_noise_z": np.full(f.size, 1.0),
                        "std_total_z": np.full(f.size, 1.2), "std_noise_y": np.full(f.size, 1.0),
                        "std_total_y": np.full(f.size, 0.9)},
        },
        "warnings": [],
        "run": {"run_id": "test-run"},
    }


def recorded_results() -> dict[str, Any]:
    """The same run on recorded data: no truth, no twin."""
    r = copy.deepcopy(twin_results())
    del r["twin"], r["validation"]["coverage_truth"]
    r["plant_source"] = {"snr_y_db": 50.0, "snr_z_db": 48.0}
    for sec in ("nominal", "fem_design"):
        r[sec].pop("J_truth"), r[sec].pop("stable_on_twin")
    r["robust"].pop("guarantee"), r["robust"].pop("guarantee_holds"), r["robust"].pop("stable_on_twin")
    for j in r["robust"]["J"].values():
        j.pop("J_truth")
    s = r["summary"]
    s["has_twin"], s["data"] = False, "recorded data"
    rec = s["recommended"]
    rec.update(has_twin=False, J_truth=None, steps_twin=None, performance=rec["J_model"],
               performance_label="J9 predicted on the identified model (recorded data: no truth)")
    for c in s["candidates"].values():
        c.update(J_truth=None, stable_on_twin=True, final_ratio_twin=None)  # the test passes: no twin
    return r
