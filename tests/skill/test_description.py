"""Skill descriptions read from OWL: the common library's, and loader errors that say where."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from skills.common import ONTOLOGY as COMMON
from skiros.skill import ParameterUsage, SkillDescriptionError
from skiros.skill.conditions import (
    AllOf,
    HasPropertyCondition,
    Not,
    ParameterSpecifiedCondition,
    PropertyCondition,
    RelationCondition,
    TypeCondition,
)
from skiros.skill.description import load_description, load_descriptions, skill_classes
from skiros.world import Ontology
from skiros.world import namespaces as ns
from tests.skill.testskills import ONTOLOGY as TEST_SKILLS
from tests.skill.testskills import T

C = "http://skiros.dev/ontology/skills/common.owl#"
S = ns.SKIROS
B = "http://skiros.dev/ontology/tests/broken.owl#"


def line_of(path: Path, start: str) -> int:
    """The 1-based line of ``path`` that starts with ``start``."""
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if line.startswith(start):
            return number
    raise AssertionError(f"no line starts with {start!r}")


@pytest.fixture(scope="module")
def common() -> Ontology:
    return Ontology.load([COMMON, TEST_SKILLS])


# -- the common library ----------------------------------------------------------------------
def test_every_common_skill_is_found(common: Ontology) -> None:
    found = skill_classes(common)
    for name in ("Wait", "Log", "SetRelation", "ClearRelation", "WmPick", "WmPlace"):
        assert C + name in found
    assert S + "Skill" not in found
    assert set(load_descriptions(common)) == set(found)


def test_wait_has_an_optional_duration_with_a_default(common: Ontology) -> None:
    wait = load_description(common, C + "Wait")
    assert wait.name == "Wait"
    assert wait.label == "wait"
    assert "clock" in wait.comment
    assert wait.available_for_planning is False
    duration = wait.parameters["duration"]
    assert duration.type == ns.XSD + "double"
    assert duration.usage is ParameterUsage.OPTIONAL
    assert duration.default == 1.0 and isinstance(duration.default, float)
    assert not duration.is_element
    assert wait.conditions() == ()


def test_log_needs_its_message(common: Ontology) -> None:
    message = load_description(common, C + "Log").parameters["message"]
    assert (message.type, message.usage, message.default) == (ns.XSD + "string", ParameterUsage.REQUIRED, None)


def test_wm_pick_parameters_and_conditions(common: Ontology) -> None:
    pick = load_description(common, C + "WmPick")
    assert pick.available_for_planning is True
    assert list(pick.parameters) == ["gripper", "object", "location"]
    gripper, obj, location = pick.parameters.values()
    assert (gripper.type, gripper.usage) == (S + "Gripper", ParameterUsage.REQUIRED)
    assert (obj.type, obj.usage) == (S + "Part", ParameterUsage.INFERRED)
    assert (location.type, location.usage) == (S + "Container", ParameterUsage.INFERRED)
    assert gripper.is_element and gripper.iri == C + "WmPick_gripper"

    empty, at_location = pick.preconditions
    assert isinstance(empty, RelationCondition)
    assert (empty.subject, empty.relation, empty.object, empty.object_class, empty.holds) == (
        "gripper",
        S + "contain",
        None,
        S + "Part",
        False,
    )
    assert empty.label == "the gripper holds no part" and empty.iri == C + "WmPick_gripper_empty"
    assert isinstance(at_location, RelationCondition)
    assert (at_location.subject, at_location.object, at_location.holds) == ("location", "object", True)

    (exists,) = pick.holdconditions
    assert isinstance(exists, TypeCondition) and (exists.subject, exists.cls) == ("object", S + "Part")

    holding, left = pick.postconditions
    assert isinstance(holding, RelationCondition) and holding.holds
    assert isinstance(left, RelationCondition) and not left.holds
    assert pick.conditions() == (empty, at_location, exists, holding, left)


def test_description_knows_where_it_was_written(common: Ontology) -> None:
    place = load_description(common, C + "WmPlace")
    assert place.path is not None and Path(place.path).name == "common.owl"
    assert place.line == line_of(COMMON, "common:WmPlace a owl:Class")


def test_property_and_parameter_conditions(common: Ontology) -> None:
    red = load_description(common, T + "PickRed")
    _, is_red = red.preconditions
    assert isinstance(is_red, PropertyCondition)
    assert (is_red.subject, is_red.property, is_red.operator, is_red.values) == ("object", T + "paint", "=", ("red",))
    (given,) = load_description(common, T + "NeedsNote").preconditions
    assert isinstance(given, ParameterSpecifiedCondition) and given.subject == "note"


def test_composite_conditions_and_value_coercion(turtle: Callable[..., Path]) -> None:
    path = turtle(
        """
b:Heavy a owl:Class ; rdfs:subClassOf skiros:Skill ;
    skiros:hasParameter b:Heavy_object ;
    skiros:hasPreCondition b:Heavy_all , b:Heavy_not .
b:Heavy_object a owl:NamedIndividual, skiros:Parameter ;
    skiros:parameterName "object" ; skiros:parameterType skiros:Part .
b:Heavy_all a owl:NamedIndividual, skiros:AndCondition ;
    skiros:conditionOperand b:Heavy_mass , b:Heavy_sized .
b:Heavy_mass a owl:NamedIndividual, skiros:PropertyCondition ;
    skiros:conditionSubject b:Heavy_object ; skiros:conditionProperty skiros:mass ;
    skiros:conditionOperator ">=" ; skiros:conditionValue 2 .
b:Heavy_sized a owl:NamedIndividual, skiros:HasPropertyCondition ;
    skiros:conditionSubject b:Heavy_object ; skiros:conditionProperty skiros:sizeX .
b:Heavy_not a owl:NamedIndividual, skiros:NotCondition ;
    skiros:conditionOperand b:Heavy_is_box .
b:Heavy_is_box a owl:NamedIndividual, skiros:TypeCondition ;
    skiros:conditionSubject b:Heavy_object ; skiros:conditionClass skiros:Container .
"""
    )
    heavy = load_description(Ontology.load([path]), B + "Heavy")
    assert heavy.parameters["object"].usage is ParameterUsage.REQUIRED  # the default usage
    both, negated = heavy.preconditions
    assert isinstance(both, AllOf) and isinstance(negated, Not)
    mass, sized = both.operands
    assert isinstance(mass, PropertyCondition) and mass.values == (2.0,) and isinstance(mass.values[0], float)
    assert isinstance(sized, HasPropertyCondition) and sized.property == S + "sizeX"
    assert isinstance(negated.operand, TypeCondition)
    assert both.parameters() == ("object",)


def test_boolean_property_conditions_read_a_missing_value_as_false(turtle: Callable[..., Path]) -> None:
    """One semantics with the planner (closed world): the reader sets ``absent=False`` for boolean
    properties only."""
    path = turtle(
        """
b:Fill a owl:Class ; rdfs:subClassOf skiros:Skill ;
    skiros:hasParameter b:Fill_box ;
    skiros:hasPreCondition b:Fill_free , b:Fill_light .
b:Fill_box a owl:NamedIndividual, skiros:Parameter ;
    skiros:parameterName "box" ; skiros:parameterType skiros:Storage .
b:Fill_free a owl:NamedIndividual, skiros:PropertyCondition ;
    skiros:conditionSubject b:Fill_box ; skiros:conditionProperty skiros:occupied ;
    skiros:conditionOperator "=" ; skiros:conditionValue false .
b:Fill_light a owl:NamedIndividual, skiros:PropertyCondition ;
    skiros:conditionSubject b:Fill_box ; skiros:conditionProperty skiros:mass ;
    skiros:conditionOperator "<" ; skiros:conditionValue 5.0 .
"""
    )
    free, light = load_description(Ontology.load([path]), B + "Fill").preconditions
    assert isinstance(free, PropertyCondition) and free.absent is False and free.values == (False,)
    assert isinstance(light, PropertyCondition) and light.absent is None


# -- errors: file, line and name --------------------------------------------------------------
PICK = """
b:Pick a owl:Class ; rdfs:subClassOf skiros:Skill ;
    skiros:hasParameter b:Pick_gripper , b:Pick_object ;
    skiros:hasPreCondition b:Pick_cond .
b:Pick_gripper a owl:NamedIndividual, skiros:Parameter ;
    skiros:parameterName "gripper" ; skiros:parameterType {gripper_type} .
b:Pick_object a owl:NamedIndividual, skiros:Parameter ;
    skiros:parameterName "object" ; skiros:parameterType skiros:Part .
"""


def broken(turtle: Callable[..., Path], condition: str, gripper_type: str = "skiros:Gripper", extra: str = "") -> Path:
    return turtle(PICK.format(gripper_type=gripper_type) + condition + extra)


def load_error(path: Path, skill: str = B + "Pick") -> SkillDescriptionError:
    onto = Ontology.load([path])
    with pytest.raises(SkillDescriptionError) as info:
        load_description(onto, skill)
    return info.value


def assert_where(error: SkillDescriptionError, path: Path, start: str) -> None:
    assert error.path == str(path)
    assert error.line == line_of(path, start)
    assert str(error).startswith(f"{path}:{error.line}: skill b:Pick: ")


def test_condition_naming_an_unknown_property(turtle: Callable[..., Path]) -> None:
    path = broken(
        turtle,
        """b:Pick_cond a owl:NamedIndividual, skiros:RelationCondition ;
    skiros:conditionSubject b:Pick_gripper ; skiros:conditionRelation skiros:contian ;
    skiros:conditionObject b:Pick_object .
""",
    )
    error = load_error(path)
    assert_where(error, path, "b:Pick_cond")
    assert "b:Pick_cond names skiros:contian, which is not a known object property" in str(error)
    assert "did you mean skiros:contain?" in str(error)


def test_relation_condition_on_a_data_property(turtle: Callable[..., Path]) -> None:
    path = broken(
        turtle,
        """b:Pick_cond a owl:NamedIndividual, skiros:RelationCondition ;
    skiros:conditionSubject b:Pick_gripper ; skiros:conditionRelation skiros:mass ;
    skiros:conditionObject b:Pick_object .
""",
    )
    assert "skiros:mass, which is not a known object property" in str(load_error(path))


def test_parameter_of_an_unknown_class(turtle: Callable[..., Path]) -> None:
    path = broken(
        turtle,
        """b:Pick_cond a owl:NamedIndividual, skiros:ParameterSpecifiedCondition ;
    skiros:conditionSubject b:Pick_gripper .
""",
        gripper_type="skiros:Griper",
    )
    error = load_error(path)
    assert_where(error, path, "b:Pick_gripper")
    assert "parameter 'gripper' has the unknown type skiros:Griper (did you mean skiros:Gripper?)" in str(error)


def test_condition_naming_a_parameter_of_another_skill(turtle: Callable[..., Path]) -> None:
    path = broken(
        turtle,
        """b:Pick_cond a owl:NamedIndividual, skiros:TypeCondition ;
    skiros:conditionSubject b:Place_object ; skiros:conditionClass skiros:Part .
""",
        extra="""b:Place a owl:Class ; rdfs:subClassOf skiros:Skill ; skiros:hasParameter b:Place_object .
b:Place_object a owl:NamedIndividual, skiros:Parameter ;
    skiros:parameterName "object" ; skiros:parameterType skiros:Part .
""",
    )
    error = load_error(path)
    assert_where(error, path, "b:Pick_cond")
    assert "condition b:Pick_cond names b:Place_object, which is not a parameter of this skill" in str(error)


def test_unknown_operator(turtle: Callable[..., Path]) -> None:
    path = broken(
        turtle,
        """b:Pick_cond a owl:NamedIndividual, skiros:PropertyCondition ;
    skiros:conditionSubject b:Pick_object ; skiros:conditionProperty skiros:mass ;
    skiros:conditionOperator "=~" ; skiros:conditionValue 2.0 .
""",
    )
    error = load_error(path)
    assert_where(error, path, "b:Pick_cond")
    assert "has operator '=~' (use one of = != < > <= >= in)" in str(error)


def test_not_with_two_operands(turtle: Callable[..., Path]) -> None:
    path = broken(
        turtle,
        """b:Pick_cond a owl:NamedIndividual, skiros:NotCondition ;
    skiros:conditionOperand b:Pick_a , b:Pick_b .
b:Pick_a a owl:NamedIndividual, skiros:ParameterSpecifiedCondition ; skiros:conditionSubject b:Pick_object .
b:Pick_b a owl:NamedIndividual, skiros:ParameterSpecifiedCondition ; skiros:conditionSubject b:Pick_gripper .
""",
    )
    error = load_error(path)
    assert_where(error, path, "b:Pick_cond")
    assert "not condition b:Pick_cond needs exactly one conditionOperand" in str(error)


@pytest.mark.parametrize(
    ("condition", "message"),
    [
        (
            """b:Pick_cond a owl:NamedIndividual, skiros:AndCondition .""",
            "condition b:Pick_cond needs at least one conditionOperand",
        ),
        (
            """b:Pick_cond a owl:NamedIndividual, skiros:OrCondition ; skiros:conditionOperand b:Pick_cond .""",
            "condition b:Pick_cond contains itself (b:Pick_cond -> b:Pick_cond)",
        ),
        (
            """b:Pick_cond a owl:NamedIndividual, skiros:PropertyCondition ;
    skiros:conditionSubject b:Pick_object ; skiros:conditionProperty skiros:mass ;
    skiros:conditionOperator "=" ; skiros:conditionValue 1.0 , 2.0 .""",
            "has 2 values for operator '=', expected one",
        ),
        (
            """b:Pick_cond a owl:NamedIndividual, skiros:PropertyCondition ;
    skiros:conditionSubject b:Pick_object ; skiros:conditionProperty skiros:mass ;
    skiros:conditionOperator "<" ; skiros:conditionValue "heavy" .""",
            "compares skiros:mass (xsd:double) with a value of another type",
        ),
        (
            """b:Pick_cond a owl:NamedIndividual, skiros:TypeCondition ;
    skiros:conditionSubject b:Pick_object ; skiros:conditionClass skiros:Prat .""",
            "names the unknown class skiros:Prat (did you mean skiros:Part?)",
        ),
        (
            """b:Pick_cond a owl:NamedIndividual, skiros:RelationCondition ;
    skiros:conditionSubject b:Pick_gripper ; skiros:conditionRelation skiros:contain .""",
            "needs a conditionObject or a conditionObjectClass",
        ),
        (
            """b:Pick_cond a owl:NamedIndividual, skiros:Condition ; skiros:conditionSubject b:Pick_object .""",
            "has the unknown condition type skiros:Condition",
        ),
    ],
    ids=["empty-and", "cycle", "two-values", "value-type", "unknown-class", "no-object", "abstract-type"],
)
def test_more_broken_conditions(turtle: Callable[..., Path], condition: str, message: str) -> None:
    path = broken(turtle, condition + "\n")
    error = load_error(path)
    assert_where(error, path, "b:Pick_cond")
    assert message in str(error)


def test_unknown_usage_and_missing_name(turtle: Callable[..., Path]) -> None:
    path = turtle(
        """
b:Odd a owl:Class ; rdfs:subClassOf skiros:Skill ; skiros:hasParameter b:Odd_x .
b:Odd_x a owl:NamedIndividual, skiros:Parameter ;
    skiros:parameterName "x" ; skiros:parameterType xsd:double ; skiros:parameterUsage "sometimes" .
b:Nameless a owl:Class ; rdfs:subClassOf skiros:Skill ; skiros:hasParameter b:Nameless_x .
b:Nameless_x a owl:NamedIndividual, skiros:Parameter ; skiros:parameterType xsd:double .
"""
    )
    onto = Ontology.load([path])
    with pytest.raises(SkillDescriptionError, match="usage 'sometimes' \\(use required, optional or inferred\\)"):
        load_description(onto, B + "Odd")
    with pytest.raises(SkillDescriptionError, match="b:Nameless_x needs a skiros:parameterName") as info:
        load_description(onto, B + "Nameless")
    assert info.value.line == line_of(path, "b:Nameless_x")


def test_not_a_skill_class(common: Ontology) -> None:
    with pytest.raises(SkillDescriptionError, match="skiros:Part is not a subclass of skiros:Skill"):
        load_description(common, S + "Part")
