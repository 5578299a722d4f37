"""Controller export: the C header, compiled with the system C compiler, reproduces
python-control's ``forced_response`` of the same discrete controller (independent oracle), in
the state-space and in the parallel-section form (double precision)."""

import json
import shutil
import subprocess

import control
import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.report.export import controller_dict, export_controllers
from inferctl.report.export_sections import SectionOptions, controller_sections

MAIN_C = r"""
#include <stdio.h>
#include "KTEST.h"
int main(void) {
    double x[KTEST_N > 0 ? KTEST_N : 1] = {0}, xt[KTEST_N > 0 ? KTEST_N : 1], e[2], u[1];
    double w[KTEST_NSEC_STATES > 0 ? KTEST_NSEC_STATES : 1] = {0};
    for (int k = 0; k < 50; ++k) {
        e[0] = (k % 7) - 3.0; e[1] = 0.5 * ((k * 3) % 5) - 1.0;
        ktest_step(x, xt, e, u);
        printf("%.17g %.17g\n", u[0], ktest_sec_step(w, e));
    }
    return 0;
}
"""


def test_c_header_matches_forced_response(tmp_path):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    np.random.seed(7)  # noqa: NPY002 - control.drss draws from numpy's global generator
    K = control.drss(5, 1, 2, strictly_proper=False)
    K = control.ss(K.A, K.B, K.C, K.D, 1e-3, inputs=["r_z", "e_y"], outputs=["u_c"])
    export_controllers({"KTEST": K}, tmp_path)
    (tmp_path / "main.c").write_text(MAIN_C)
    exe = tmp_path / "main"
    subprocess.run([cc, "-O2", "-std=c99", "-o", str(exe), str(tmp_path / "main.c")],
                   check=True, cwd=tmp_path)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    u_c = np.array([[float(v) for v in ln.split()] for ln in out.strip().splitlines()])
    k = np.arange(50)
    e = np.vstack([(k % 7) - 3.0, 0.5 * ((k * 3) % 5) - 1.0])
    u_py = control.forced_response(K, T=k * 1e-3, U=e).outputs
    np.testing.assert_allclose(u_c[:, 0], np.ravel(u_py), rtol=1e-12, atol=1e-12)
    scale = float(np.max(np.abs(u_py)))
    np.testing.assert_allclose(u_c[:, 1], np.ravel(u_py), rtol=0, atol=1e-10 * scale)
    d = json.loads((tmp_path / "KTEST.json").read_text())
    assert d["inputs"] == ["r_z", "e_y"]
    assert d["ts_s"] == 1e-3
    np.testing.assert_allclose(np.array(d["A"]), np.asarray(K.A), rtol=0, atol=0)


def test_sections_that_fail_the_check_are_refused():
    rng = np.random.default_rng(5)  # a dense realization: the sections carry rounding errors
    A = np.diag([0.9, 0.5, -0.3, 0.2]) + 0.05 * rng.standard_normal((4, 4))
    Kd = control.ss(A, rng.standard_normal((4, 1)), rng.standard_normal((1, 4)), 0.0, 1e-3)
    with pytest.raises(DataError, match="differ from the state space"):
        controller_sections(Kd, ("e_y",), options=SectionOptions(max_rel_error=0.0))
    assert controller_sections(Kd, ("e_y",)).max_rel_error < 1e-13
    K = control.ss(np.diag([0.5, -0.2]), np.ones((2, 1)), np.ones((1, 2)), 0.0, 1e-3)
    cs = controller_sections(K, ("e_y",))     # closed form: two real sections 0.5, -0.2
    assert sorted(float(s.A[0, 0]) for s in cs.sections) == [-0.2, 0.5]
    assert not any(s.increment for s in cs.sections)   # both real parts below 0.5
    cs = controller_sections(control.ss(0.9, 1.0, 1.0, 0.0, 1e-3), ("e_y",))
    assert cs.sections[0].increment and cs.sections[0].F[0, 0] == pytest.approx(-0.1, abs=1e-15)
    assert cs.max_rel_error < 1e-14


def test_continuous_controller_is_refused():
    with pytest.raises(DataError, match="continuous-time"):
        controller_dict(control.ss(-1.0, 1.0, 1.0, 0.0), "K")
