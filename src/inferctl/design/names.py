"""The controllers of the method, by name: one registry for the pipeline, the report, the exports.

``K_exp`` (the experimental controller, eq. 4.19), ``K4_NP`` and ``K9_NP`` (nominal four-block
and nine-block inferential designs, eq. 3.4, 3.12), ``K9_NP_dc`` (with the DC prefilter),
``K4_RP``, ``K9_RP``, ``K9_RP_dc`` (robust designs by skewed-mu D-K, Ch. 7) and their reduced
versions.  The names are plain strings (the keys of ``results.json`` as they are), spelled
once here.
"""

from __future__ import annotations

from typing import Final

__all__ = ["ControllerName"]


class ControllerName:
    """Names of the controllers of the method (the keys of every J table and figure).

    Attributes
    ----------
    K_EXP, K4_NP, K9_NP, K9_NP_DC : str
        ``"K_exp"``, ``"K4_NP"``, ``"K9_NP"``, ``"K9_NP_dc"``: the nominal controllers.
    K4_RP, K9_RP, K9_RP_DC, K4_RP_RED, K9_RP_RED : str
        ``"K4_RP"``, ``"K9_RP"``, ``"K9_RP_dc"``, ``"K4_RP_red"``, ``"K9_RP_red"``: the robust ones.
    ALL : tuple of str
        Every name, in table order.

    Examples
    --------
    >>> ControllerName.K9_NP, ControllerName.K9_NP_DC in ControllerName.ALL
    ('K9_NP', True)
    """

    K_EXP: Final = "K_exp"
    K4_NP: Final = "K4_NP"
    K9_NP: Final = "K9_NP"
    K9_NP_DC: Final = "K9_NP_dc"
    K4_RP: Final = "K4_RP"
    K9_RP: Final = "K9_RP"
    K9_RP_DC: Final = "K9_RP_dc"
    K4_RP_RED: Final = "K4_RP_red"
    K9_RP_RED: Final = "K9_RP_red"
    ALL: Final = ("K_exp", "K4_NP", "K9_NP", "K9_NP_dc", "K4_RP", "K9_RP", "K9_RP_dc", "K4_RP_red",
                  "K9_RP_red")
