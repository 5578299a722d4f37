"""Controller export for a real-time target: every controller of a default run, compiled with
gcc, closes the loop with its design model in C and reproduces the Python step response.

Reference: :func:`inferctl.design.nominal.step_responses` (python-control's ``forced_response``
of the same discrete loop, double precision, state-space form of the controller).  The
controller runs in C in four forms: the state space and the parallel modal sections
(:mod:`inferctl.report.export_sections`), each in double and float; the plant model always in
double, as a physical plant would be.  Error: the largest of ``max|sim - ref| / max|ref|``
over ``z``, ``y`` and ``u``, on the step of Fig. 5.4 (0.05 mm at 0.1 s, 1 s at 1 kHz).

Controllers: ``data/default_run_controllers.npz``, the discrete controllers of a default
``inferctl run`` (commit 8c9e29d, default configuration): the identified-model designs
(``K_exp, K4_NP, K9_NP, K9_NP_dc``), the robust designs (``K4_RP, K9_RP, K9_RP_dc`` and the
reduced ``*_red``) and ``K9_best_twin``, each in closed loop with the identified 13th-order
model; the FEM designs (``*_fem``) in closed loop with the FEM model sampled by zero-order hold
(as in ``step_responses``).  The FEM ``K9`` designs do not stabilize that sampled loop (the
FEM designs fail on the real system, Sec. 4.5.2): they are checked open loop instead, every
input stepped, 0.3 s, against python-control's ``forced_response`` of the state space.
``python tests/report/test_export_target.py RUN_DIR`` rebuilds the file from a run's stage
cache.

Measured (gcc 12 -O2 -ffp-contract=off, x86-64; max relative error vs the Python double
state space; "loop": closed loop, "open": open loop)::

    controller     order  test  ss double  ss float  sections double  sections float
    K_exp              3  loop  2.1e-15    1.1e-07   2.4e-15          5.9e-07
    K4_NP             19  loop  6.9e-15    1.0e-06   1.1e-12          2.5e-07
    K9_NP             25  loop  2.5e-14    5.9e-06   8.7e-12          1.5e-06
    K9_NP_dc          25  loop  1.3e-14    6.7e-06   3.8e-12          1.6e-06
    K4_NP_fem         14  loop  4.1e-15    8.0e-07   1.3e-14          3.4e-07
    K9_NP_fem         20  open  1.2e-14    6.3e-06   2.3e-13          5.3e-07
    K9_NP_dc_fem      20  open  3.7e-15    9.1e-06   2.2e-13          8.6e-07
    K4_RP             66  loop  8.0e-15    1.4e-06   4.4e-13          1.7e-07
    K9_RP             88  loop  6.3e-14    3.5e-05   3.4e-12          1.8e-06
    K9_RP_dc          88  loop  6.2e-14    3.0e-05   6.4e-12          1.9e-06
    K4_RP_red         19  loop  4.8e-15    4.4e-07   1.3e-14          1.9e-07
    K9_RP_red         21  loop  9.7e-15    3.7e-06   5.1e-14          1.9e-06
    K9_best_twin      53  loop  2.0e-14    1.1e-05   3.9e-12          2.3e-06

The floor: rounding the inputs ``e`` alone to float (everything else double) gives about 5e-7
on ``K9_NP``'s ``u``.  The test prints this table with ``-s``.
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.io

from inferctl.design.nominal import step_responses
from inferctl.report.export import SIGN_CONVENTION, export_controllers
from inferctl.report.export_sections import ModalSection, sections_frequency_response

DATA = Path(__file__).parent / "data" / "default_run_controllers.npz"
STEP = {"step_m": 5e-5, "t_step_s": 0.1, "t_end_s": 1.0}
TS = 1e-3
OPEN_T_END_S = 0.3  # open-loop horizon of the controllers whose loop is unstable

LOOP_C = r"""
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "CTRL.h"
#include "plant.h"
/* closed loop: [z; y] = C x + D u, u = K [r_z; -y], x+ = A x + B u.  D != 0 makes the loop
 * algebraic; it is solved by fixed-point iteration from the saved controller state
 * (|K_D D_y| is about 1e-4, so 8 iterations converge to rounding).  argv[1]: the form. */
#define NC (CTRL_N > 0 ? CTRL_N : 1)
#define NS (CTRL_NSEC_STATES > 0 ? CTRL_NSEC_STATES : 1)
int main(int argc, char **argv) {
    const int form = argc > 1 ? atoi(argv[1]) : 0;
    double x[GN] = {0}, xt[GN], r = 0.0, y = 0.0, z = 0.0, u = 0.0;
    double xc[NC] = {0}, xc0[NC], xct[NC], e[2] = {0}, uo[1];
    float xcf[NC] = {0}, xcf0[NC], xctf[NC], ef[2], uof[1];
    double w[NS] = {0}, w0[NS]; float wf[NS] = {0}, wf0[NS];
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
#if OPEN
            e[0] = r; e[1] = r;  /* open loop: the controller alone, every input stepped */
#elif CTRL_M == 2
            e[0] = r; e[1] = -y;
#else
            e[0] = r - y;  /* one-input K: u_c = K (r_z + r_y - y) */
#endif
            ef[0] = (float)e[0]; ef[1] = (float)e[1];
            if (form == 0) { ctrl_step(xc, xct, e, uo); u = uo[0]; }
            else if (form == 1) { ctrl_step_f(xcf, xctf, ef, uof); u = uof[0]; }
            else if (form == 2) u = ctrl_sec_step(w, e);
            else u = ctrl_sec_step_f(wf, ef);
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
FORMS = ("ss_double", "ss_float", "sec_double", "sec_float")


def _load():
    d = np.load(DATA)
    names = [str(n) for n in d["names"]]
    plants = {p: control.ss(*(d[f"{p}__{m}"] for m in "ABCD"), TS) for p in ("G_id", "G_fem")}
    ctrls = {n: control.ss(*(d[f"{n}__{m}"] for m in "ABCD"), TS) for n in names}
    plant_of = {n: ("G_fem" if n.endswith("_fem") else "G_id") for n in names}
    return ctrls, plants, plant_of


CTRLS, PLANTS, PLANT_OF = _load() if DATA.exists() else ({}, {}, {})


def _arr(name, M):
    vals = ", ".join(f"{v:.17g}" for v in np.asarray(M, dtype=float).ravel())
    return f"static const double {name}[] = {{{vals}}};\n"


def _loop_is_stable(K, G):
    """Spectral radius < 1 of the loop ``u = K [r_z; -y]`` (or ``K (r - y)``) around ``G``."""
    Ky = K[0, K.ninputs - 1]
    return bool(np.max(np.abs(control.poles(control.feedback(Ky, G[1, 0], sign=-1)))) < 1)


def _open_loop_reference(K, n_steps, kstep):
    """Python double-precision state-space response of ``K`` alone to a step on every input."""
    t = np.arange(n_steps) * TS
    r = np.where(np.arange(n_steps) >= kstep, STEP["step_m"], 0.0)
    u = control.forced_response(K, T=t, U=np.tile(r, (K.ninputs, 1))).outputs
    return np.ravel(u)


def _loop_errors(tmp_path, cc, name):
    K, G = CTRLS[name], PLANTS[PLANT_OF[name]]
    closed = _loop_is_stable(K, G)
    ref = step_responses(G, {name: K}, ts_s=TS, **STEP)[name]
    n_steps = ref.t_s.size if closed else round(OPEN_T_END_S / TS) + 1
    export_controllers({"CTRL": K}, tmp_path)
    (tmp_path / "plant.h").write_text(f"#define GN {G.nstates}\n" + _arr("GA", G.A)
                                      + _arr("GB", G.B) + _arr("GC", G.C) + _arr("GD", G.D))
    (tmp_path / "loop.c").write_text(LOOP_C)
    kstep = int(np.argmax(ref.r_z > 0))
    assert kstep == round(STEP["t_step_s"] / TS)
    exe = tmp_path / "loop"
    subprocess.run([cc, "-O2", "-std=c99", "-ffp-contract=off", f"-DNSTEPS={n_steps}",
                    f"-DKSTEP={kstep}", f"-DSTEP={STEP['step_m']!r}", f"-DOPEN={int(not closed)}",
                    "-o", str(exe), str(tmp_path / "loop.c")], check=True, cwd=tmp_path)
    signals = (ref.z, ref.y, ref.u) if closed else (_open_loop_reference(K, n_steps, kstep),)
    errs = {}
    for form, label in enumerate(FORMS):
        out = subprocess.run([str(exe), str(form)], check=True, capture_output=True, text=True).stdout
        sim = np.array([[float(v) for v in ln.split()] for ln in out.strip().splitlines()])
        sim = sim if closed else sim[:, 2:]
        errs[label] = max(float(np.max(np.abs(sim[:, i] - sig)) / np.max(np.abs(sig)))
                          for i, sig in enumerate(signals))
    return closed, errs


@pytest.fixture(scope="module")
def cc():
    exe = shutil.which("gcc") or shutil.which("cc")
    if exe is None:
        pytest.skip("no C compiler")
    return exe


@pytest.fixture(scope="module")
def table():
    rows = {}
    yield rows
    if rows:
        print("\n| controller | order | test | ss double | ss float | sections double | "
              "sections float |")
        print("|---|---|---|---|---|---|---|")
        for n, (order, closed, e) in rows.items():
            print(f"| {n} | {order} | {'loop' if closed else 'open'} | "
                  + " | ".join(f"{e[f]:.1e}" for f in FORMS) + " |")


@pytest.mark.parametrize("name", list(CTRLS))
def test_c_loop_reproduces_python_step(tmp_path, cc, table, name):
    closed, errs = _loop_errors(tmp_path, cc, name)
    order = CTRLS[name].nstates
    table[name] = (order, closed, errs)
    # the FEM K9 designs do not stabilize the sampled FEM model (Sec. 4.5.2: FEM designs fail)
    assert closed == (name not in ("K9_NP_fem", "K9_NP_dc_fem"))
    assert errs["ss_double"] < 1e-9
    assert errs["sec_double"] < 1e-9
    assert errs["sec_float"] <= 1e-5          # issue 10: K9_NP within 1e-5 (measured 1.5e-6)
    if order >= 13:                           # issue 10: the section form is the better one
        assert errs["sec_float"] < errs["ss_float"]


def test_k9_np_is_unstable_two_input_and_exported_once_per_mode(tmp_path):
    K = CTRLS["K9_NP"]
    assert np.max(np.abs(np.linalg.eigvals(np.asarray(K.A)))) > 1.05  # spectral radius 1.06
    export_controllers({"K9_NP": K}, tmp_path)
    sec = json.loads((tmp_path / "K9_NP.json").read_text())["sections"]
    assert sec["n_states"] == K.nstates     # parallel: each mode once, for both inputs
    poles = np.sort_complex(np.array([complex(*p) for b in sec["blocks"] for p in b["poles_z"]]))
    np.testing.assert_allclose(poles, np.sort_complex(np.linalg.eigvals(np.asarray(K.A))),
                               atol=2e-5)  # a triple pole pair (eigenvalue condition 3e12): eps^(1/3)


def test_files_say_signals_units_convention(tmp_path):
    K = CTRLS["K9_NP"]
    export_controllers({"K9_NP": K}, tmp_path)
    d = json.loads((tmp_path / "K9_NP.json").read_text())
    assert d["inputs"] == ["r_z", "e_y"] and d["outputs"] == ["u_c"]
    assert d["units"] == {"r_z": "m", "e_y": "m", "u_c": "A"}
    assert d["ts_s"] == K.dt and d["sign_convention"] == SIGN_CONVENTION
    assert "x_i[k+1] = x_i[k] + (F_i x_i[k] + B_i e[k]) with F_i = A_i - I" in \
        d["sections"]["equations"]
    # frequency response with float coefficients, both forms against the double state space
    # (measured: sections 1.5e-5, state space 9.7e-4)
    assert d["sections"]["max_rel_error_vs_ss_float_coefficients"] * 10 < \
        d["sections"]["state_space_max_rel_error_float_coefficients"]
    forms = {b["form"] for b in d["sections"]["blocks"]}
    assert forms == {"increment", "shift"}  # K9_NP has poles near z = 1 and fast ones
    h = (tmp_path / "K9_NP.h").read_text()
    for word in ("r_z", "e_y = r_y - y", "u_c", "[m]", "[A]", f"{K.dt:.9g} s", "x_i[k+1]",
                 "k9_np_sec_step_f"):
        assert word in h
    m = scipy.io.loadmat(tmp_path / "K9_NP.mat", squeeze_me=True, struct_as_record=False)
    np.testing.assert_array_equal(m["A"], np.asarray(K.A))
    assert float(m["Ts"]) == K.dt
    assert "e_y = r_y - y" in str(m["sign_convention"])
    # the sections in the .mat and the .json against the state space (independent
    # evaluation: python-control's frequency response of the original realization)
    om = 2 * np.pi * np.logspace(0, np.log10(499.0), 200)
    s = m["sections"]
    Km = control.ss(s.A_modal, s.B, np.atleast_2d(s.C), np.atleast_2d(s.D), K.dt)
    h_ss = np.asarray(K(np.exp(1j * om * K.dt)))[0]          # (n_in, n_freq)
    h_mat = np.asarray(Km(np.exp(1j * om * K.dt)))[0]
    assert np.max(np.abs(h_mat - h_ss)) / np.max(np.abs(h_ss)) < 1e-9
    secs = tuple(ModalSection(b["kind"], b["form"] == "increment", np.array(b["F"]),
                              np.array(b["B"]), np.array(b["C"]), np.zeros(0))
                 for b in d["sections"]["blocks"])
    h_json = sections_frequency_response(secs, np.array(d["sections"]["D"]), om, d["ts_s"])
    assert np.max(np.abs(h_json[:, 0, :].T - h_ss)) / np.max(np.abs(h_ss)) < 1e-9


def _build_fixture(run_dir: str) -> None:  # pragma: no cover - maintenance script
    """Write DATA from a default run's stage cache (``inferctl run --out RUN_DIR``)."""
    import pickle  # noqa: PLC0415

    from inferctl.pipeline.config import load_config  # noqa: PLC0415
    from inferctl.pipeline.stage import StageInputs  # noqa: PLC0415
    from inferctl.pipeline.stage_plant import compute_plant  # noqa: PLC0415

    def stage(name):
        (path,) = Path(run_dir, "cache").glob(f"{name}-*.pkl")
        return pickle.loads(path.read_bytes())  # our own cache

    fem = compute_plant(StageInputs(load_config(), {}, lambda *a: None)).fem.sys
    out = {}
    for p, G in (("G_id", stage("identification").model), ("G_fem", control.c2d(fem, TS, "zoh"))):
        out.update({f"{p}__{m}": np.asarray(getattr(G, m), dtype=float) for m in "ABCD"})
    ctrls = dict(stage("nominal").controllers_discrete)
    ctrls.update({f"{k}_fem": K for k, K in stage("fem_design").controllers_discrete.items()
                  if k != "K_exp"})
    ctrls.update({k: K for k, K in stage("robust").controllers_discrete.items() if "_RP" in k})
    ctrls["K9_best_twin"] = stage("best_achievable").K9
    for k, K in ctrls.items():
        out.update({f"{k}__{m}": np.asarray(getattr(K, m), dtype=float) for m in "ABCD"})
    DATA.parent.mkdir(exist_ok=True)
    np.savez_compressed(DATA, names=np.array(list(ctrls)), **out)


if __name__ == "__main__":  # pragma: no cover
    _build_fixture(sys.argv[1])
