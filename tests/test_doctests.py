"""Every module's doctests run under pytest (issue 12), so the examples in the docstrings stay true."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import sprayavoid

MODULES = sorted(
    m.name for m in pkgutil.walk_packages(sprayavoid.__path__, prefix="sprayavoid.") if not m.name.endswith("__main__")
)


def test_the_package_has_doctests_in_many_modules():
    with_examples = [
        name for name in MODULES
        if doctest.DocTestFinder().find(importlib.import_module(name)) and any(
            t.examples for t in doctest.DocTestFinder().find(importlib.import_module(name))
        )
    ]
    assert len(with_examples) >= 20, with_examples


@pytest.mark.parametrize("name", MODULES)
def test_module_doctests(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} doctest examples failed in {name}"
