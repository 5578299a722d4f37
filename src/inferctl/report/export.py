"""Export discrete-time controllers for real-time targets: JSON and a C header.

Both describe ``x[k+1] = A x[k] + B e[k]``, ``u[k] = C x[k] + D e[k]`` at the sampling time
``ts_s`` with the input order of the controller (``[r_z, e_y]`` for inferential controllers,
``[e_y]`` for standard ones, ``e_y = r_y - y``).  Files are written atomically.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import control
import numpy as np

from inferctl._io import atomic_write_json, atomic_write_text
from inferctl.errors import DataError
from inferctl.lti.timebase import Discrete, timebase_of

__all__ = ["c_header", "controller_dict", "export_controllers"]


def controller_dict(K: control.StateSpace, name: str) -> dict[str, Any]:
    """JSON-ready description of a discrete-time state-space controller.

    Parameters
    ----------
    K : control.StateSpace
        Discrete controller.
    name : str
        Its name.

    Returns
    -------
    dict
        Sampling time, labels, ``A, B, C, D`` and the equations.

    Raises
    ------
    DataError
        If ``K`` is continuous-time.
    """
    tb = timebase_of(K)
    if not isinstance(tb, Discrete):
        raise DataError(f"controller {name!r} is continuous-time; discretize it before export")
    return {
        "name": name,
        "ts_s": tb.ts_s,
        "inputs": list(K.input_labels),
        "outputs": list(K.output_labels),
        "n_states": int(K.nstates),
        "A": np.asarray(K.A).tolist(),
        "B": np.asarray(K.B).tolist(),
        "C": np.asarray(K.C).tolist(),
        "D": np.asarray(K.D).tolist(),
        "equations": "x[k+1] = A x[k] + B e[k];  u[k] = C x[k] + D e[k]",
    }


def _c_array(name: str, M: np.ndarray) -> str:
    flat = ", ".join(f"{v:.17g}" for v in np.asarray(M, dtype=float).ravel())
    return f"static const double {name}[{max(M.size, 1)}] = {{{flat or '0.0'}}};"


def c_header(K: control.StateSpace, name: str) -> str:
    """C header with the controller matrices (row-major) and a step function.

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
    d = controller_dict(K, name)
    ident = re.sub(r"\W", "_", name).upper()
    n, m, p = d["n_states"], len(d["inputs"]), len(d["outputs"])
    A, B, C, D = (np.asarray(K.A), np.asarray(K.B), np.asarray(K.C), np.asarray(K.D))
    low = ident.lower()
    return f"""/* {name}: discrete-time controller exported by inferctl.
 * x[k+1] = A x[k] + B e[k];  u[k] = C x[k] + D e[k];  ts = {d['ts_s']:.9g} s
 * inputs: {', '.join(d['inputs'])};  outputs: {', '.join(d['outputs'])}
 */
#ifndef INFERCTL_{ident}_H
#define INFERCTL_{ident}_H
#define {ident}_N {n}
#define {ident}_M {m}
#define {ident}_P {p}
#define {ident}_TS {d['ts_s']:.17g}
{_c_array(ident + '_A', A)}
{_c_array(ident + '_B', B)}
{_c_array(ident + '_C', C)}
{_c_array(ident + '_D', D)}
/* One sample: reads e[{m}], writes u[{p}], updates x[{n}] in place (xtmp[{n}] is scratch). */
static inline void {low}_step(double *x, double *xtmp, const double *e, double *u) {{
    int i, j;
    for (i = 0; i < {p}; ++i) {{
        double acc = 0.0;
        for (j = 0; j < {n}; ++j) acc += {ident}_C[i * {n} + j] * x[j];
        for (j = 0; j < {m}; ++j) acc += {ident}_D[i * {m} + j] * e[j];
        u[i] = acc;
    }}
    for (i = 0; i < {n}; ++i) {{
        double acc = 0.0;
        for (j = 0; j < {n}; ++j) acc += {ident}_A[i * {n} + j] * x[j];
        for (j = 0; j < {m}; ++j) acc += {ident}_B[i * {m} + j] * e[j];
        xtmp[i] = acc;
    }}
    for (i = 0; i < {n}; ++i) x[i] = xtmp[i];
}}
#endif
"""


def export_controllers(controllers: dict[str, control.StateSpace], out_dir: str | Path) -> list[Path]:
    """Write ``<name>.json`` and ``<name>.h`` for every controller (atomically).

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
        pj, ph = out / f"{name}.json", out / f"{name}.h"
        atomic_write_json(pj, controller_dict(K, name))
        atomic_write_text(ph, c_header(K, name))
        paths += [pj, ph]
    return paths
