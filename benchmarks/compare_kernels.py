"""Compare two runs' results.json on the figures issue 16 names (same records, two BLAS kernels).

Usage: python benchmarks/compare_kernels.py A/results.json B/results.json

Prints the verdicts (robust stability per controller, guarantee, chosen order, overbound orders,
warnings, recommended controller) side by side with "same"/"DIFFERENT", and the relative
difference of ratio_wc, ratio_wc_np, every J_wc and the overbound tightness.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any


def _get(d: Any, *keys: str) -> Any:
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


def verdicts(r: dict[str, Any]) -> dict[str, Any]:
    """Return the discrete decisions of a run."""
    wc = _get(r, "robust", "worst_case") or {}
    return {
        "robustly stable (P9)": sorted(n for n, s in wc.items()
                                       if (s.get("P9") or {}).get("robustly_stable")),
        "guarantee holds": _get(r, "robust", "guarantee_holds"),
        "identified order": _get(r, "identification", "order"),
        "W_u order": _get(r, "validation", "overbound_u", "order"),
        "W_z order": _get(r, "validation", "overbound_z", "order"),
        "warnings": sorted(str(w.get("code")) for w in r.get("warnings") or []),
        "recommended": _get(r, "summary", "recommended", "name"),
        "D-K stop K4_RP": str(_get(r, "robust", "dk", "K4_RP", "stop_reason"))[:9],
        "D-K stop K9_RP": str(_get(r, "robust", "dk", "K9_RP", "stop_reason"))[:9],
        "D-K kept K9_RP (states)": _get(r, "robust", "reduction", "K9_RP", "full_order"),
        "reduced order K4_RP_red": _get(r, "robust", "reduction", "K4_RP", "order"),
        "reduced order K9_RP_red": _get(r, "robust", "reduction", "K9_RP", "order"),
    }


def figures(r: dict[str, Any]) -> dict[str, float]:
    """Return the continuous figures of a run."""
    out = {"ratio_wc": _get(r, "robust", "ratio_wc"), "ratio_wc_np": _get(r, "robust", "ratio_wc_np")}
    for n, v in (_get(r, "robust", "J") or {}).items():
        for p in ("P4", "P9"):
            x = _get(v, "J_wc", p)
            if x is not None:
                out[f"J_wc {n} {p}"] = x
    for b in ("u", "z"):
        for k in ("tightness_median", "tightness_p90"):
            out[f"W_{b} {k}"] = _get(r, "validation", f"overbound_{b}", k)
    return {k: float(v) for k, v in out.items() if v is not None}


def main(a: str, b: str) -> int:
    """Print the comparison; return 1 if a verdict differs."""
    ra, rb = (json.loads(Path(p).read_text(encoding="utf-8")) for p in (a, b))
    va, vb = verdicts(ra), verdicts(rb)
    bad = 0
    print("| verdict | A | B | |\n|---|---|---|---|")
    for k in va:
        same = va[k] == vb[k]
        bad += not same
        print(f"| {k} | {va[k]} | {vb[k]} | {'same' if same else 'DIFFERENT'} |")
    fa, fb = figures(ra), figures(rb)
    print("\n| figure | A | B | relative difference |\n|---|---|---|---|")
    worst = 0.0
    for k in fa:
        if k in fb:
            d = abs(fa[k] - fb[k]) / max(abs(fa[k]), 1e-300)
            worst = max(worst, d)
            print(f"| {k} | {fa[k]:.10g} | {fb[k]:.10g} | {d:.2e} |")
    print(f"\nlargest relative difference: {worst:.2e}; verdicts differing: {bad}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main(*sys.argv[1:3]))
