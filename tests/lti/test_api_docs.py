"""Public API of the LTI core and the H-infinity design modules: __all__, numpydoc, doctests.

Reference: the numpydoc convention (a "Parameters" section for functions with arguments, a
"Returns" section for functions that return a value, "Attributes" or "Parameters" for
classes); the doctested ``Examples`` are run with the standard-library ``doctest``.
"""

import doctest
import importlib
import inspect

import pytest

from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.mixed_sensitivity import mixed_sensitivity_plant
from inferctl.lti import (
    FrequencyResponse,
    GeneralizedPlant,
    coinner_lcf,
    lft_lower,
    minimal_realization,
    normalized_lcf,
    normalized_rcf,
)

MODULES = [
    "inferctl.lti",
    "inferctl.lti.bilinear",
    "inferctl.lti.coprime",
    "inferctl.lti.coprime_checks",
    "inferctl.lti.coprime_riccati",
    "inferctl.lti.frd",
    "inferctl.lti.frd_algebra",
    "inferctl.lti.genplant",
    "inferctl.lti.lft",
    "inferctl.lti.realization",
    "inferctl.lti.riccati",
    "inferctl.lti.ssops",
    "inferctl.lti.stability",
    "inferctl.lti.timebase",
    "inferctl.design.criteria",
    "inferctl.design.hinf_gamma",
    "inferctl.design.hinf_plant",
    "inferctl.design.hinfsyn",
    "inferctl.design.loopshaping",
    "inferctl.design.mixed_sensitivity",
    "inferctl.design.problems",
]
OWN = [m for m in MODULES if m != "inferctl.lti"]


def _problems(obj, name):
    doc = inspect.getdoc(obj) or ""
    if not doc:
        return [f"{name}: no docstring"]
    out = []
    if inspect.isclass(obj):
        if "Attributes\n" not in doc and "Parameters\n" not in doc:
            out.append(f"{name}: class without Attributes/Parameters")
        return out
    if inspect.isfunction(obj):
        sig = inspect.signature(obj)
        if [p for p in sig.parameters if p not in ("self", "cls")] and "Parameters\n" not in doc:
            out.append(f"{name}: no Parameters section")
        if sig.return_annotation not in (None, "None", inspect.Signature.empty) and (
            "Returns\n" not in doc
        ):
            out.append(f"{name}: no Returns section")
    return out


@pytest.mark.parametrize("modname", MODULES)
def test_module_has_all_and_numpydoc(modname):
    mod = importlib.import_module(modname)
    assert mod.__doc__, f"{modname} has no module docstring"
    assert hasattr(mod, "__all__"), f"{modname} has no __all__"
    bad = []
    for name in mod.__all__:
        obj = getattr(mod, name)  # every exported name exists
        if getattr(obj, "__module__", "") == "inferctl.lti.norms":
            continue  # lti/norms.py has its own owner and checks
        if inspect.isfunction(obj) or inspect.isclass(obj):
            bad += _problems(obj, f"{modname}.{name}")
            if inspect.isclass(obj):
                for meth_name, meth in vars(obj).items():
                    if meth_name.startswith("_") or not inspect.isfunction(meth):
                        continue
                    bad += _problems(meth, f"{modname}.{name}.{meth_name}")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("modname", OWN)
def test_doctests(modname):
    mod = importlib.import_module(modname)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0


def test_doctested_entry_points():
    # the entry points named in issue 7 carry a doctested Examples section
    for obj in (FrequencyResponse.from_system, GeneralizedPlant, lft_lower, hinfsyn,
                mixed_sensitivity_plant, minimal_realization, coinner_lcf, normalized_lcf,
                normalized_rcf):
        assert ">>> " in (inspect.getdoc(obj) or ""), obj
