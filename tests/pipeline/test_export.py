"""Controller export: the C header, compiled with the system C compiler, reproduces
python-control's ``forced_response`` of the same discrete controller (independent oracle)."""

import json
import shutil
import subprocess

import control
import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.report.export import controller_dict, export_controllers

MAIN_C = r"""
#include <stdio.h>
#include "KTEST.h"
int main(void) {
    double x[KTEST_N > 0 ? KTEST_N : 1] = {0}, xt[KTEST_N > 0 ? KTEST_N : 1], e[2], u[1];
    for (int k = 0; k < 50; ++k) {
        e[0] = (k % 7) - 3.0; e[1] = 0.5 * ((k * 3) % 5) - 1.0;
        ktest_step(x, xt, e, u);
        printf("%.17g\n", u[0]);
    }
    return 0;
}
"""


def test_c_header_matches_forced_response(tmp_path):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    K = control.drss(5, 1, 2, strictly_proper=False)
    K = control.ss(K.A, K.B, K.C, K.D, 1e-3, inputs=["r_z", "e_y"], outputs=["u_c"])
    export_controllers({"KTEST": K}, tmp_path)
    (tmp_path / "main.c").write_text(MAIN_C)
    exe = tmp_path / "main"
    subprocess.run([cc, "-O2", "-std=c99", "-o", str(exe), str(tmp_path / "main.c")],
                   check=True, cwd=tmp_path)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    u_c = np.array([float(v) for v in out.split()])
    k = np.arange(50)
    e = np.vstack([(k % 7) - 3.0, 0.5 * ((k * 3) % 5) - 1.0])
    u_py = control.forced_response(K, T=k * 1e-3, U=e).outputs
    np.testing.assert_allclose(u_c, np.ravel(u_py), rtol=1e-12, atol=1e-12)
    d = json.loads((tmp_path / "KTEST.json").read_text())
    assert d["inputs"] == ["r_z", "e_y"]
    assert d["ts_s"] == 1e-3
    np.testing.assert_allclose(np.array(d["A"]), np.asarray(K.A), rtol=0, atol=0)


def test_continuous_controller_is_refused():
    with pytest.raises(DataError, match="continuous-time"):
        controller_dict(control.ss(-1.0, 1.0, 1.0, 0.0), "K")
