"""The safeguards of the iteration (issue 21, docs/iterate.md), on records made up for the purpose.

References: the rules themselves (a candidate that does not stabilize the model or has an
infinite J_WC never goes in the loop; the returned step has the smallest J_WC; a larger J_WC
ends the iteration; both relative changes below the tolerance end it as converged).
"""

import json
import math

import control
import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.experiment.loop_gain import GAIN_MAX, GAIN_MIN
from inferctl.pipeline.iterate import IterateOptions, _decide, excitation_gain_after, step_number
from inferctl.pipeline.iterate_record import IterationRecord
from inferctl.report.export import export_controllers


def _rec(step, J, J_wc):
    return IterationRecord(step, f"step_{step}", "K_exp", "K9_RP", J, J_wc, None, None, None, None,
                           None, None, None, None, 0.1, 0.1, None, None, None, 1.0)


OPT = IterateOptions(max_steps=4, rel_tol=0.01)


def test_an_unsafe_candidate_stops_and_keeps_the_best():
    recs = [_rec(0, 7.0, 7.3), _rec(1, math.inf, math.inf)]
    best, why = _decide(recs, 0, OPT)
    assert best == 0 and "does not stabilize the identified model" in why
    best, why = _decide([_rec(0, 7.0, math.inf)], 0, OPT)
    assert best == 0 and "not robustly stable" in why


def test_a_larger_worst_case_stops_and_the_earlier_controller_is_returned():
    recs = [_rec(0, 7.0, 7.3), _rec(1, 6.5, 6.9), _rec(2, 6.4, 7.0)]
    assert _decide(recs[:2], 0, OPT) == (1, None)
    best, why = _decide(recs, 1, OPT)
    assert best == 1 and "monotone safeguard keeps K^1" in why


def test_small_changes_stop_as_converged():
    recs = [_rec(0, 7.0, 7.3), _rec(1, 6.99, 7.29)]
    best, why = _decide(recs, 0, OPT)
    assert best == 1 and why.startswith("converged at step 1")
    # J on the model still moving by 2 %: not converged
    assert _decide([_rec(0, 7.0, 7.3), _rec(1, 6.86, 7.29)], 0, OPT) == (1, None)


@pytest.mark.parametrize(("kw", "match"), [
    ({"max_steps": 0}, "max_steps"), ({"max_steps": True}, "max_steps"),
    ({"rel_tol": -0.1}, "rel_tol"), ({"controller": "K9_NP"}, "controller must be one of"),
])
def test_bad_options_are_one_line_errors(kw, match):
    with pytest.raises(DataError, match=match):
        IterateOptions(**kw)


def test_step_number_of_a_folder():
    assert step_number("out/step_3") == 3 and step_number("out/run") is None


def test_next_steps_excitation_keeps_the_measured_plant_input(tmp_path):
    """``excitation_gain_after`` on a made-up step folder: ``a_1 = |1 + Gy K1| / |1 + Gy K0|``
    (closed form, docs/iterate.md), chained with the folder's own gain; clipped at the bounds."""
    ts = 1e-3
    f = np.array([1.0, 5.0, 40.0, 200.0])
    gy = 1e-4 / (1j * 2 * np.pi * f) ** 2 * 1e4  # a double integrator, in m/A
    K0 = control.ss(control.tf([2.0, -1.9], [1.0, -0.5], ts))
    K1 = control.ss(control.tf([30.0, -29.0], [1.0, -0.9], ts))
    export_controllers({"K_exp_identified": K0}, tmp_path / "controllers")
    prev = {"freqs_hz": [1.0, 200.0], "gain": [2.0, 2.0]}
    (tmp_path / "results.json").write_text(json.dumps({
        "frf": {"freqs_hz": f.tolist(), "Gy": {"real": gy.real.tolist(), "imag": gy.imag.tolist()}},
        "kexp": {"excitation_gain": prev}}))
    z = np.exp(2j * np.pi * f * ts)
    k0, k1 = (np.array([complex(np.squeeze(K(zz))) for zz in z]) for K in (K0, K1))
    want = np.clip(2.0 * np.abs(1 + gy * k1) / np.abs(1 + gy * k0), GAIN_MIN, GAIN_MAX)
    got = excitation_gain_after(tmp_path, K1)
    np.testing.assert_allclose(got.gain, want, rtol=1e-9)  # the JSON stores the matrices exactly
    assert np.array_equal(got.freqs_hz, f)
    (tmp_path / "results.json").write_text("{}")
    with pytest.raises(DataError, match="no measured FRF"):
        excitation_gain_after(tmp_path, K1)
