"""A parameter that is a list of tables (tuple of frozen dataclasses), as emitters are."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from typing import Annotated

import jsonschema
import pytest
import tomli_w
from pydantic import ConfigDict, Field

from landforge.core.errors import ParameterError
from landforge.core.stage import Param, Stage


@dataclass(frozen=True, kw_only=True)
class Item:
    __pydantic_config__ = ConfigDict(extra="forbid")

    name: str = "item"
    size: Annotated[float, Field(gt=0)] = 1.0
    at: tuple[float, float] = (0.5, 0.5)


@dataclass(frozen=True, kw_only=True)
class Tables(Stage):
    """A stage with a list of tables."""

    items: Annotated[tuple[Item, ...], Param("The items.")] = (Item(),)
    scale: Annotated[float, Param("A scalar beside them.", gt=0)] = 1.0


def test_tables_validate_and_round_trip_through_toml() -> None:
    st = Tables.from_params({"items": [{"name": "a", "size": 2.0}, {"at": [0.1, 0.2]}]})
    assert st.items == (Item(name="a", size=2.0), Item(at=(0.1, 0.2)))
    params = st.to_params()
    assert params["items"][1] == {"name": "item", "size": 1.0, "at": [0.1, 0.2]}
    back = tomllib.loads(tomli_w.dumps(params))
    assert Tables.from_params(back) == st
    jsonschema.validate(params, Tables.json_schema())
    assert Tables.from_params({}) == Tables()


def test_a_bad_table_field_names_the_item_and_the_field() -> None:
    with pytest.raises(ParameterError) as err:
        Tables.from_params({"items": [{}, {"name": "ridge", "size": -5.0}]})
    assert err.value.key == "items[1].size"
    assert "'ridge'" in str(err.value) and "-5.0" in str(err.value)
    with pytest.raises(ParameterError) as err:
        Tables.from_params({"items": [{"sise": 3.0}]})
    assert err.value.key == "items[0].sise"
