"""Export discrete-time controllers for real-time targets: JSON, a C header and a MATLAB ``.mat``.

Every file carries what a target engineer needs without asking (thesis Fig. 3.9 conventions):
the sampling time, the signal names ``r_z`` (reference of the performance output z), ``e_y =
r_y - y`` (tracking error of the measured output) and ``u_c`` (controller output), their units
(m, A), the sign convention ``u = u_c + r_u`` (the excitation ``r_u`` is added at the plant
input), and two forms of the controller: the state space ``x[k+1] = A x + B e``, ``u_c = C x +
D e``, and second-order sections per input (:mod:`inferctl.report.export_sos`; not for
unstable two-input controllers, whose per-input cascades would be internally unstable).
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
from inferctl.report.export_sos import ChannelSOS, controller_sos

__all__ = ["SIGN_CONVENTION", "UNITS", "c_header", "controller_dict", "export_controllers",
           "input_names", "mat_dict"]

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
        ``name, ts_s, fs_hz, inputs, outputs, units, sign_convention, n_states, A, B, C, D,
        equations, sos`` (per input: ``input``, ``sections`` rows ``[b0 b1 b2 1 a1 a2]``,
        ``max_rel_error_vs_ss``).

    Raises
    ------
    DataError
        If ``K`` is continuous-time or not one-output with one or two inputs.
    """
    tb = timebase_of(K)
    if not isinstance(tb, Discrete):
        raise DataError(f"controller {name!r} is continuous-time; discretize it before export")
    names = input_names(K)
    sos: tuple[ChannelSOS, ...] = ()
    rho = float(np.max(np.abs(np.linalg.eigvals(np.asarray(K.A))), initial=0.0))
    if len(names) == 2 and rho >= 1.0:
        sos_note = (f"no second-order sections: the controller is unstable (spectral radius "
                    f"{rho:.4g}) and has two inputs; a cascade per input would duplicate the "
                    "unstable modes outside the feedback loop (internally unstable); use the "
                    "state space")
    else:
        try:
            sos = controller_sos(K, names)
            sos_note = "checked against the state space (max_rel_error_vs_ss per input)"
        except DataError as exc:  # a realization too ill-conditioned for poles and zeros
            sos_note = f"no second-order sections: {exc}"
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
        "sos": [{"input": ch.input_name, "sections": ch.sos.tolist(),
                 "max_rel_error_vs_ss": ch.max_rel_error} for ch in sos],
        "sos_note": sos_note,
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
        ``A, B, C, D, Ts, inputs, outputs, units, sign_convention, name`` and ``sos_<input>``
        (``ss(A, B, C, D, Ts)`` and ``sosfilt`` / ``dfilt.df2tsos`` in MATLAB).
    """
    out: dict[str, Any] = {
        "name": d["name"], "Ts": float(d["ts_s"]),
        "A": np.asarray(d["A"], dtype=float).reshape(d["n_states"], d["n_states"]),
        "B": np.asarray(d["B"], dtype=float).reshape(d["n_states"], len(d["inputs"])),
        "C": np.asarray(d["C"], dtype=float).reshape(1, d["n_states"]),
        "D": np.asarray(d["D"], dtype=float).reshape(1, len(d["inputs"])),
        "inputs": np.array(d["inputs"], dtype=object),
        "outputs": np.array(d["outputs"], dtype=object),
        "units": "; ".join(f"{k} in {v}" for k, v in d["units"].items()),
        "sign_convention": d["sign_convention"],
    }
    for ch in d["sos"]:
        out[f"sos_{ch['input']}"] = np.asarray(ch["sections"], dtype=float).reshape(-1, 6)
    return out


def export_controllers(controllers: dict[str, control.StateSpace], out_dir: str | Path) -> list[Path]:
    """Write ``<name>.json``, ``<name>.h`` and ``<name>.mat`` for every controller (atomically).

    Parameters
    ----------
    controllers : dict
        ``{name: discrete controller}``.
    out_dir : str or Path
        Target folder.

    Returns
    -------
    list of Path
        The written files.
    """
    out = Path(out_dir)
    paths = []
    for name, K in controllers.items():
        d = controller_dict(K, name)
        pj, ph, pm = out / f"{name}.json", out / f"{name}.h", out / f"{name}.mat"
        atomic_write_json(pj, d)
        atomic_write_text(ph, c_header_text(d))
        buf = io.BytesIO()
        scipy.io.savemat(buf, mat_dict(d), do_compression=True)
        atomic_write_bytes(pm, buf.getvalue())
        paths += [pj, ph, pm]
    return paths
