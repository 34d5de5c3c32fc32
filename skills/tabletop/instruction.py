"""The tabletop instructions and their paraphrases, parsed with a grammar (lark).

The thesis asks GPT-4o which objects an instruction involves (the one to move, the one it goes
into or onto) and in which orientation. Nothing may download a language model here, so a
grammar does it: it accepts the three instructions of the experiment and their paraphrases
("put/place/drop/move/stack/set", "into/in/inside/onto/on/on top of", "upside down/inverted/
with its opening down", colours, "the/a"), and maps them to a :class:`Goal`. That is fair for the
experiment — the thesis' instructions are fixed, and a language model answers them right — and
a command outside the grammar is refused with an error that points at the first word it could
not read, instead of being guessed at.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from lark import Lark, Token, Transformer, UnexpectedInput

from skiros.core.errors import SkirosError

GRAMMAR = r"""
start: verb object relation object orientation? "."?
     | verb object orientation relation object "."?
verb: VERB
object: DET? COLOUR? NOUN
relation: INTO | ONTO
orientation: UPSIDE
VERB: /put|place|drop|move|stack|set/i
DET: /the|a|an/i
COLOUR: /green|yellow|blue|red|brown|wooden/i
NOUN: /bananas?|baskets?|cubes?|cups?|box(es)?|blocks?/i
INTO: /into|inside( of)?|in/i
ONTO: /on top of|onto|on/i
UPSIDE: /upside[ -]down|inverted|with its opening (down|downwards)/i
%import common.WS
%ignore WS
"""

_PARSER = Lark(GRAMMAR, parser="lalr")
_NOUNS = {"banana": "banana", "basket": "basket", "cube": "cube", "cup": "cup", "box": "box", "block": "box"}


class InstructionError(SkirosError, ValueError):
    """An instruction the grammar cannot read; the message points at the word."""


@dataclass(frozen=True)
class ObjectRef:
    """A noun and its colour (None when the instruction names none)."""

    noun: str
    colour: str | None


@dataclass(frozen=True)
class Goal:
    """What an instruction asks: move ``moved`` in or on ``target``, perhaps upside down."""

    moved: ObjectRef
    target: ObjectRef
    relation: str  # "in" or "on"
    upside_down: bool = False


class _ToGoal(Transformer[Token, Goal]):
    def object(self, items: list[Token]) -> ObjectRef:
        colour = next((str(t).lower() for t in items if t.type == "COLOUR"), None)
        noun = next(str(t).lower() for t in items if t.type == "NOUN")
        noun = noun[:-2] if noun.endswith("es") and noun.startswith("box") else noun.rstrip("s")
        return ObjectRef(_NOUNS[noun], "brown" if colour == "wooden" else colour)

    def relation(self, items: list[Token]) -> str:
        return "in" if items[0].type == "INTO" else "on"

    def orientation(self, items: list[Token]) -> bool:
        return True

    def verb(self, items: list[Token]) -> str:
        return str(items[0]).lower()

    def start(self, items: list[Any]) -> Goal:
        objects = [i for i in items if isinstance(i, ObjectRef)]
        relation = next(i for i in items if isinstance(i, str) and i in ("in", "on"))
        upside = any(i is True for i in items)
        return Goal(objects[0], objects[1], relation, upside)


def parse_instruction(text: str) -> Goal:
    """The goal of an instruction; :class:`InstructionError` says where it stops making sense."""
    try:
        tree = _PARSER.parse(text.strip())
    except UnexpectedInput as exc:
        column = getattr(exc, "column", 0) or 0
        start = max(0, column - 1)
        word = text.strip()[start:].split(" ")[0] or "(the end)"
        marker = " " * start + "^"
        raise InstructionError(
            f"cannot read the instruction at column {column}, '{word}':\n  {text.strip()}\n  {marker}\n"
            "(say e.g. 'put the banana into the basket', 'stack the green cube onto the yellow cube', "
            "'put the blue cup upside down on the wooden box')"
        ) from None
    return _ToGoal().transform(tree)


__all__ = ["Goal", "InstructionError", "ObjectRef", "parse_instruction"]
