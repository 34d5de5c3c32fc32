"""The error hierarchy: one root, a base per layer, the mix-ins callers rely on."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

import skiros
import skiros.core
from skills.common import motion as common_motion
from skiros.core.errors import SkirosError
from skiros.device import DeviceError
from skiros.primitive import PrimitiveError
from skiros.skill import SkillDescriptionError, SkillError, TreeError
from skiros.task import TaskError, TaskFileError, TraceError
from skiros.task.planning.goal import GoalError
from skiros.task.planning.planner import PlannerCrashed, PlannerError, PlannerMissing
from skiros.world import (
    CycleError,
    ParseError,
    PoseError,
    QueryError,
    SanityCheckError,
    UnknownElementError,
    UnknownNameError,
    WorldModel,
    WorldModelError,
)

#: modules of skiros whose errors need not be SkirosErrors (none)
NOT_FRAMEWORK: tuple[str, ...] = ()


def framework_exceptions() -> list[type[BaseException]]:
    """Every exception class defined in a module of ``skiros``."""
    found: dict[str, type[BaseException]] = {}
    for info in pkgutil.walk_packages(skiros.__path__, "skiros."):
        if info.name.startswith(NOT_FRAMEWORK) or info.name.endswith(".__main__"):
            continue
        module = importlib.import_module(info.name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, BaseException) and cls.__module__ == info.name:
                found[f"{cls.__module__}.{cls.__qualname__}"] = cls
    return list(found.values())


def test_every_framework_error_is_a_skiros_error() -> None:
    errors = framework_exceptions()
    assert len(errors) >= 20  # the walk found the layers' errors, not nothing
    assert [e for e in errors if not issubclass(e, SkirosError)] == []


@pytest.mark.parametrize(
    ("base", "errors"),
    [
        (
            WorldModelError,
            [ParseError, UnknownNameError, UnknownElementError, SanityCheckError, CycleError, QueryError],
        ),
        (WorldModelError, [PoseError]),
        (SkillError, [SkillDescriptionError, TreeError]),
        (TaskError, [TaskFileError, GoalError, PlannerError, PlannerMissing, PlannerCrashed, TraceError]),
    ],
)
def test_each_layer_has_its_base(base: type[SkirosError], errors: list[type[SkirosError]]) -> None:
    assert issubclass(base, SkirosError)
    assert all(issubclass(e, base) for e in errors)


def test_one_root_re_exported() -> None:
    assert skiros.SkirosError is skiros.core.SkirosError is SkirosError
    assert not issubclass(SkillError, WorldModelError) and not issubclass(TaskError, WorldModelError)


def test_mix_ins_callers_catch() -> None:
    assert issubclass(UnknownNameError, KeyError) and issubclass(UnknownElementError, KeyError)
    assert issubclass(PoseError, ValueError)
    assert issubclass(DeviceError, LookupError) and issubclass(PrimitiveError, LookupError)


def test_one_primitive_error() -> None:
    assert common_motion.PrimitiveError is PrimitiveError


def test_location_is_kept() -> None:
    task = TaskFileError("unknown key", "tasks/x.yaml", 7, "sequence[1]")
    assert (task.path, task.line, task.key, str(task)) == (
        "tasks/x.yaml",
        7,
        "sequence[1]",
        "tasks/x.yaml:7: unknown key",
    )
    parse = ParseError("bad token", "scene.ttl", 3, 5)
    assert (parse.line, parse.column, str(parse)) == (3, 5, "scene.ttl:3:5: bad token")
    assert str(TraceError("not JSON", "t.jsonl", 2)) == "t.jsonl:2: not JSON"


def test_an_unknown_prefix_is_a_named_key_error(empty: WorldModel) -> None:
    with pytest.raises(UnknownNameError) as info:
        empty.iri("nope:thing")
    assert isinstance(info.value, KeyError) and isinstance(info.value, SkirosError)
    assert str(info.value).startswith("unknown prefix 'nope:' in 'nope:thing' (known: ")  # not quoted like a KeyError
    with pytest.raises(UnknownNameError, match="neither an IRI nor a prefixed name"):
        empty.iri("thing")
    with pytest.raises(UnknownNameError, match=r"no reasoner 'magic' \(registered: "):
        empty.reasoner("magic")
