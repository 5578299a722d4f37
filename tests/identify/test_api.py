"""The public API of inferctl.identify: ``__all__``, numpydoc docstrings, doctested examples.

References: the numpydoc standard (sections "Parameters", "Returns"); the doctests of
:func:`~inferctl.identify.identify_control_relevant` and
:func:`~inferctl.identify.fit_control_relevant` (exact recovery of noise-free order-2 data).
"""

from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil
import types

import pytest

import inferctl.identify as idf

MODULES = [importlib.import_module(f"inferctl.identify.{m.name}") for m in pkgutil.iter_modules(idf.__path__)]


def _public(mod: types.ModuleType) -> list[tuple[str, object]]:
    return [(n, getattr(mod, n)) for n in mod.__all__]


def _returns_none(obj: object) -> bool:
    return inspect.signature(obj).return_annotation in (None, "None")  # type: ignore[arg-type]


def _params(obj: object) -> list[str]:
    sig = inspect.signature(obj)  # type: ignore[arg-type]
    return [p for p in sig.parameters if p not in ("self", "cls")]


@pytest.mark.parametrize("mod", MODULES, ids=lambda m: m.__name__)
def test_every_module_has_all_and_names_resolve(mod):
    assert isinstance(mod.__all__, list) and mod.__all__
    for name in mod.__all__:
        assert hasattr(mod, name), f"{mod.__name__}.{name}"


def test_package_exports_the_entry_points():
    for name in ("identify_control_relevant", "fit_control_relevant", "FitOptions", "LawsonOptions",
                 "IdentificationOptions", "select_order", "lawson_fit"):
        assert name in idf.__all__


@pytest.mark.parametrize("mod", MODULES, ids=lambda m: m.__name__)
def test_numpydoc_parameters_and_returns(mod):
    missing = []
    for name, obj in _public(mod):
        doc = inspect.getdoc(obj) or ""
        if inspect.isfunction(obj):
            if _params(obj) and "Parameters\n---" not in doc:
                missing.append(f"{name}: Parameters")
            if "Returns\n---" not in doc and not _returns_none(obj):
                missing.append(f"{name}: Returns")
        elif inspect.isclass(obj):
            if "Attributes\n---" not in doc and "Parameters\n---" not in doc:
                missing.append(f"{name}: Attributes")
            for meth_name, meth in vars(obj).items():
                if meth_name.startswith("_") or not inspect.isfunction(meth):
                    continue
                mdoc = inspect.getdoc(meth) or ""
                if _params(meth) and "Parameters\n---" not in mdoc:
                    missing.append(f"{name}.{meth_name}: Parameters")
                if "Returns\n---" not in mdoc and not _returns_none(meth):
                    missing.append(f"{name}.{meth_name}: Returns")
        elif callable(obj) or obj is None:
            continue
    assert not missing, missing


@pytest.mark.parametrize("func", [idf.identify_control_relevant, idf.fit_control_relevant],
                         ids=lambda f: f.__name__)
def test_doctested_examples(func):
    mod = importlib.import_module(func.__module__)
    finder = doctest.DocTestFinder()
    tests = [t for t in finder.find(mod) if t.name.endswith("." + func.__name__)]
    assert tests and tests[0].examples
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for t in tests:
        runner.run(t)
    assert runner.failures == 0
