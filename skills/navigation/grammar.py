"""The command language (seed 001 §3, Example 1, Table 3): free-form English and the structured TBS form.

Both forms parse (lark, LALR) into one :class:`Command`: the action (``navigate``), a mode
(``quickly``, ``covertly``), action constraints (stay / keep to the left / right of X, around X)
and a goal — an object (``a traffic barrel``) or a region of one (``the back of the building``) —
with nested goal constraints joined by ``and`` / ``or`` (``that is behind the building that is near
the car``)::

    Stay to the right of the car; navigate quickly to a traffic barrel that is behind the car.
    navigate(mode: quickly; action-constraint: right-of(car); goal: traffic-barrel; goal-constraint: behind(car))

A command outside the grammar raises :class:`CommandError` naming the column and the word.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from typing import Any

from lark import Lark, Token, Transformer, UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from skiros.skill.errors import SkillError

#: object labels of the language (the robot is a landmark too)
OBJECTS = ("building", "car", "traffic_barrel", "fire_hydrant", "gas_pump", "robot")
RELATIONS = ("left_of", "right_of", "behind", "in_front_of", "near", "around")
REGIONS = ("back", "front", "left", "right")

_GRAMMAR = r"""
start: free | structured

// --- free-form English (Table 3) ---
free: (stay_clause ";")* navigate_clause "."?
stay_clause: STAY action_rel (CONJ action_rel)*
action_rel: direction object_phrase         -> side_constraint
          | "around" object_phrase          -> around_constraint
navigate_clause: NAVIGATE MODE? "to" target
target: DET DIRECTION "of" object_phrase    -> region_target
      | object_phrase                       -> object_target
object_phrase: DET noun ("that" "is" goal_constraints)?
goal_constraints: goal_rel (CONJ goal_rel)*
goal_rel: relation object_phrase
relation: direction                         -> rel_direction
        | "in" DIRECTION "of"               -> rel_direction
        | "behind"                          -> rel_behind
        | "near"                            -> rel_near
direction: "to" DET DIRECTION "of" | DIRECTION "of"
noun: "building" -> building
    | "car" -> car
    | "traffic" "barrel" -> traffic_barrel
    | "fire" "hydrant" -> fire_hydrant
    | "gas" "pump" -> gas_pump
    | "robot" -> robot

// --- structured TBS (Example 1) ---
structured: "navigate" "(" field (";" field)* ")"
field: "mode" ":" MODE                              -> f_mode
     | "action-constraint" ":" s_rel                -> f_action
     | "goal" ":" s_goal                            -> f_goal
     | "goal-constraint" ":" s_constraints          -> f_goal_constraint
s_goal: S_REGION "(" s_obj ")"                      -> s_region
      | s_obj                                       -> s_object
s_obj: S_NOUN ("[" s_constraints "]")?
s_constraints: s_rel (CONJ s_rel)*
s_rel: S_RELATION "(" s_obj ")"

STAY: "stay" | "keep"
NAVIGATE: "navigate"
MODE: "quickly" | "covertly"
DIRECTION: "back" | "front" | "left" | "right"
DET: "a" | "an" | "the"
CONJ: "and" | "or"
S_NOUN: "building" | "car" | "traffic-barrel" | "fire-hydrant" | "gas-pump" | "robot"
S_RELATION: "left-of" | "right-of" | "behind" | "in-front-of" | "near" | "around"
S_REGION: "back-of" | "front-of" | "left-of" | "right-of"

%import common.WS
%ignore WS
%ignore ","
"""


class CommandError(SkillError):
    """A command outside the grammar: the message says where (column) and which word."""

    def __init__(self, message: str, text: str, column: int | None = None) -> None:
        super().__init__(message)
        self.text = text
        self.column = column


@dataclass(frozen=True)
class ObjectRef:
    """An object symbol: its label (:data:`OBJECTS`), whether it was definite (``the``), and the
    constraints it must satisfy (joined by ``op``)."""

    label: str
    definite: bool = True
    constraints: tuple[Relation, ...] = ()
    op: str = "and"


@dataclass(frozen=True)
class Relation:
    """A spatial relation (:data:`RELATIONS`) to a landmark object."""

    relation: str
    landmark: ObjectRef


@dataclass(frozen=True)
class Goal:
    """Go to an object, or to a region (:data:`REGIONS`) of it."""

    target: ObjectRef
    region: str | None = None


@dataclass(frozen=True)
class Command:
    action: str
    goal: Goal
    mode: str | None = None
    action_constraints: tuple[Relation, ...] = ()

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @staticmethod
    def from_json(text: str) -> Command:
        return _command(json.loads(text))

    def describe(self) -> str:
        """The command in the free-form English of Table 3."""
        parts = [f"{_stay(r)}" for r in self.action_constraints]
        target = _phrase(self.goal.target)
        if self.goal.region is not None:
            target = f"the {self.goal.region} of {target}"
        nav = "navigate" + (f" {self.mode}" if self.mode else "") + f" to {target}"
        return "; ".join([*parts, nav]).capitalize() + "."


def _stay(r: Relation) -> str:
    if r.relation == "around":
        return f"stay around {_phrase(r.landmark)}"
    return f"stay to the {r.relation.split('_')[0]} of {_phrase(r.landmark)}"


_WORDS = {
    "left_of": "to the left of",
    "right_of": "to the right of",
    "behind": "behind",
    "in_front_of": "in front of",
    "near": "near",
}


def _phrase(o: ObjectRef) -> str:
    det = "the" if o.definite else ("an" if o.label[0] in "aeiou" else "a")
    text = f"{det} {o.label.replace('_', ' ')}"
    if o.constraints:
        text += " that is " + f" {o.op} ".join(f"{_WORDS[r.relation]} {_phrase(r.landmark)}" for r in o.constraints)
    return text


def _object(d: dict[str, Any]) -> ObjectRef:
    return ObjectRef(d["label"], d["definite"], tuple(_relation(r) for r in d["constraints"]), d["op"])


def _relation(d: dict[str, Any]) -> Relation:
    return Relation(d["relation"], _object(d["landmark"]))


def _command(d: dict[str, Any]) -> Command:
    goal = Goal(_object(d["goal"]["target"]), d["goal"]["region"])
    return Command(d["action"], goal, d["mode"], tuple(_relation(r) for r in d["action_constraints"]))


class _ToCommand(Transformer):
    # -- free form --
    def building(self, _: list[Any]) -> str:
        return "building"

    def car(self, _: list[Any]) -> str:
        return "car"

    def traffic_barrel(self, _: list[Any]) -> str:
        return "traffic_barrel"

    def fire_hydrant(self, _: list[Any]) -> str:
        return "fire_hydrant"

    def gas_pump(self, _: list[Any]) -> str:
        return "gas_pump"

    def robot(self, _: list[Any]) -> str:
        return "robot"

    def direction(self, items: list[Token]) -> str:
        if len(items) > 1 and str(items[0]).lower() != "the":
            raise ValueError(f"'to {items[0]} {items[1]} of': say 'to the {items[1]} of'")
        return str(items[-1]).lower()

    def rel_direction(self, items: list[Any]) -> str:
        word = str(items[0]).lower()
        return {"left": "left_of", "right": "right_of", "back": "behind", "front": "in_front_of"}[word]

    def rel_behind(self, _: list[Any]) -> str:
        return "behind"

    def rel_near(self, _: list[Any]) -> str:
        return "near"

    def goal_rel(self, items: list[Any]) -> Relation:
        return Relation(items[0], items[1])

    def goal_constraints(self, items: list[Any]) -> tuple[str, tuple[Relation, ...]]:
        rels = tuple(i for i in items if isinstance(i, Relation))
        ops = {str(i).lower() for i in items if isinstance(i, Token)}
        if len(ops) > 1:
            raise ValueError("mixing 'and' and 'or' in one list of constraints is ambiguous: nest them instead")
        return (ops.pop() if ops else "and"), rels

    def object_phrase(self, items: list[Any]) -> ObjectRef:
        det, label = str(items[0]).lower(), items[1]
        op, rels = items[2] if len(items) > 2 else ("and", ())
        return ObjectRef(label, det == "the", rels, op)

    def side_constraint(self, items: list[Any]) -> Relation:
        if items[0] not in ("left", "right"):
            raise ValueError(
                f"an action constraint keeps to the left or the right of a landmark, not to its {items[0]}"
            )
        return Relation(f"{items[0]}_of", items[1])

    def around_constraint(self, items: list[Any]) -> Relation:
        return Relation("around", items[0])

    def stay_clause(self, items: list[Any]) -> list[Relation]:
        if any(isinstance(i, Token) and i.type == "CONJ" and i.lower() == "or" for i in items):
            raise ValueError("action constraints are joined by 'and' (a path keeps all of them)")
        return [i for i in items if isinstance(i, Relation)]

    def region_target(self, items: list[Any]) -> Goal:
        if str(items[0]).lower() != "the":
            raise ValueError(f"'{items[0]} {items[1]} of': say 'the {items[1]} of'")
        return Goal(items[2], str(items[1]).lower())

    def object_target(self, items: list[Any]) -> Goal:
        return Goal(items[0])

    def navigate_clause(self, items: list[Any]) -> tuple[str | None, Goal]:
        mode = next((str(i).lower() for i in items if isinstance(i, Token) and i.type == "MODE"), None)
        return mode, items[-1]

    def free(self, items: list[Any]) -> Command:
        constraints = tuple(r for group in items[:-1] for r in group)
        mode, goal = items[-1]
        return Command("navigate", goal, mode, constraints)

    # -- structured --
    def s_obj(self, items: list[Any]) -> ObjectRef:
        label = str(items[0]).replace("-", "_")
        op, rels = items[1] if len(items) > 1 else ("and", ())
        return ObjectRef(label, label in ("building", "robot"), rels, op)

    def s_rel(self, items: list[Any]) -> Relation:
        return Relation(str(items[0]).replace("-", "_"), items[1])

    def s_constraints(self, items: list[Any]) -> tuple[str, tuple[Relation, ...]]:
        return self.goal_constraints(items)

    def s_region(self, items: list[Any]) -> Goal:
        return Goal(items[1], str(items[0]).split("-")[0])

    def s_object(self, items: list[Any]) -> Goal:
        return Goal(items[0])

    def f_mode(self, items: list[Any]) -> tuple[str, Any]:
        return "mode", str(items[0])

    def f_action(self, items: list[Any]) -> tuple[str, Any]:
        return "action", items[0]

    def f_goal(self, items: list[Any]) -> tuple[str, Any]:
        return "goal", items[0]

    def f_goal_constraint(self, items: list[Any]) -> tuple[str, Any]:
        return "goal_constraint", items[0]

    def structured(self, items: list[tuple[str, Any]]) -> Command:
        mode, goal, actions, extra = None, None, [], None
        for key, value in items:
            if key == "mode":
                mode = value
            elif key == "action":
                actions.append(value)
            elif key == "goal":
                goal = value
            else:
                extra = value
        if goal is None:
            raise ValueError("a structured command needs a 'goal:' field")
        if extra is not None:
            op, rels = extra
            target = goal.target
            goal = Goal(ObjectRef(target.label, target.definite, target.constraints + rels, op), goal.region)
        return Command("navigate", goal, mode, tuple(actions))

    def start(self, items: list[Command]) -> Command:
        return items[0]


_PARSER = Lark(_GRAMMAR, parser="lalr", maybe_placeholders=False, g_regex_flags=0)


def parse_command(text: str) -> Command:
    """The :class:`Command` of ``text`` (case-insensitive); :class:`CommandError` pointing at the
    first word the grammar cannot take."""
    source = " ".join(str(text).split())
    lowered = source.lower()
    if not lowered:
        raise CommandError("empty command", source, 0)
    try:
        tree = _PARSER.parse(lowered)
    except UnexpectedInput as exc:
        column = getattr(exc, "column", None)
        pos = getattr(exc, "pos_in_stream", None)
        token = getattr(exc, "token", None)
        at_end = token is not None and getattr(token, "type", "") == "$END"
        if isinstance(exc, UnexpectedEOF) or at_end or pos is None or pos < 0 or pos >= len(source):
            raise CommandError(
                f"the command ends too early: '{source}' (after the last word something is missing)",
                source,
                len(source),
            ) from None
        word = source[pos:].split(" ", 1)[0]
        expected = ""
        if isinstance(exc, UnexpectedToken):
            names = sorted({_readable(t) for t in exc.expected})[:8]
            expected = f" (expected {', '.join(names)})"
        elif isinstance(exc, UnexpectedCharacters):
            expected = " (a word the command language does not know)"
        raise CommandError(
            f"column {column}: unexpected word '{word}'{expected} in '{source}'", source, column
        ) from None
    try:
        return _ToCommand().transform(tree)
    except Exception as exc:  # lark wraps errors raised in the transformer
        cause = exc.__context__ if exc.__context__ is not None else exc
        raise CommandError(f"{cause} in '{source}'", source) from None


def _readable(terminal: str) -> str:
    if terminal == "$END":
        return "the end"
    pattern = _PARSER.get_terminal(terminal).pattern
    value = getattr(pattern, "value", terminal)
    return f"'{value}'" if pattern.type == "str" else terminal.lower()


__all__ = [
    "OBJECTS",
    "REGIONS",
    "RELATIONS",
    "Command",
    "CommandError",
    "Goal",
    "ObjectRef",
    "Relation",
    "parse_command",
]
