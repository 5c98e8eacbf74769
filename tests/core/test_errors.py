"""How much of a bad input a message shows, and where a location stops following the data:
``cohortsim.core.errors`` piece by piece (tests/config has every message through a scenario)."""

from __future__ import annotations

from typing import Annotated

import pytest
from pydantic import BaseModel, Field, ValidationError

from cohortsim.core.errors import _short_repr, format_loc, format_validation_error


class _Long:
    def __repr__(self) -> str:
        return "o" * 50


def test_the_short_repr_stops_at_three_levels_four_items_and_41_characters():
    r = _short_repr()
    assert r.repr([[[1]]]) == "[[[1]]]" and r.repr([[[[1]]]]) == "[[[[...]]]]"
    assert r.repr(list(range(4))) == "[0, 1, 2, 3]" and r.repr(list(range(5))) == "[0, 1, 2, 3, ...]"
    assert r.repr(tuple(range(4))) == "(0, 1, 2, 3)" and r.repr(tuple(range(5))) == "(0, 1, 2, 3, ...)"
    assert r.repr(set(range(4))) == "{0, 1, 2, 3}" and r.repr(set(range(5))) == "{0, 1, 2, 3, ...}"
    assert r.repr({i: i for i in range(4)}) == "{0: 0, 1: 1, 2: 2, 3: 3}"
    assert r.repr({i: i for i in range(5)}) == "{0: 0, 1: 1, 2: 2, 3: 3, ...}"
    assert r.repr("x" * 39) == "'" + "x" * 39 + "'"  # 41 characters with its quotes: whole
    assert r.repr("x" * 40) == "'" + "x" * 18 + "..." + "x" * 18 + "'"  # 42: cut to 41
    assert r.repr(10**40) == str(10**40)  # 41 digits
    assert r.repr(10**41) == "1" + "0" * 18 + "..." + "0" * 19
    assert r.repr(_Long()) == "o" * 19 + "..." + "o" * 19


class _M(BaseModel):
    xs: Annotated[list, Field(max_length=2)]
    name: Annotated[str, Field(max_length=2)] = "a"


def _lines(data: dict) -> list[str]:
    with pytest.raises(ValidationError) as err:
        _M.model_validate(data)
    return format_validation_error(err.value, data, _M)


def test_an_input_is_shown_only_when_it_prints_whole_in_40_characters():
    assert _lines({"xs": [1, 2, 3, 4]}) == ["xs: must have at most 2 items (got [1, 2, 3, 4])"]
    assert _lines({"xs": [1, 2, 3, 4, 5]}) == ["xs: must have at most 2 items"]  # cut: "[1, 2, 3, 4, ...]"
    assert _lines({"xs": [[[[1]]], 2, 3]}) == ["xs: must have at most 2 items"]  # cut: "[[[[...]]], 2, 3]"
    assert _lines({"xs": [], "name": "y" * 38}) == ["name: must have at most 2 characters (got '" + "y" * 38 + "')"]
    assert _lines({"xs": [], "name": "y" * 39}) == ["name: must have at most 2 characters"]  # 41 with quotes


def test_a_step_the_data_does_not_hold_ends_the_resolving():
    data = {"fleet": [{"id": "a"}], "area": {"x": 1}}
    assert format_loc(("fleet", 0, "id"), data) == "fleet.a.id"  # resolved: the member's id
    # a step under the list that is no index of it: the rest is named as without the data
    assert format_loc(("fleet", "function-after", 0, "id"), data) == "fleet[0].id"
    assert format_loc(("fleet", "extra", 0), data) == "fleet.extra[0]"
    assert format_loc(("area", "w", "waypoints", 0), data) == "area.w[0]"  # a key the data lacks
    assert format_loc(("fleet", 0, "id", "x"), data) == "fleet.a.id.x"  # below a plain value
