"""``format_validation_error`` branch by branch, on errors pydantic itself raises for small
models: union tags (unknown, missing, not a string, long), model checks, keys, recursion,
and kinds it has no message of its own for."""

from __future__ import annotations

from typing import Annotated, Literal

import pytest
from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from cohortsim.core.errors import _discriminator, format_validation_error


class Walk(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["waypoints"]
    speed: float = Field(1.0, gt=0)


class Stay(BaseModel):
    kind: Literal["static"]


Motion = Annotated[Walk | Stay, Field(discriminator="kind")]


class Robot(BaseModel):
    model_config = ConfigDict(extra="forbid")
    motion: Motion
    tags: dict[str, int] = {}
    n: int = 0
    child: Robot | None = None

    @model_validator(mode="after")
    def _not_thirteen(self) -> Robot:
        if self.n == 13:
            raise ValueError("Thirteen robots is unlucky")
        return self


def lines(model, data) -> list[str]:
    with pytest.raises(ValidationError) as info:
        (TypeAdapter(model).validate_python if model is Motion else model.model_validate)(data)
    return format_validation_error(info.value, data)


def test_an_unknown_tag_is_named_with_the_field_that_carries_it():
    assert lines(Robot, {"motion": {"kind": "fly"}}) == [
        "motion.kind: unknown kind 'fly' (expected one of 'waypoints', 'static')"]
    assert lines(Motion, {"kind": "fly"}) == ["kind: unknown kind 'fly' (expected one of 'waypoints', 'static')"]


def test_an_unknown_tag_is_shown_as_written_even_when_not_a_string():
    """pydantic's context holds the tag as text ('5'); the message shows the input's 5."""
    assert lines(Robot, {"motion": {"kind": 5}}) == [
        "motion.kind: unknown kind 5 (expected one of 'waypoints', 'static')"]


@pytest.mark.parametrize(("tag", "shown"), [
    ("w" * 38, "'" + "w" * 38 + "'"),  # 40 characters with the quotes: shown whole
    ("w" * 39, "'" + "w" * 36 + "..."),  # 41: cut to 37 and an ellipsis
])
def test_a_long_tag_is_cut_at_forty_characters(tag, shown):
    assert lines(Robot, {"motion": {"kind": tag}}) == [
        f"motion.kind: unknown kind {shown} (expected one of 'waypoints', 'static')"]


def test_a_missing_tag_is_a_missing_field_at_the_tags_path():
    assert lines(Robot, {"motion": {"speed": 2}}) == ["motion.kind: required field is missing"]
    assert lines(Motion, {"speed": 2}) == ["kind: required field is missing"]


def test_a_model_check_gives_its_own_words_without_the_input():
    assert lines(Robot, {"motion": {"kind": "static"}, "n": 13}) == [
        "(top level): thirteen robots is unlucky"]


def test_bounds_types_and_keys_have_fixed_messages_and_show_the_input():
    assert lines(Robot, {"motion": {"kind": "waypoints", "speed": -1}}) == [
        "motion.speed: must be > 0 (got -1)"]
    assert lines(Robot, {"motion": {"kind": "static"}, "n": "many"}) == ["n: must be an integer (got 'many')"]
    assert lines(Robot, {"motion": {"kind": "waypoints", "wings": 2}}) == ["motion.wings: unknown key"]
    assert lines(Robot, {"motion": {"kind": "static"}, "tags": {5: 1}}) == [
        "tags.5: key must be a string (got 5)"]
    long = "x" * 60
    assert lines(Robot, {"motion": {"kind": "static"}, "n": long}) == ["n: must be an integer"]


def test_a_recursive_mapping_is_named_without_printing_it():
    data: dict = {"motion": {"kind": "static"}}
    data["child"] = data
    assert lines(Robot, data) == ["child: refers to itself (recursive YAML alias)"]


def test_kinds_without_a_message_of_ours_keep_pydantics_in_lower_case():
    exc = ValidationError.from_exception_data("X", [
        {"type": PydanticCustomError("odd", "Something Odd happened"), "loc": ("a", 0), "input": 3},
        {"type": PydanticCustomError("value_error", "Value error, Bad Thing"), "loc": ("b",), "input": 4},
    ])
    assert format_validation_error(exc) == ["a[0]: something Odd happened (got 3)", "b: bad Thing"]


def test_the_discriminator_defaults_to_kind_and_loses_its_quotes():
    assert _discriminator({}) == "kind"
    assert _discriminator({"discriminator": "'type'"}) == "type"
    assert _discriminator({"discriminator": '"mode"'}) == "mode"


class Node(BaseModel):
    c: Node | None = None


def test_the_input_is_shown_up_to_forty_characters_but_never_when_it_contains_itself():
    assert lines(Robot, {"motion": {"kind": "static"}, "n": "y" * 38}) == [
        f"n: must be an integer (got '{'y' * 38}')"]  # 40 characters with the quotes
    assert lines(Robot, {"motion": {"kind": "static"}, "n": "y" * 39}) == ["n: must be an integer"]
    loop: dict = {}
    loop["c"] = loop  # its repr, "{'c': {...}}", is short
    assert lines(Node, loop) == ["c: refers to itself (recursive YAML alias)"]


def test_a_tag_error_on_an_input_that_is_no_mapping_takes_the_tag_from_the_context():
    exc = ValidationError.from_exception_data("X", [{
        "type": "union_tag_invalid", "loc": ("motion",), "input": "kind of",
        "ctx": {"discriminator": "'kind'", "tag": "fly", "expected_tags": "'a', 'b'"}}])
    assert format_validation_error(exc) == ["motion.kind: unknown kind 'fly' (expected one of 'a', 'b')"]


def test_an_error_that_reuses_a_known_kind_without_its_context_keeps_its_own_words():
    exc = ValidationError.from_exception_data("X", [
        {"type": PydanticCustomError("greater_than", "Too big for {what}", {"what": "x"}), "loc": ("a",), "input": 0}])
    assert format_validation_error(exc) == ["a: Too big for x (got 0)"]


def test_lengths_are_counted_in_words_one_character_or_many():
    from cohortsim.core.errors import _chars, _did_you_mean

    assert (_chars(1), _chars(2), _chars(0)) == ("1 character", "2 characters", "0 characters")
    assert _did_you_mean((), Robot) == ""  # an unknown key of the top level has no parent


def test_a_member_is_named_by_a_plain_id_unless_it_reads_as_an_index():
    from cohortsim.core.errors import member

    assert [member([{"id": i}], 0) for i in ("-1", "7", "X5", "a-1")] == ["[0]", "[0]", ".X5", ".a-1"]
    assert member([{"id": "a"}, {"id": "a"}], 1) == "[1]"  # not unique
    assert member([{"name": "clip"}], 0, first=True) == "clip"
