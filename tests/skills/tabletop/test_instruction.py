import pytest

from skills.tabletop.instruction import InstructionError, parse_instruction


@pytest.mark.parametrize(
    ("text", "moved", "target", "relation", "upside"),
    [
        ("put the banana into the basket", ("banana", None), ("basket", None), "in", False),
        ("Drop a banana inside the basket.", ("banana", None), ("basket", None), "in", False),
        ("stack the green cube onto the yellow cube", ("cube", "green"), ("cube", "yellow"), "on", False),
        ("place the green cube on top of the yellow cube", ("cube", "green"), ("cube", "yellow"), "on", False),
        ("put the blue cup upside down on the wooden box", ("cup", "blue"), ("box", "brown"), "on", True),
        ("set the blue cup on the wooden block inverted", ("cup", "blue"), ("box", "brown"), "on", True),
    ],
)
def test_instructions_and_paraphrases(text, moved, target, relation, upside):
    goal = parse_instruction(text)
    assert (goal.moved.noun, goal.moved.colour) == moved
    assert (goal.target.noun, goal.target.colour) == target
    assert goal.relation == relation
    assert goal.upside_down is upside


def test_an_unreadable_word_is_pointed_at():
    with pytest.raises(InstructionError) as info:
        parse_instruction("put the banana under the basket")
    message = str(info.value)
    assert "column 16" in message and "'under'" in message
    assert "\n                 ^" in message
