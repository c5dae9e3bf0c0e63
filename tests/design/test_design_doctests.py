"""The docstring examples of smabundle.design run and hold."""

import doctest
import importlib

import pytest

MODULES = ["riccati", "lqr", "kalman", "h2", "servo", "calibration"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(f"smabundle.design.{name}")
    result = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
