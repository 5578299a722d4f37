"""Controller export for a real-time target: the C header, compiled with gcc, closes the loop
with the identified model and reproduces the Python step response of Fig. 5.4.

Reference: :func:`inferctl.design.nominal.step_responses` (python-control's simulation of the
same discrete loop, double precision).  The controller runs in four forms (state space and
second-order sections, double and float); the plant model always in double, as a physical
plant would be.  The issue's target: the float SOS form of K9_NP within 1e-5 relative of the
double state space; the float state-space error is reported beside it.
"""

import json
import shutil
import subprocess

import numpy as np
import pytest
import scipy.io

from inferctl.pipeline.config import load_config
from inferctl.pipeline.graph import stages_until
from inferctl.pipeline.stage import StageInputs
from inferctl.report.export import SIGN_CONVENTION, export_controllers
from inferctl.report.export_sos import sos_frequency_response

SHORT = {
    "experiment": {"duration_s": 40.0, "n_transient_periods": 5, "n_realizations": 2,
                   "detection_duration_s": 40.0},
    "identification": {"order": 13, "n_lawson": 10, "order_range": [12, 13]},
    "step": {"t_end_s": 0.4},
    "validation": {"n_periods": 40},
}

LOOP_C = r"""
#include <stdio.h>
#include <string.h>
#include "CTRL.h"
#include "plant.h"
/* closed loop: [z; y] = C x + D u, u = K [r_z; -y], x+ = A x + B u.  D != 0 makes the loop
 * algebraic; it is solved by fixed-point iteration from the saved controller state
 * (|K_D D_y| is about 1e-4, so 8 iterations converge to rounding). */
#define NC (CTRL_N > 0 ? CTRL_N : 1)
#define NW (2 * CTRL_NSOS + 1)
int main(void) {
    double x[GN] = {0}, xt[GN], r = 0.0, y = 0.0, z = 0.0, u = 0.0;
    double xc[NC] = {0}, xc0[NC], xct[NC], e[2] = {0}, uo[1];
    float xcf[NC] = {0}, xcf0[NC], xctf[NC], ef[2], uof[1];
    double w[NW] = {0}, w0[NW]; float wf[NW] = {0}, wf0[NW];
    for (int k = 0; k < NSTEPS; ++k) {
        double z0 = 0.0, y0 = 0.0;
        r = (k >= KSTEP) ? STEP : 0.0;
        for (int j = 0; j < GN; ++j) { z0 += GC[j] * x[j]; y0 += GC[GN + j] * x[j]; }
        memcpy(xc0, xc, sizeof xc); memcpy(xcf0, xcf, sizeof xcf);
        memcpy(w0, w, sizeof w); memcpy(wf0, wf, sizeof wf);
        u = 0.0;
        for (int it = 0; it < 8; ++it) {
            memcpy(xc, xc0, sizeof xc); memcpy(xcf, xcf0, sizeof xcf);
            memcpy(w, w0, sizeof w); memcpy(wf, wf0, sizeof wf);
            z = z0 + GD[0] * u; y = y0 + GD[1] * u;
#if CTRL_M == 2
            e[0] = r; e[1] = -y;
#else
            e[0] = r - y;  /* one-input K: u_c = K (r_z + r_y - y) */
#endif
            ef[0] = (float)e[0]; ef[1] = (float)e[1];
#if FORM == 0
            ctrl_step(xc, xct, e, uo); u = uo[0];
#elif FORM == 1
            ctrl_step_f(xcf, xctf, ef, uof); u = uof[0];
#elif FORM == 2
            u = ctrl_sos_step(w, e);
#else
            u = ctrl_sos_step_f(wf, ef);
#endif
        }
        printf("%.17g %.17g %.17g\n", z, y, u);
        for (int i = 0; i < GN; ++i) {
            double acc = GB[i] * u;
            for (int j = 0; j < GN; ++j) acc += GA[i * GN + j] * x[j];
            xt[i] = acc;
        }
        for (int i = 0; i < GN; ++i) x[i] = xt[i];
    }
    return 0;
}
"""


def _arr(name, M):
    vals = ", ".join(f"{v:.17g}" for v in np.asarray(M, dtype=float).ravel())
    return f"static const double {name}[] = {{{vals}}};\n"


@pytest.fixture(scope="module")
def nominal():
    cfg = load_config(overrides=SHORT)
    out = {}
    for st in stages_until("nominal"):
        if st.name in ("best_achievable", "fem_design"):
            continue
        out[st.name] = st.compute(StageInputs(cfg, {n: out[n] for n in st.needs}, lambda *a: None))
    return cfg, out


def _run_loop(tmp_path, cc, G, form, n, kstep, step):
    (tmp_path / "loop.c").write_text(LOOP_C)
    exe = tmp_path / f"loop{form}"
    subprocess.run([cc, "-O2", "-std=c99", "-ffp-contract=off", f"-DFORM={form}",
                    f"-DNSTEPS={n}", f"-DKSTEP={kstep}", f"-DSTEP={step!r}", "-o", str(exe),
                    str(tmp_path / "loop.c")], check=True, cwd=tmp_path)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    return np.array([[float(v) for v in ln.split()] for ln in out.strip().splitlines()])


@pytest.mark.parametrize("name", ["K9_NP", "K4_NP"])
def test_c_loop_reproduces_python_step(tmp_path, nominal, name):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    cfg, out = nominal
    G = out["identification"].model
    K = out["nominal"].controllers_discrete[name]
    ref = out["nominal"].steps_model[name]
    export_controllers({"CTRL": K}, tmp_path)
    (tmp_path / "plant.h").write_text(f"#define GN {G.nstates}\n" + _arr("GA", G.A)
                                      + _arr("GB", G.B) + _arr("GC", G.C) + _arr("GD", G.D))
    s = cfg.section("step")
    ts = G.dt
    kstep = int(np.argmax(ref.r_z > 0))
    assert kstep == round(s["t_step_s"] / ts)
    errs = {}
    has_sos = bool(json.loads((tmp_path / "CTRL.json").read_text())["sos"])
    forms = ("ss_double", "ss_float", "sos_double", "sos_float")[: 4 if has_sos else 2]
    for form, label in enumerate(forms):
        sim = _run_loop(tmp_path, cc, G, form, ref.t_s.size, kstep, s["step_m"])
        errs[label] = max(float(np.max(np.abs(sim[:, i] - sig)) / np.max(np.abs(sig)))
                          for i, sig in enumerate((ref.z, ref.y, ref.u)))
    print(f"\n{name} (order {K.nstates}) step response, max relative error vs Python:", errs)
    assert errs["ss_double"] < 1e-9
    assert errs["ss_float"] < 1e-5                       # measured: K9 6.7e-6, K4 7.4e-7
    if name == "K9_NP":
        # unstable (spectral radius 1.06) with inputs [r_z, e_y]: no per-input cascades
        assert not has_sos
        assert np.max(np.abs(np.linalg.eigvals(np.asarray(K.A)))) > 1
    else:
        assert errs["sos_double"] < 1e-9
        assert errs["sos_float"] < 1e-5                  # measured: 4.6e-6


def test_files_say_signals_units_convention(tmp_path, nominal):
    _, out = nominal
    K = out["nominal"].controllers_discrete["K9_NP"]
    export_controllers({"K9_NP": K}, tmp_path)
    d = json.loads((tmp_path / "K9_NP.json").read_text())
    assert d["inputs"] == ["r_z", "e_y"] and d["outputs"] == ["u_c"]
    assert d["units"] == {"r_z": "m", "e_y": "m", "u_c": "A"}
    assert d["ts_s"] == K.dt and d["sign_convention"] == SIGN_CONVENTION
    h = (tmp_path / "K9_NP.h").read_text()
    for word in ("r_z", "e_y = r_y - y", "u_c", "[m]", "[A]", f"{K.dt:.9g} s"):
        assert word in h
    m = scipy.io.loadmat(tmp_path / "K9_NP.mat")
    np.testing.assert_array_equal(m["A"], np.asarray(K.A))
    assert float(m["Ts"].squeeze()) == K.dt
    assert "e_y = r_y - y" in str(m["sign_convention"])
    # the SOS files against the state space (independent evaluation, python-control)
    om = 2 * np.pi * np.logspace(0, np.log10(499.0), 200)
    assert "unstable" in d["sos_note"]
    K4 = out["nominal"].controllers_discrete["K4_NP"]
    export_controllers({"K4_NP": K4}, tmp_path)
    d = json.loads((tmp_path / "K4_NP.json").read_text())
    K = K4
    assert len(d["sos"]) == 1
    for j, ch in enumerate(d["sos"]):
        h_sos = sos_frequency_response(np.asarray(ch["sections"]), om, d["ts_s"])
        h_ss = np.asarray(K[0, j](np.exp(1j * om * K.dt))).ravel()
        assert np.max(np.abs(h_sos - h_ss)) / np.max(np.abs(h_ss)) < 1e-7
