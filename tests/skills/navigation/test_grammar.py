"""The command language: Table 3's commands and the structured form parse to the same structure;
words outside the grammar are errors that point at them."""

from __future__ import annotations

import pytest

from skills.navigation.grammar import CommandError, parse_command

TABLE_3 = [
    "Navigate covertly to the back of the building that is to the right of the car.",
    "Navigate to a traffic barrel that is behind the robot.",
    "Navigate quickly to the left of the gas pump.",
    "Navigate quickly to a car that is near the fire hydrant.",
    "Navigate covertly to the building that is to the left of the fire hydrant.",
    "Navigate covertly to the left of the building that is behind the fire hydrant and to the right of the fire hydrant.",
    "Stay to the right of the car; navigate quickly to a traffic barrel that is behind the car.",
    "Stay around the traffic barrel; navigate quickly to the building that is to the left of the traffic barrel.",
    "Keep to the right of the traffic barrel; navigate quickly to the right of the building that is near the traffic barrel.",
]


@pytest.mark.parametrize("text", TABLE_3)
def test_table_3_round_trips(text: str) -> None:
    command = parse_command(text)
    assert parse_command(command.describe()) == command
    assert parse_command(text.upper()) == command


def test_the_parts_of_example_1() -> None:
    c = parse_command("Stay to the right of the car; navigate quickly to a traffic barrel that is behind the car.")
    assert c.mode == "quickly"
    assert [(r.relation, r.landmark.label) for r in c.action_constraints] == [("right_of", "car")]
    assert c.goal.region is None and c.goal.target.label == "traffic_barrel" and not c.goal.target.definite
    assert [(r.relation, r.landmark.label) for r in c.goal.target.constraints] == [("behind", "car")]


def test_structured_form_equals_english() -> None:
    english = parse_command(
        "Stay to the left of the building; navigate quickly to a traffic barrel that is behind the building."
    )
    structured = parse_command(
        "navigate(mode: quickly; action-constraint: left-of(building); goal: traffic-barrel; goal-constraint: behind(building))"
    )
    assert structured == english


def test_nested_constraints_and_or() -> None:
    c = parse_command("Navigate to a car that is near the fire hydrant or behind the building.")
    assert c.goal.target.op == "or" and len(c.goal.target.constraints) == 2
    nested = parse_command("Navigate to the back of the building that is near a car that is behind the robot.")
    inner = nested.goal.target.constraints[0].landmark
    assert nested.goal.region == "back" and inner.label == "car" and inner.constraints[0].landmark.label == "robot"


@pytest.mark.parametrize(
    ("text", "word"),
    [
        ("Navigate slowly to the car", "slowly"),
        ("Fly to the car", "Fly"),
        ("Navigate to the car that is under the car", "under"),
    ],
)
def test_errors_point_at_the_word(text: str, word: str) -> None:
    with pytest.raises(CommandError) as info:
        parse_command(text)
    assert f"'{word}'" in str(info.value) and "column" in str(info.value)
    assert info.value.column == text.index(word) + 1


def test_a_command_that_stops_early() -> None:
    with pytest.raises(CommandError, match="ends too early"):
        parse_command("Navigate to the")
