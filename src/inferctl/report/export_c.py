"""C header of an exported controller: state space and second-order sections, double and float.

The header is self-contained (no includes): the matrices row-major, the sections of each
input channel, and four step functions, one per form and precision::

    name_step(x, xtmp, e, u)          state space, double   (x[k+1] = A x + B e, u = C x + D e)
    name_step_f(x, xtmp, e, u)        state space, float
    name_sos_step(w, e) -> u_c        sections,    double   (w: 2 per section, zero at start)
    name_sos_step_f(w, e) -> u_c      sections,    float

``e`` holds the inputs in the order of the file's ``inputs`` (``[r_z, e_y]`` or ``[e_y]``).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["c_header_text", "c_identifier"]


def c_identifier(name: str) -> str:
    """Upper-case C identifier of a controller name (``K9_NP_identified`` -> ``K9_NP_IDENTIFIED``).

    Parameters
    ----------
    name : str
        The name.

    Returns
    -------
    str
        The identifier.
    """
    ident = re.sub(r"\W", "_", name).upper()
    return ident if not ident[:1].isdigit() else f"K_{ident}"


def _literal(v: float, fmt: str, ctype: str) -> str:
    text = format(v, fmt)
    if not any(ch in text for ch in ".e"):
        text += ".0"
    return text + ("f" if ctype == "float" else "")


def _arr(ctype: str, name: str, values: Any, fmt: str) -> str:
    flat = ", ".join(_literal(float(v), fmt, ctype) for v in np.asarray(values, dtype=float).ravel())
    size = max(np.asarray(values).size, 1)
    return f"static const {ctype} {name}[{size}] = {{{flat or '0.0'}}};"


def _ss_function(low: str, ident: str, ctype: str, suffix: str, dims: tuple[int, int, int]) -> str:
    n, m, p = dims
    s = "_F" if ctype == "float" else ""
    acc0 = "0.0f" if ctype == "float" else "0.0"
    return f"""/* One sample, state space ({ctype}): reads e[{m}], writes u[{p}], updates x[{n}]
 * in place (xtmp[{n}] is scratch).  Start with x = 0. */
static inline void {low}_step{suffix}({ctype} *x, {ctype} *xtmp, const {ctype} *e, {ctype} *u) {{
    int i, j;
    for (i = 0; i < {p}; ++i) {{
        {ctype} acc = {acc0};
        for (j = 0; j < {n}; ++j) acc += {ident}_C{s}[i * {n} + j] * x[j];
        for (j = 0; j < {m}; ++j) acc += {ident}_D{s}[i * {m} + j] * e[j];
        u[i] = acc;
    }}
    for (i = 0; i < {n}; ++i) {{
        {ctype} acc = {acc0};
        for (j = 0; j < {n}; ++j) acc += {ident}_A{s}[i * {n} + j] * x[j];
        for (j = 0; j < {m}; ++j) acc += {ident}_B{s}[i * {m} + j] * e[j];
        xtmp[i] = acc;
    }}
    for (i = 0; i < {n}; ++i) x[i] = xtmp[i];
}}
"""


def _sos_function(low: str, ident: str, ctype: str, suffix: str, counts: Sequence[int]) -> str:
    s = "_F" if ctype == "float" else ""
    zero = "0.0f" if ctype == "float" else "0.0"
    lines = [f"/* One sample, second-order sections ({ctype}, transposed direct form II): reads",
             f" * e[{len(counts)}], returns u_c = sum of the channel cascades; w[{2 * sum(counts)}] holds",
             " * two states per section (start at 0). */",
             f"static inline {ctype} {low}_sos_step{suffix}({ctype} *w, const {ctype} *e) {{",
             f"    {ctype} u = {zero};", "    int i, o = 0;"]
    for j, cnt in enumerate(counts):
        lines += [f"    {{ {ctype} v = e[{j}];",
                  f"      for (i = 0; i < {cnt}; ++i, ++o) {{",
                  f"        const {ctype} *c = &{ident}_SOS{j}{s}[6 * i];",
                  f"        {ctype} out = c[0] * v + w[2 * o];",
                  "        w[2 * o] = c[1] * v - c[4] * out + w[2 * o + 1];",
                  "        w[2 * o + 1] = c[2] * v - c[5] * out;",
                  "        v = out;", "      }", "      u += v; }"]
    lines += ["    return u;", "}", ""]
    return "\n".join(lines)


def c_header_text(d: dict[str, Any]) -> str:
    """Render the header of a controller description (:func:`~inferctl.report.export.controller_dict`).

    Parameters
    ----------
    d : dict
        The description: ``name``, ``ts_s``, ``inputs``, ``outputs``, ``A..D``, ``sos``,
        ``units``, ``sign_convention``.

    Returns
    -------
    str
        The header text.
    """
    ident = c_identifier(d["name"])
    low = ident.lower()
    A, B, C, D = (np.asarray(d[k], dtype=float) for k in ("A", "B", "C", "D"))
    n, m, p = int(d["n_states"]), len(d["inputs"]), len(d["outputs"])
    B, C, D = B.reshape(n, m), C.reshape(p, n), D.reshape(p, m)
    sos = [np.asarray(ch["sections"], dtype=float).reshape(-1, 6) for ch in d["sos"]]
    units = ", ".join(f"{k} [{v}]" for k, v in d["units"].items())
    head = f"""/* {d['name']}: discrete-time controller exported by inferctl {d.get('version', '')}.
 * Sampling time ts = {d['ts_s']:.9g} s ({1 / d['ts_s']:.6g} Hz).
 * Inputs e[] in this order: {', '.join(d['inputs'])};  output: {', '.join(d['outputs'])}.
 * Units: {units}.
 * Sign convention: {d['sign_convention']}
 * State space: x[k+1] = A x[k] + B e[k];  u_c[k] = C x[k] + D e[k]  (D != 0: no delay).
 * Second-order sections: one cascade per input, u_c = sum over inputs; rows
 *   [b0 b1 b2 1 a1 a2], H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
 * Sections: {d.get('sos_note', '')}
 * Single precision: tests/pipeline/test_export_target.py closes the loop with the identified
 * model in C and reports the float error of each form against the double state space.
 */
#ifndef INFERCTL_{ident}_H
#define INFERCTL_{ident}_H
#define {ident}_N {n}
#define {ident}_M {m}
#define {ident}_P {p}
#define {ident}_TS {d['ts_s']:.17g}
#define {ident}_NSOS {sum(s.shape[0] for s in sos)}
"""
    body = []
    for ctype, fmt, s in (("double", ".17g", ""), ("float", ".9g", "_F")):
        for key, M in (("A", A), ("B", B), ("C", C), ("D", D)):
            body.append(_arr(ctype, f"{ident}_{key}{s}", M, fmt))
        for j, sj in enumerate(sos):
            body.append(_arr(ctype, f"{ident}_SOS{j}{s}", sj, fmt))
    funcs = [_ss_function(low, ident, "double", "", (n, m, p)),
             _ss_function(low, ident, "float", "_f", (n, m, p)),
             *((_sos_function(low, ident, "double", "", [s.shape[0] for s in sos]),
                _sos_function(low, ident, "float", "_f", [s.shape[0] for s in sos])) if sos
               else ("/* " + d.get("sos_note", "no second-order sections") + " */\n",))]
    return head + "\n".join(body) + "\n" + "\n".join(funcs) + "#endif\n"
