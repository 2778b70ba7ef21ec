"""Hypothesis strategies that draw valid (and invalid) parameters from stage metadata."""

from __future__ import annotations

import math
from typing import Any, get_args, get_origin

from hypothesis import strategies as st

from landforge.core.stage import ParamInfo


def _bounded_float(info: ParamInfo) -> st.SearchStrategy[float]:
    p = info.param
    lo = p.ge if p.ge is not None else p.gt
    hi = p.le if p.le is not None else p.lt
    lo = -1e6 if lo is None else lo
    hi = 1e6 if hi is None else hi
    return st.floats(
        min_value=lo,
        max_value=hi,
        exclude_min=p.gt is not None,
        exclude_max=p.lt is not None,
        allow_nan=False,
        allow_infinity=False,
    )


def _bounded_int(info: ParamInfo) -> st.SearchStrategy[int]:
    p = info.param
    lo = p.ge if p.ge is not None else (p.gt + 1 if p.gt is not None else -(10**6))
    hi = p.le if p.le is not None else (p.lt - 1 if p.lt is not None else 10**6)
    return st.integers(min_value=math.ceil(lo), max_value=math.floor(hi))


def valid_value(info: ParamInfo) -> st.SearchStrategy[Any] | None:
    """A strategy of valid plain (TOML) values for one parameter, or None for free text."""
    ann = info.annotation
    if info.choices is not None:
        return st.sampled_from(info.choices)
    if ann is bool:
        return st.booleans()
    if ann is int:
        return _bounded_int(info)
    if ann is float:
        return _bounded_float(info)
    if get_origin(ann) is tuple:
        args = get_args(ann)
        item = args[0]
        one = _bounded_float(info) if item is float else _bounded_int(info)
        if len(args) == 2 and args[1] is Ellipsis:
            return st.lists(one, min_size=1, max_size=4)
        return st.lists(one, min_size=len(args), max_size=len(args))
    return None  # strings (layer names, paths) are not drawn at random


def out_of_range(info: ParamInfo) -> st.SearchStrategy[Any] | None:
    """A strategy of values that break the parameter's bounds or type, or None."""
    ann = info.annotation
    p = info.param
    if info.choices is not None:
        return st.text(min_size=1, max_size=8).filter(lambda s: s not in info.choices)
    if ann in (int, float):
        options = []
        if p.le is not None:
            options.append(
                st.floats(min_value=p.le + max(1.0, abs(p.le)), max_value=p.le * 10 + 1e6)
            )
        if p.lt is not None:
            options.append(
                st.floats(min_value=p.lt + max(1.0, abs(p.lt)), max_value=p.lt * 10 + 1e6)
            )
        if p.ge is not None:
            options.append(
                st.floats(min_value=p.ge * 10 - 1e6, max_value=p.ge - max(1.0, abs(p.ge)))
            )
        if p.gt is not None:
            options.append(
                st.floats(min_value=p.gt * 10 - 1e6, max_value=p.gt - max(1.0, abs(p.gt)))
            )
        options.append(st.text(max_size=5))  # wrong type
        if ann is int:
            return st.one_of(*options).map(lambda v: int(v) if isinstance(v, float) else v)
        return st.one_of(*options)
    if ann is bool:
        return st.sampled_from(["yes", 1, 0.5])
    return None
