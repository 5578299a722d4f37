"""Export discrete-time controllers for real-time targets: JSON, a C header and a MATLAB ``.mat``.

Every file carries what a target engineer needs without asking (thesis Fig. 3.9 conventions):
the sampling time, the signal names ``r_z`` (reference of the performance output z), ``e_y =
r_y - y`` (tracking error of the measured output) and ``u_c`` (controller output), their units
(m, A), the sign convention ``u = u_c + r_u`` (the excitation ``r_u`` is added at the plant
input), and two forms of the controller: the state space ``x[k+1] = A x + B e``, ``u_c = C x +
D e``, and parallel modal sections (increment form near ``z = 1``, shift form elsewhere), every
mode once, ``D`` added once (:mod:`inferctl.report.export_sections`, the form for single
precision: it beats the state space there on every controller of order 13 and up of a default
run, see ``tests/report/test_export_target.py``).
Files are written atomically.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import control
import numpy as np
import scipy.io

from inferctl._io import atomic_write_bytes, atomic_write_json, atomic_write_text
from inferctl._version import __version__
from inferctl.errors import DataError
from inferctl.lti.timebase import Discrete, timebase_of
from inferctl.report.export_c import c_header_text
from inferctl.report.export_sections import ControllerSections, controller_sections
from inferctl.report.export_status import controller_status, status_readme

__all__ = ["SECTION_EQUATIONS", "SIGN_CONVENTION", "UNITS", "c_header", "controller_dict",
           "export_controllers", "input_names", "mat_dict", "sections_dict"]

#: Units of the controller's signals.
UNITS: dict[str, str] = {"r_z": "m", "e_y": "m", "u_c": "A"}

#: How the controller sits in the loop.
SIGN_CONVENTION = ("e_y = r_y - y (reference minus measurement); u = u_c + r_u is the plant "
                   "input (r_u: excitation, zero in operation); a two-input controller is "
                   "u_c = K1 r_z + K2 e_y; a one-input controller is u_c = K e_y with e_y = "
                   "r_y - y (for a reference of z, set r_y = r_z)")


def input_names(K: control.StateSpace) -> tuple[str, ...]:
    """Thesis names of a controller's inputs: ``(r_z, e_y)`` for two, ``(e_y,)`` for one.

    Parameters
    ----------
    K : control.StateSpace
        The controller (one output).

    Returns
    -------
    tuple of str
        The input names.

    Raises
    ------
    DataError
        For other than one output and one or two inputs.
    """
    if K.noutputs != 1 or K.ninputs not in (1, 2):
        raise DataError(f"a controller for export has one output and one or two inputs, got "
                        f"{K.noutputs} output(s) and {K.ninputs} input(s)")
    return ("r_z", "e_y") if K.ninputs == 2 else ("e_y",)


SECTION_EQUATIONS = ("u_c[k] = D e[k] + sum_i C_i x_i[k];  increment sections: x_i[k+1] = x_i[k] "
                     "+ (F_i x_i[k] + B_i e[k]) with F_i = A_i - I;  shift sections: x_i[k+1] = "
                     "F_i x_i[k] + B_i e[k] with F_i = A_i;  A_i = [sigma] (real pole sigma), "
                     "[[sigma, omega], [-omega, sigma]] (pole pair sigma +- j omega, normal form) "
                     "or a decoupled block of close poles (cluster);  all x_i = 0 at start; "
                     "compute u_c before updating x")


def sections_dict(cs: ControllerSections) -> dict[str, Any]:
    """JSON-ready description of the parallel sections (:mod:`inferctl.report.export_sections`).

    Parameters
    ----------
    cs : ControllerSections
        The sections of a controller.

    Returns
    -------
    dict
        ``structure, equations, n_states, D, blocks`` (per section: ``kind, form``
        (``"increment"`` or ``"shift"``), ``size, F, B, C, poles_z`` as ``[re, im]`` pairs,
        ``freq_hz``), ``transform_cond``, ``max_rel_error_vs_ss``,
        ``max_rel_error_vs_ss_float_coefficients`` and, beside it,
        ``state_space_max_rel_error_float_coefficients`` (the state space's own response with
        float coefficients): relative errors on a log grid up to Nyquist.
    """
    blocks = []
    for s in cs.sections:
        p = s.poles_z
        blocks.append({
            "kind": s.kind, "form": "increment" if s.increment else "shift",
            "size": int(s.F.shape[0]), "F": s.F.tolist(), "B": s.B.tolist(),
            "C": s.C.tolist(), "poles_z": [[float(v.real), float(v.imag)] for v in p],
            "freq_hz": [float(abs(np.angle(v))) / (2 * np.pi * cs.ts_s) for v in p]})
    return {
        "structure": "parallel modal sections, each mode once, in increment (delta-operator) "
                     "form near z = 1 and shift form elsewhere",
        "equations": SECTION_EQUATIONS,
        "n_states": cs.n_states,
        "D": cs.D.tolist(),
        "blocks": blocks,
        "transform_cond": cs.transform_cond,
        "max_rel_error_vs_ss": cs.max_rel_error,
        "max_rel_error_vs_ss_float_coefficients": cs.max_rel_error_float,
        "state_space_max_rel_error_float_coefficients": cs.ss_max_rel_error_float,
    }


def controller_dict(K: control.StateSpace, name: str) -> dict[str, Any]:
    """JSON-ready description of a discrete controller: signals, units, convention, both forms.

    Parameters
    ----------
    K : control.StateSpace
        Discrete controller, one output, inputs ``[r_z, e_y]`` or ``[e_y]``.
    name : str
        Its name.

    Returns
    -------
    dict
        ``name, version, ts_s, fs_hz, inputs, outputs, units, sign_convention, n_states, A, B,
        C, D, equations`` (the state space) and ``sections`` (:func:`sections_dict`).

    Raises
    ------
    DataError
        If ``K`` is continuous-time, not one-output with one or two inputs, or its sections
        fail the check against the state space.
    """
    tb = timebase_of(K)
    if not isinstance(tb, Discrete):
        raise DataError(f"controller {name!r} is continuous-time; discretize it before export")
    names = input_names(K)
    try:
        cs = controller_sections(K, names)
    except DataError as exc:
        raise DataError(f"controller {name!r}: {exc}") from exc
    return {
        "name": name,
        "version": __version__,
        "ts_s": tb.ts_s,
        "fs_hz": 1.0 / tb.ts_s,
        "inputs": list(names),
        "outputs": ["u_c"],
        "units": {k: UNITS[k] for k in (*names, "u_c")},
        "sign_convention": SIGN_CONVENTION,
        "n_states": int(K.nstates),
        "A": np.asarray(K.A, dtype=float).tolist(),
        "B": np.asarray(K.B, dtype=float).tolist(),
        "C": np.asarray(K.C, dtype=float).tolist(),
        "D": np.asarray(K.D, dtype=float).tolist(),
        "equations": "x[k+1] = A x[k] + B e[k];  u_c[k] = C x[k] + D e[k];  e = [" +
                     ", ".join(names) + "]",
        "sections": sections_dict(cs),
    }


def c_header(K: control.StateSpace, name: str) -> str:
    """C header with both forms in double and float (:mod:`inferctl.report.export_c`).

    Parameters
    ----------
    K : control.StateSpace
        Discrete controller.
    name : str
        Its name (the C identifiers derive from it).

    Returns
    -------
    str
        The header text.
    """
    return c_header_text(controller_dict(K, name))


def mat_dict(d: dict[str, Any]) -> dict[str, Any]:
    """Return the MATLAB variables of a controller description (for :func:`scipy.io.savemat`).

    Parameters
    ----------
    d : dict
        :func:`controller_dict` output.

    Returns
    -------
    dict
        ``name, Ts, A, B, C, D, inputs, outputs, units, sign_convention, equations`` (the state
        space: ``ss(A, B, C, D, Ts)`` in MATLAB) and the struct ``sections`` with ``equations,
        sizes, kinds, increment`` (1: increment form, 0: shift form), ``F`` (cell of the
        ``F_i``), ``B`` (stacked ``B_i``), ``C`` (concatenated ``C_i``), ``D`` and ``A_modal =
        blkdiag(A_i)`` (``ss(sections.A_modal, sections.B, sections.C, sections.D, Ts)`` is the
        same controller).
    """
    n, m = int(d["n_states"]), len(d["inputs"])
    sec = d["sections"]
    blocks = sec["blocks"]
    ns = int(sec["n_states"])
    a_modal = np.zeros((ns, ns))
    o = 0
    for b in blocks:
        q = int(b["size"])
        a_modal[o:o + q, o:o + q] = np.asarray(b["F"], dtype=float).reshape(q, q) + (
            np.eye(q) if b["form"] == "increment" else 0.0)
        o += q
    f_cell = np.empty((len(blocks),), dtype=object)
    for i, b in enumerate(blocks):
        f_cell[i] = np.asarray(b["F"], dtype=float).reshape(b["size"], b["size"])
    extra = {"status": "; ".join(d["status"])} if d.get("status") else {}
    if d.get("warning"):
        extra["warning"] = d["warning"]
    return {
        **extra,
        "name": d["name"], "Ts": float(d["ts_s"]),
        "A": np.asarray(d["A"], dtype=float).reshape(n, n),
        "B": np.asarray(d["B"], dtype=float).reshape(n, m),
        "C": np.asarray(d["C"], dtype=float).reshape(1, n),
        "D": np.asarray(d["D"], dtype=float).reshape(1, m),
        "inputs": np.array(d["inputs"], dtype=object),
        "outputs": np.array(d["outputs"], dtype=object),
        "units": "; ".join(f"{k} in {v}" for k, v in d["units"].items()),
        "sign_convention": d["sign_convention"],
        "equations": d["equations"],
        "sections": {
            "equations": sec["equations"],
            "sizes": np.array([b["size"] for b in blocks], dtype=float),
            "kinds": np.array([b["kind"] for b in blocks], dtype=object),
            "increment": np.array([b["form"] == "increment" for b in blocks], dtype=float),
            "F": f_cell,
            "B": np.vstack([np.asarray(b["B"], dtype=float).reshape(b["size"], m) for b in blocks])
                 if blocks else np.zeros((0, m)),
            "C": np.hstack([np.asarray(b["C"], dtype=float).reshape(1, b["size"]) for b in blocks])
                 if blocks else np.zeros((1, 0)),
            "D": np.asarray(sec["D"], dtype=float).reshape(1, m),
            "A_modal": a_modal,
        },
    }


def export_controllers(controllers: dict[str, control.StateSpace], out_dir: str | Path, *,
                       results: dict[str, Any] | None = None) -> list[Path]:
    """Write ``<name>.json``, ``<name>.h`` and ``<name>.mat`` for every controller (atomically).

    With the run's ``results`` every file carries its status
    (:func:`~inferctl.report.export_status.controller_status`: recommended, robust, nominal,
    unstable on the twin with a warning, reduced order available) and ``README.md`` lists
    them all.

    Parameters
    ----------
    controllers : dict
        ``{name: discrete controller}``.
    out_dir : str or Path
        Target folder.
    results : dict, optional
        The run's results (the status of each controller).

    Returns
    -------
    list of Path
        The written files (``README.md`` last, with ``results``).
    """
    out = Path(out_dir)
    paths = []
    status = None if results is None else controller_status(results, controllers)
    for name, K in controllers.items():
        d = controller_dict(K, name)
        if status is not None:
            st = status[name]
            d = {"name": d["name"], "status": st["status"], "recommended": st["recommended"],
                 "warning": st["warning"], **{k: v for k, v in d.items() if k != "name"}}
        pj, ph, pm = out / f"{name}.json", out / f"{name}.h", out / f"{name}.mat"
        atomic_write_json(pj, d)
        atomic_write_text(ph, c_header_text(d))
        buf = io.BytesIO()
        scipy.io.savemat(buf, mat_dict(d), do_compression=True)
        atomic_write_bytes(pm, buf.getvalue())
        paths += [pj, ph, pm]
    if status is not None and results is not None:
        out.mkdir(parents=True, exist_ok=True)
        paths.append(atomic_write_text(out / "README.md", status_readme(status, results)))
    return paths
