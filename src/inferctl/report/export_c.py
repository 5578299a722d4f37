"""C header of an exported controller: state space and parallel sections, double and float.

The header is self-contained (no includes): the matrices row-major, the parallel modal
sections (:mod:`inferctl.report.export_sections`), and four step functions, one per form and
precision::

    name_step(x, xtmp, e, u)          state space, double   (x[k+1] = A x + B e, u = C x + D e)
    name_step_f(x, xtmp, e, u)        state space, float
    name_sec_step(x, e) -> u_c        sections,    double   (x: NSEC_STATES, zero at start)
    name_sec_step_f(x, e) -> u_c      sections,    float    (the form for single precision)

``e`` holds the inputs in the order of the file's ``inputs`` (``[r_z, e_y]`` or ``[e_y]``).
"""

from __future__ import annotations

import re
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
    if ctype == "float":  # round here: a literal below float's range would warn and truncate
        v = float(np.float32(v))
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


def _sec_function(low: str, ident: str, ctype: str, suffix: str, dims: tuple[int, int, int]) -> str:
    ns, m, maxq = dims
    s = "_F" if ctype == "float" else ""
    zero = "0.0f" if ctype == "float" else "0.0"
    return f"""/* One sample, parallel sections ({ctype}): reads e[{m}], returns u_c; x[{max(ns, 1)}] holds
 * the section states (start at 0).  u_c = D e + sum_i C_i x_i is formed first, then every
 * section steps: x_i += F_i x_i + B_i e (increment, SEC_INC[i] = 1) or x_i = F_i x_i + B_i e
 * (shift, SEC_INC[i] = 0). */
static inline {ctype} {low}_sec_step{suffix}({ctype} *x, const {ctype} *e) {{
    int s, i, j, o = 0, f = 0;
    {ctype} u = {zero}, dx[{maxq}];
    for (i = 0; i < {ns}; ++i) u += {ident}_SEC_C{s}[i] * x[i];
    for (j = 0; j < {m}; ++j) u += {ident}_SEC_D{s}[j] * e[j];
    for (s = 0; s < {ident}_NSEC; ++s) {{
        const int q = {ident}_SEC_SIZE[s];
        for (i = 0; i < q; ++i) {{
            {ctype} acc = {zero};
            for (j = 0; j < q; ++j) acc += {ident}_SEC_F{s}[f + i * q + j] * x[o + j];
            for (j = 0; j < {m}; ++j) acc += {ident}_SEC_B{s}[(o + i) * {m} + j] * e[j];
            dx[i] = acc;
        }}
        if ({ident}_SEC_INC[s]) for (i = 0; i < q; ++i) x[o + i] += dx[i];
        else for (i = 0; i < q; ++i) x[o + i] = dx[i];
        o += q;
        f += q * q;
    }}
    return u;
}}
"""


def c_header_text(d: dict[str, Any]) -> str:
    """Render the header of a controller description (:func:`~inferctl.report.export.controller_dict`).

    Parameters
    ----------
    d : dict
        The description: ``name``, ``ts_s``, ``inputs``, ``outputs``, ``A..D``, ``sections``,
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
    sec = d["sections"]
    blocks = sec["blocks"]
    ns = int(sec["n_states"])
    sizes = [int(bl["size"]) for bl in blocks]
    f_flat = np.concatenate([np.asarray(bl["F"], dtype=float).ravel() for bl in blocks]) \
        if blocks else np.zeros(0)
    b_sec = np.vstack([np.asarray(bl["B"], dtype=float).reshape(-1, m) for bl in blocks]) \
        if blocks else np.zeros((0, m))
    c_sec = np.concatenate([np.asarray(bl["C"], dtype=float).ravel() for bl in blocks]) \
        if blocks else np.zeros(0)
    incs = ", ".join("1" if bl["form"] == "increment" else "0" for bl in blocks)
    kinds = ", ".join(f"{bl['kind']}({bl['size']}{', i' if bl['form'] == 'increment' else ''})"
                      for bl in blocks) or "none (static gain)"
    units = ", ".join(f"{k} [{v}]" for k, v in d["units"].items())
    status = ""
    if d.get("warning"):
        bar = " * " + "!" * 72 + "\n"
        status += f"{bar} * {d['warning']}\n{bar}"
    if d.get("status"):
        status += " * Status: " + "; ".join(d["status"]) + ".\n"
    head = f"""/* {d['name']}: discrete-time controller exported by inferctl {d.get('version', '')}.
{status} * Sampling time ts = {d['ts_s']:.9g} s ({1 / d['ts_s']:.6g} Hz).
 * Inputs e[] in this order: {', '.join(d['inputs'])};  output: {', '.join(d['outputs'])}.
 * Units: {units}.
 * Sign convention: {d['sign_convention']}
 * State space: x[k+1] = A x[k] + B e[k];  u_c[k] = C x[k] + D e[k]  (D != 0: no delay).
 * Parallel sections (use these in single precision): {sec['structure']}:
 *   {sec['equations']}.
 *   Section i: SEC_SIZE[i] states, SEC_INC[i] (1: increment, 0: shift form), F_i row-major in
 *   SEC_F (concatenated), B_i rows in SEC_B, C_i in SEC_C; sections (kind(size), i: increment
 *   form, by pole frequency): {kinds}.
 *   Check: response vs the state space {sec['max_rel_error_vs_ss']:.2g} (double),
 *   {sec['max_rel_error_vs_ss_float_coefficients']:.2g} (coefficients rounded to float; the state space
 *   with float coefficients: {sec['state_space_max_rel_error_float_coefficients']:.2g}), relative, log grid
 *   up to Nyquist.
 * Single precision: tests/report/test_export_target.py closes the loop with a plant model in
 * C and reports the float error of each form against the double state space.
 */
#ifndef INFERCTL_{ident}_H
#define INFERCTL_{ident}_H
{"#warning " + chr(34) + d["warning"] + chr(34) + chr(10) if d.get("warning") else ""}#define {ident}_N {n}
#define {ident}_M {m}
#define {ident}_P {p}
#define {ident}_TS {d['ts_s']:.17g}
#define {ident}_NSEC {len(blocks)}
#define {ident}_NSEC_STATES {ns}
#define {ident}_SEC_MAXQ {max(sizes, default=1)}
static const int {ident}_SEC_SIZE[{max(len(blocks), 1)}] = {{{', '.join(map(str, sizes)) or '0'}}};
static const int {ident}_SEC_INC[{max(len(blocks), 1)}] = {{{incs or '0'}}};
"""
    body = []
    for ctype, fmt, s in (("double", ".17g", ""), ("float", ".9g", "_F")):
        for key, M in (("A", A), ("B", B), ("C", C), ("D", D)):
            body.append(_arr(ctype, f"{ident}_{key}{s}", M, fmt))
        for key, M in (("SEC_F", f_flat), ("SEC_B", b_sec), ("SEC_C", c_sec),
                       ("SEC_D", np.asarray(sec["D"], dtype=float))):
            body.append(_arr(ctype, f"{ident}_{key}{s}", M, fmt))
    dims = (ns, m, max(sizes, default=1))
    funcs = [_ss_function(low, ident, "double", "", (n, m, p)),
             _ss_function(low, ident, "float", "_f", (n, m, p)),
             _sec_function(low, ident, "double", "", dims),
             _sec_function(low, ident, "float", "_f", dims)]
    return head + "\n".join(body) + "\n" + "\n".join(funcs) + "#endif\n"
