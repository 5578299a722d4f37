"""Invariants every figure and table of a run must satisfy, checked on its ``results`` dict.

A report whose numbers contradict each other (a worst case below the nominal value, a J on
the truth for a loop that is unstable on it) is worse than no report: :func:`check_invariants`
lists every such contradiction, the run shows them as warnings on the report's first screen,
and the test suite runs it on a real run.  Each check states its tolerance:

``jwc_ge_j``
    ``J_WC(P, K) >= J(P_CR, K)`` for every controller of Table 7.1 (the nominal model lies in
    the set: Delta = 0, thesis Sec. 7.1), with relative tolerance :data:`JWC_RTOL` = 1e-4: the
    skewed-mu upper bound is solved to 1e-6 (``CentersOptions.rtol``) and J is the H-infinity
    norm of the closed loop to 1e-10 (``lti.norms.hinf_norm``); a worst-case grid that misses
    the nominal's peak is a violation.
``band_contains_nominal``
    The model-set bands (Fig. 6.10-6.12) contain the nominal's magnitude: ``mag_min <= |G_hat|
    <= mag_max`` per line, with relative tolerance :data:`BAND_RTOL` = 2e-5 (the figure data are
    rounded to 6 significant digits, 5e-6 relative per number).
``noise_le_total``
    The noise std of the BLA is at most its total (noise + distortion) std (Pintelon and
    Schoukens 2012, Ch. 4) within the scatter of the estimates: the total variance comes from
    ``M`` realizations, a variance estimated from ``N`` samples has a std whose relative std
    is about ``1/sqrt(2 (N - 1))`` (0.27 for ``M = 8``); the test is the exact one, ``var_total
    / var_noise >= chi2_ppf(a, nu_t)/nu_t / (chi2_ppf(1 - a, nu_n)/nu_n)`` with ``nu_t = 2 (M -
    1)`` and ``nu_n = 2 M (P - 1)`` real degrees of freedom (complex residuals) and ``a =
    1e-3 / n_lines`` (Bonferroni: a false alarm on a run with no distortion has probability
    below 1e-3).
``no_truth_for_unstable``
    No J on the truth for a loop that is unstable on the twin (``fem_design``, ``nominal``,
    ``robust``).
``recommended_rule``
    The recommended controller (``summary.recommended``) passes its own rule
    (:mod:`inferctl.design.recommend`): robustly stable, stable on the twin, tracking (unless
    the caveat says none tracks), and no eligible controller has a ``J_WC(P9)`` smaller beyond
    the rule's tie tolerance (``summary.recommended.tie_rtol``, the reduction's accuracy plus
    ``design.recommend.TIE_MARGIN``; ``TIE_RTOL``, 3 %, for results written without it).

Works on the in-memory results (numpy arrays) and on a loaded ``results.json`` (complex arrays
as ``{"real", "imag"}``, ``null`` for inf/NaN).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.stats import chi2

from inferctl.design.recommend import TIE_RTOL

__all__ = ["BAND_RTOL", "JWC_RTOL", "NOISE_ALPHA", "Violation", "check_invariants"]

#: Relative tolerance of ``J_WC >= J`` (see the module docstring).
JWC_RTOL = 1e-4
#: Relative tolerance of the bands against the nominal (6-digit figure data).
BAND_RTOL = 2e-5
#: Family-wise false-alarm probability of the noise/total test.
NOISE_ALPHA = 1e-3


@dataclass(frozen=True)
class Violation:
    """One broken invariant.

    Attributes
    ----------
    code : str
        The check (``jwc_ge_j``, ``band_contains_nominal``, ``noise_le_total``,
        ``no_truth_for_unstable``, ``recommended_rule``).
    message : str
        What is wrong, with the numbers.
    """

    code: str
    message: str

    def __str__(self) -> str:
        """Return ``code: message``.

        Returns
        -------
        str
            The text.
        """
        return f"{self.code}: {self.message}"


def _num(x: Any) -> float:
    """Return a number, ``inf`` for ``None`` (JSON null of an infinite J_WC)."""
    return math.inf if x is None else float(x)


def _arr(x: Any) -> NDArray[Any]:
    if isinstance(x, Mapping) and "real" in x:
        re = np.array([np.nan if v is None else v for v in x["real"]], dtype=float)
        im = np.array([np.nan if v is None else v for v in x["imag"]], dtype=float)
        return re + 1j * im
    if isinstance(x, np.ndarray):
        return x
    return np.array([np.nan if v is None else v for v in x], dtype=float)


def _jwc(r: Mapping[str, Any]) -> Iterator[Violation]:
    for name, j in (r.get("robust", {}).get("J") or {}).items():
        jm, jw = j.get("J_model") or {}, j.get("J_wc") or {}
        for pset, crit in (("P9", "J9"), ("P4", "J4")):
            if jm.get(crit) is None or pset not in jw:
                continue
            wc, nom = _num(jw.get(pset)), float(jm[crit])
            if wc < nom * (1 - JWC_RTOL):
                yield Violation("jwc_ge_j", f"{name}: J_WC({pset}) = {wc:.6g} < {crit} on the model "
                                f"= {nom:.6g} (the nominal model is in the set)")


def _bands(r: Mapping[str, Any]) -> Iterator[Violation]:
    figs = r.get("figures", {})
    groups = [("fig6_10", figs.get("fig6_10") or {})]
    groups += [(f"{k}.exact", (figs.get(k) or {}).get("exact") or {}) for k in ("fig6_11", "fig6_12")]
    for where, d in groups:
        for name, band in d.items():
            if not isinstance(band, Mapping) or "nominal" not in band or "mag_min" not in band:
                continue
            nom = np.abs(_arr(band["nominal"]))
            lo, hi = np.real(_arr(band["mag_min"])), np.real(_arr(band["mag_max"]))
            with np.errstate(invalid="ignore"):
                bad = (lo > nom * (1 + BAND_RTOL)) | (hi < nom * (1 - BAND_RTOL))
            if np.any(bad):
                f = np.real(_arr(figs[where.split(".")[0]]["freqs_hz"]))
                k = int(np.nonzero(bad)[0][0])
                yield Violation("band_contains_nominal", f"{where} {name}: the band misses the nominal "
                                f"on {int(np.sum(bad))} line(s), first at {f[k]:.4g} Hz (|G| = "
                                f"{nom[k]:.4g}, band [{lo[k]:.4g}, {hi[k]:.4g}])")


def _noise(r: Mapping[str, Any]) -> Iterator[Violation]:
    d, b = r.get("figures", {}).get("fig_bla"), r.get("bla") or {}
    if not d or not b.get("n_realizations") or not b.get("n_periods"):
        return
    M, P = int(b["n_realizations"]), int(b["n_periods"])
    if M < 2 or P < 2:
        return
    nu_t, nu_n = 2 * (M - 1), 2 * M * (P - 1)
    for out in ("z", "y"):
        sn, st = np.real(_arr(d[f"std_noise_{out}"])), np.real(_arr(d[f"std_total_{out}"]))
        a = NOISE_ALPHA / max(sn.size, 1)
        floor = (chi2.ppf(a, nu_t) / nu_t) / (chi2.ppf(1 - a, nu_n) / nu_n)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = st**2 / sn**2
        bad = np.isfinite(ratio) & (ratio < floor)
        if np.any(bad):
            f = np.real(_arr(d["freqs_hz"]))[bad] if "freqs_hz" in d else np.zeros(0)
            at = ", ".join(f"{x:.4g}" for x in f[:5])
            yield Violation("noise_le_total", f"BLA {out}: noise std above the total std beyond its "
                            f"scatter on {int(np.sum(bad))} line(s) ({at} Hz; var_total/var_noise down to "
                            f"{float(np.min(ratio[bad])):.3g} < {floor:.3g}, M = {M}, P = {P}; "
                            f"relative std of the total std ~ {1 / math.sqrt(2 * (M - 1)):.2f})")


def _unstable(r: Mapping[str, Any]) -> Iterator[Violation]:
    for sec in ("fem_design", "nominal"):
        s = r.get(sec) or {}
        for name, ok in (s.get("stable_on_twin") or {}).items():
            jt = (s.get("J_truth") or {}).get(name) or {}
            if ok is False and any(v is not None for v in jt.values()):
                yield Violation("no_truth_for_unstable", f"{sec}.{name} is unstable on the twin but "
                                f"has J on the truth {jt}")
    rb = r.get("robust") or {}
    for name, ok in (rb.get("stable_on_twin") or {}).items():
        jt = ((rb.get("J") or {}).get(name) or {}).get("J_truth") or {}
        if ok is False and any(v is not None for v in jt.values()):
            yield Violation("no_truth_for_unstable", f"robust.{name} is unstable on the twin but has "
                            f"J on the truth {jt}")


def _recommended(r: Mapping[str, Any]) -> Iterator[Violation]:
    s = r.get("summary") or {}
    rec, cands = s.get("recommended"), s.get("candidates") or {}
    if not rec:
        return
    name = rec.get("name")
    c = cands.get(name)
    if c is None:
        yield Violation("recommended_rule", f"the recommended {name} is not among the candidates")
        return
    caveat = rec.get("caveat")
    need = ["robustly_stable", "stable_on_twin"] + ([] if caveat else ["tracks"])
    if caveat and "robustly stable" in caveat:
        need = []
    failed = [k for k in need if not c.get(k)]
    if failed:
        yield Violation("recommended_rule", f"the recommended {name} fails {', '.join(failed)}")
    pool = [n for n, x in cands.items()
            if all(x.get(k) for k in need) and (caveat or x.get("eligible"))]
    # a smaller J_WC(P9) beyond the tie tolerance of the rule contradicts it
    tie = float(TIE_RTOL if rec.get("tie_rtol") is None else rec["tie_rtol"])
    better = [n for n in pool
              if _num(cands[n].get("J_wc_P9")) * (1 + tie) < _num(c.get("J_wc_P9"))]
    if better:
        yield Violation("recommended_rule", f"{', '.join(better)} pass(es) the rule with a smaller "
                        f"J_WC(P9) than the recommended {name}")
    if not caveat and any(x.get("eligible") for x in cands.values()) and not c.get("eligible"):
        yield Violation("recommended_rule", f"{name} is recommended without caveat but is not eligible")


def check_invariants(results: Mapping[str, Any]) -> list[Violation]:
    """Check the invariants of the module docstring on a run's results.

    Parameters
    ----------
    results : Mapping
        The results dict (in memory or loaded from ``results.json``); sections of stages
        that did not run are skipped.

    Returns
    -------
    list of Violation
        Every broken invariant (empty: the figures are consistent).

    Examples
    --------
    >>> r = {"robust": {"J": {"K": {"J_model": {"J9": 10.0}, "J_wc": {"P9": 9.0}}}}}
    >>> [v.code for v in check_invariants(r)]
    ['jwc_ge_j']
    """
    out: list[Violation] = []
    for check in (_jwc, _bands, _noise, _unstable, _recommended):
        out.extend(check(results))
    return out
