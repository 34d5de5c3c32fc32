"""Every condition type, true and false on the kitting lab; failure messages, element ids, candidates."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import pytest

from skiros.skill.conditions import (
    AllOf,
    AnyOf,
    Condition,
    ConditionCheck,
    HasPropertyCondition,
    Not,
    ParameterSpecifiedCondition,
    PropertyCondition,
    RelationCondition,
    SubjectCondition,
    TypeCondition,
    first_failure,
)
from skiros.world import WorldModel
from skiros.world import namespaces as ns

S = ns.SKIROS
LAB = "http://skiros.dev/scenes/kitting_lab#"
PALLET, GRIPPER, ALT1, ALT2, COMP, TABLE = (
    LAB + n for n in ("pallet", "gripper", "alternator_1", "alternator_2", "compartment_a", "table")
)


@pytest.fixture(scope="module")
def wm() -> WorldModel:
    """One kitting lab for the module: these tests only read it."""
    from tests.conftest import KITTING_LAB

    return WorldModel.from_scene(str(KITTING_LAB))


IN = RelationCondition("location", S + "contain", "object", label="the part is in the location")


def test_relation_holds(wm: WorldModel) -> None:
    check = IN.evaluate(wm, {"location": PALLET, "object": ALT1})
    assert check.holds and check.message == "" and check.condition is IN
    check = IN.evaluate(wm, {"location": COMP, "object": ALT1})
    assert not check.holds
    assert check.message == "expected :compartment_a skiros:contain :alternator_1"
    assert check.elements == (COMP, ALT1)


def test_relation_does_not_hold(wm: WorldModel) -> None:
    out = RelationCondition("location", S + "contain", "object", holds=False)
    assert out.evaluate(wm, {"location": COMP, "object": ALT1}).holds
    check = out.evaluate(wm, {"location": PALLET, "object": ALT1})
    assert not check.holds
    assert check.message == "expected not :pallet skiros:contain :alternator_1"
    assert check.elements == (PALLET, ALT1)


def test_relation_follows_sub_properties(wm: WorldModel) -> None:
    # the gripper is attached through skiros:hasA, a sub-property of frameParentOf
    tree = RelationCondition("parent", S + "frameParentOf", "child")
    assert tree.evaluate(wm, {"parent": LAB + "ur10", "child": GRIPPER}).holds


def test_existential_relation(wm: WorldModel) -> None:
    some_part = RelationCondition("c", S + "contain", object_class=S + "Part")
    assert some_part.evaluate(wm, {"c": PALLET}).holds
    check = some_part.evaluate(wm, {"c": COMP})
    assert not check.holds and check.message == ":compartment_a skiros:contain skiros:Part: found none"
    assert check.elements == (COMP,)

    empty = RelationCondition("g", S + "contain", object_class=S + "Part", holds=False)
    assert empty.evaluate(wm, {"g": GRIPPER}).holds
    check = empty.evaluate(wm, {"g": PALLET})
    assert not check.holds
    assert check.message.startswith(":pallet skiros:contain skiros:Part: expected none, found :alternator_1, ")
    assert check.elements[0] == PALLET and ALT1 in check.elements and LAB + "compressor_1" in check.elements


def test_unbound_parameter_fails_with_its_name(wm: WorldModel) -> None:
    check = IN.evaluate(wm, {"location": PALLET})
    assert not check.holds and check.message == "parameter 'object' has no value"
    assert not IN.evaluate(wm, {}).holds


@pytest.mark.parametrize(
    ("op", "value", "holds"),
    [
        ("=", 2.5, True),
        ("=", 3.0, False),
        ("!=", 3.0, True),
        ("<", 3.0, True),
        ("<", 2.5, False),
        (">", 2.0, True),
        (">", 2.5, False),
        ("<=", 2.5, True),
        ("<=", 2.0, False),
        (">=", 2.5, True),
        (">=", 3.0, False),
    ],
)
def test_property_compares(wm: WorldModel, op: str, value: float, holds: bool) -> None:
    mass = PropertyCondition("object", S + "mass", op, (value,))
    check = mass.evaluate(wm, {"object": ALT1})
    assert check.holds is holds
    if not holds:
        assert check.message == f":alternator_1 skiros:mass is 2.5, expected {op} {value!r}"
        assert check.elements == (ALT1,)


def test_property_in(wm: WorldModel) -> None:
    model = PropertyCondition("robot", S + "modelUri", "in", ("ur5.urdf", "ur10.urdf"))
    assert model.evaluate(wm, {"robot": LAB + "ur10"}).holds
    check = PropertyCondition("robot", S + "modelUri", "in", ("ur5.urdf",)).evaluate(wm, {"robot": LAB + "ur10"})
    assert not check.holds and "'ur10.urdf', expected in 'ur5.urdf'" in check.message


def test_property_missing_or_incomparable(wm: WorldModel) -> None:
    mass = PropertyCondition("object", S + "mass", ">", (1.0,))
    check = mass.evaluate(wm, {"object": GRIPPER})
    assert not check.holds and check.message == ":gripper has no skiros:mass" and check.elements == (GRIPPER,)
    odd = PropertyCondition("object", S + "mass", "<", ("heavy",))  # a str against a float: false, no crash
    assert not odd.evaluate(wm, {"object": ALT1}).holds


@pytest.mark.parametrize(
    ("operator", "value", "holds"), [("=", False, True), ("!=", True, True), ("=", True, False), ("!=", False, False)]
)
def test_a_boolean_the_world_does_not_state_reads_as_false_with_absent_false(
    wm: WorldModel, operator: str, value: bool, holds: bool
) -> None:
    """The closed world of the planner, at run time: the compartment states no skiros:occupied."""
    assert wm.property(COMP, S + "occupied") is None
    occupied = PropertyCondition("box", S + "occupied", operator, (value,), absent=False)
    check = occupied.evaluate(wm, {"box": COMP})
    assert check.holds is holds
    if not holds:
        assert check.message == (
            f":compartment_a skiros:occupied is False (not stated: a boolean the world does not state is false), "
            f"expected {operator} {value!r}"
        )
    open_world = PropertyCondition("box", S + "occupied", operator, (value,))  # absent=None: no value, false
    assert not open_world.evaluate(wm, {"box": COMP}).holds


def test_unknown_operator_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown operator '~'"):
        PropertyCondition("object", S + "mass", "~", (1.0,))


def test_has_property(wm: WorldModel) -> None:
    sized = HasPropertyCondition("x", S + "sizeX")
    assert sized.evaluate(wm, {"x": GRIPPER}).holds
    check = sized.evaluate(wm, {"x": LAB + "wrist_camera"})
    assert not check.holds and check.message == ":wrist_camera has no skiros:sizeX"
    assert check.elements == (LAB + "wrist_camera",)


def test_parameter_specified(wm: WorldModel) -> None:
    given = ParameterSpecifiedCondition("note")
    assert given.evaluate(wm, {"note": "hello"}).holds
    check = given.evaluate(wm, {"note": None})
    assert not check.holds and check.message == "parameter 'note' is not specified" and check.elements == ()
    assert not given.evaluate(wm, {}).holds


def test_type_is(wm: WorldModel) -> None:
    part = TypeCondition("x", S + "Part")
    assert part.evaluate(wm, {"x": ALT1}).holds  # kit:Alternator is a subclass
    check = part.evaluate(wm, {"x": TABLE})
    assert not check.holds and check.message == ":table is skiros:Table, expected a skiros:Part"
    assert check.elements == (TABLE,)
    gone = part.evaluate(wm, {"x": LAB + "no_such_thing"})
    assert not gone.holds and gone.message == ":no_such_thing is not an element, expected a skiros:Part"


def test_a_subject_condition_says_only_what_it_checks(wm: WorldModel) -> None:
    """A condition on one parameter implements the bound case; the base handles the unbound one."""

    @dataclass(frozen=True)
    class Labelled(SubjectCondition):
        text: str

        def _holds_for(self, wm: WorldModel, subject: Any, params: Mapping[str, Any]) -> bool:
            return wm.label(subject) == self.text

        def _explain_for(self, wm: WorldModel, subject: Any, params: Mapping[str, Any]) -> ConditionCheck:
            return self._fail(f"{wm.ns.compact(subject)} is labelled {wm.label(subject)!r}", subject)

    pallet = Labelled("x", wm.label(PALLET), label="x is the pallet")
    assert pallet.parameters() == ("x",) and pallet.describe() == "x is the pallet"
    assert pallet.evaluate(wm, {"x": PALLET}).holds and not pallet.is_true(wm, {"x": TABLE})
    check = pallet.evaluate(wm, {"x": TABLE})
    assert check.message == f":table is labelled {wm.label(TABLE)!r}" and check.elements == (TABLE,)
    assert pallet.evaluate(wm, {}).message == "parameter 'x' has no value"
    subject_conditions = (RelationCondition, PropertyCondition, HasPropertyCondition, ParameterSpecifiedCondition)
    assert all(issubclass(c, SubjectCondition) for c in (*subject_conditions, TypeCondition))


def test_all_of(wm: WorldModel) -> None:
    both = AllOf((TypeCondition("object", S + "Part"), IN))
    assert both.evaluate(wm, {"object": ALT1, "location": PALLET}).holds
    check = both.evaluate(wm, {"object": ALT1, "location": COMP})
    assert not check.holds and check.condition is both
    assert check.message == "expected :compartment_a skiros:contain :alternator_1"  # the failing operand's
    assert check.elements == (COMP, ALT1)
    assert both.parameters() == ("object", "location")


def test_any_of(wm: WorldModel) -> None:
    either = AnyOf((IN, TypeCondition("object", S + "Container")))
    assert either.evaluate(wm, {"object": ALT1, "location": PALLET}).holds
    check = either.evaluate(wm, {"object": ALT1, "location": COMP})
    assert not check.holds
    assert check.message == (
        "none holds: expected :compartment_a skiros:contain :alternator_1; "
        ":alternator_1 is kit:Alternator, expected a skiros:Container"
    )
    assert check.elements == (COMP, ALT1)


def test_not(wm: WorldModel) -> None:
    elsewhere = Not(IN)
    assert elsewhere.evaluate(wm, {"object": ALT1, "location": COMP}).holds
    check = elsewhere.evaluate(wm, {"object": ALT1, "location": PALLET})
    assert not check.holds
    assert check.message == "expected not: the part is in the location"
    assert check.elements == (PALLET, ALT1)
    assert Not(TypeCondition("x", S + "Part")).describe() == "not (x is a Part)"


def test_first_failure(wm: WorldModel) -> None:
    conditions = [TypeCondition("object", S + "Part"), IN, HasPropertyCondition("object", S + "sizeX")]
    assert first_failure(conditions, wm, {"object": ALT1, "location": PALLET}) is None
    failed = first_failure(conditions, wm, {"object": ALT1, "location": COMP})
    assert failed is not None and failed.condition is IN


def test_candidates(wm: WorldModel) -> None:
    # the object given the location, and the location given the object
    assert IN.candidates(wm, {"location": PALLET}, "object") == [
        ALT1,
        ALT2,
        LAB + "alternator_3",
        LAB + "compressor_1",
    ]
    assert IN.candidates(wm, {"object": ALT1}, "location") == [PALLET]
    assert IN.candidates(wm, {}, "object") is None  # nothing bound: no proposal
    # with a class as well: only related elements of that class
    camera = RelationCondition("robot", S + "hasA", "camera", object_class=S + "RGBDCamera")
    assert camera.evaluate(wm, {"robot": LAB + "robot", "camera": LAB + "camera_kit"}).holds
    check = camera.evaluate(wm, {"robot": LAB + "robot", "camera": LAB + "ur10"})
    assert not check.holds and check.message == "expected :robot skiros:hasA :ur10 (a skiros:RGBDCamera)"
    assert camera.candidates(wm, {"robot": LAB + "robot"}, "camera") == [
        LAB + "camera_left",
        LAB + "camera_right",
        LAB + "camera_kit",
    ]
    # a negated relation proposes nothing; a type proposes its instances
    assert RelationCondition("l", S + "contain", "o", holds=False).candidates(wm, {"l": PALLET}, "o") is None
    assert TypeCondition("x", kit("Alternator")).candidates(wm, {}, "x") == [ALT1, ALT2, LAB + "alternator_3"]
    assert TypeCondition("x", kit("Alternator")).candidates(wm, {}, "y") is None
    # AllOf proposes through its first operand that can
    both = AllOf((TypeCondition("object", S + "Part"), IN))
    assert both.candidates(wm, {"location": PALLET}, "object") == wm.instances_of(S + "Part")
    assert HasPropertyCondition("x", S + "mass").candidates(wm, {}, "x") is None


def kit(name: str) -> str:
    return "http://skiros.dev/ontology/kitting.owl#" + name


def test_a_condition_that_only_implements_evaluate(wm: WorldModel) -> None:
    class Never(Condition):
        """A plug-in condition written against the plain ``evaluate`` API."""

        def parameters(self) -> tuple[str, ...]:
            return ("x",)

        def evaluate(self, wm: WorldModel, params: Mapping[str, Any]) -> ConditionCheck:
            return ConditionCheck(False, self, "never")

    never = Never()
    assert not never.is_true(wm, {"x": 1})
    failed = first_failure([ParameterSpecifiedCondition("x"), never], wm, {"x": 1})
    assert failed is not None and failed.message == "never"
    assert not AllOf((never,)).evaluate(wm, {"x": 1}).holds


def test_is_true_agrees_with_evaluate(wm: WorldModel) -> None:
    params = {"object": ALT1, "location": PALLET, "x": TABLE, "note": None}
    conditions = [
        IN,
        Not(IN),
        RelationCondition("location", S + "contain", object_class=S + "Part", holds=False),
        PropertyCondition("object", S + "mass", "<", (2.0,)),
        HasPropertyCondition("x", S + "mass"),
        ParameterSpecifiedCondition("note"),
        TypeCondition("x", S + "Table"),
        AnyOf((TypeCondition("x", S + "Part"), IN)),
        AllOf((IN, TypeCondition("x", S + "Part"))),
    ]
    for condition in conditions:
        check = condition.evaluate(wm, params)
        assert check.holds is condition.is_true(wm, params), condition
        assert (check.message == "") is check.holds, condition
