"""Every example in the docstrings of lyapest and rl runs and prints what it says."""

import doctest
import importlib
import pkgutil

import pytest

import lyapest
import rl


def modules_with_examples():
    names = []
    for package in (lyapest, rl):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            spec = importlib.util.find_spec(info.name)
            if spec is not None and spec.origin and spec.origin.endswith(".py"):
                with open(spec.origin, encoding="utf-8") as f:
                    if ">>> " in f.read():
                        names.append(info.name)
    return sorted(names)


MODULES = modules_with_examples()


def test_the_examples_are_found():
    # A walk that found nothing would make every case below vanish silently.
    assert len(MODULES) >= 30
    assert "lyapest.model" in MODULES and "rl.lazy_landscape" in MODULES


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    flags = doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS
    result = doctest.testmod(module, optionflags=flags, verbose=False, report=True)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples in {name} failed"
