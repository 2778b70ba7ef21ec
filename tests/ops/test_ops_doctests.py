"""Run the docstring examples of landforge.ops."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "landforge.ops",
    "landforge.ops.kernels",
    "landforge.ops.filters",
    "landforge.ops.masks",
    "landforge.ops.stages",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    assert result.attempted > 0
