"""Same inputs, same answers under another OpenBLAS kernel and thread count (issue 16).

OpenBLAS lets one x86 machine emulate the rounding of others (``OPENBLAS_CORETYPE``). The probe
(``tests/helpers/kernel_probe.py``) computes, on fixed inputs, the nine-block synthesis under
both criteria (a gamma bisection: a sequence of feasibility verdicts) and mu bounds on a fixed
matrix stack, once per kernel in a fresh process.  References and tolerances:
- the bisection's verdicts at the levels it tested must be identical (a flip changes the bracket);
- gamma agrees to the bisection's own tolerance ``gamma_rel_tol = 1e-4`` (the returned level is
  the upper bracket, which two runs can place anywhere inside one final bracket);
- the mu upper bound agrees to twice the analytic-centre solver's stop rule ``rtol = 1e-6``
  (each run stops within ``rtol`` of the same optimum); the lower bound (power iteration, a
  local maximum) never exceeds either run's upper bound.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

PROBE = Path(__file__).resolve().parent / "helpers" / "kernel_probe.py"
SRC = str(Path(__file__).resolve().parents[1] / "src")


def _probe(coretype: str | None, threads: str) -> dict:
    env = {**os.environ, "PYTHONPATH": SRC, "OMP_NUM_THREADS": threads, "OPENBLAS_NUM_THREADS": threads}
    env.pop("OPENBLAS_CORETYPE", None)
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    res = subprocess.run([sys.executable, str(PROBE)], capture_output=True, text=True, env=env,
                         timeout=240, check=False)
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads(res.stdout)


@pytest.fixture(scope="module")
def runs():
    return {"default": _probe(None, "1"), "Sandybridge": _probe("Sandybridge", "1"),
            "Haswell-2threads": _probe("Haswell", "2")}


@pytest.mark.parametrize("other", ["Sandybridge", "Haswell-2threads"])
def test_same_decisions_and_figures_across_kernels(runs, other):
    a, b = runs["default"], runs[other]
    for crit in ("thesis", "tracking"):
        assert a[f"verdicts_{crit}"] == b[f"verdicts_{crit}"], crit
        np.testing.assert_allclose(a[f"gamma_{crit}"], b[f"gamma_{crit}"], rtol=1e-4)
    np.testing.assert_allclose(a["mu_upper"], b["mu_upper"], rtol=2e-6)
    assert np.all(np.asarray(a["mu_lower"]) <= np.minimum(a["mu_upper"], b["mu_upper"]) * (1 + 2e-6))
    assert np.all(np.asarray(b["mu_lower"]) <= np.minimum(a["mu_upper"], b["mu_upper"]) * (1 + 2e-6))
