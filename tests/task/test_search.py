"""Choosing Fast Downward's search: ``planning: {search: …}`` or ``optimal: true`` in a task file,
``PlanningOptions(search=…)`` from Python; an optimal plan is a shortest one, an anytime search
keeps the best plan it found within the timeout, a bad name is an error at its line."""

from __future__ import annotations

from pathlib import Path

import pytest

from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.task import TaskManager
from skiros.task.planning.executor import PlanningOptions
from skiros.task.planning.planner import Planner, PlannerCrashed
from skiros.task.planning.search import SEARCHES, search_named
from skiros.task.yaml_document import TaskFileError
from tests.task.conftest import TASKS
from tests.task.test_plan_execution import make_tm, make_world
from tests.task.test_plan_validator import up_says_valid
from tests.task.test_relevance import problem

#: a part that has to make room: with alternator 1 in the gripper, put alternator 2 and the
#: compressor away (the shortest plan is 5 steps: place, pick, place, pick, place)
MAKE_ROOM = [
    {"relation": "skiros:contain", "subject": ":compartment_a", "object": ":alternator_2"},
    {"relation": "skiros:contain", "subject": ":compartment_b", "object": ":compressor_1"},
]


@pytest.mark.parametrize("search", ["first", "lama-first", "anytime", "optimal", "astar(blind())"])
def test_every_search_gives_a_valid_plan(search: str) -> None:
    wm = make_world()
    with wm.transaction() as tx:
        tx.reparent(":alternator_1", ":gripper")
    pp = problem(wm, MAKE_ROOM)
    timeout = 3.0 if search == "anytime" else 30.0
    result = Planner("fast-downward", timeout=timeout, search=search).solve(pp)
    assert result.ok and result.validated and result.search == search, result
    assert up_says_valid(pp, result.actions)
    if search in ("optimal", "astar(blind())"):
        assert len(result.steps) == 5
        assert result.instances is None  # the whole problem: no shorter plan is cut away
    assert result.seconds <= timeout + 1.0  # the anytime search stops at the timeout, with its best plan


def test_the_task_file_chooses_the_search(tmp_path: Path) -> None:
    text = (TASKS / "wm_goal.yaml").read_text()
    optimal = tmp_path / "optimal.yaml"
    optimal.write_text(text.replace("  max_replans: 3\n", "  max_replans: 3\n  optimal: true\n"))
    tm, task = TaskManager.from_task_file(optimal, trace=False)
    assert PlanningOptions.of(task).search == "optimal"
    _problem, result = tm.plan(task)
    assert result.ok and result.search == "optimal" and len(result.steps) == 4
    anytime = tmp_path / "anytime.yaml"
    anytime.write_text(text.replace("  timeout: 10 ", "  search: anytime\n  timeout: 2 "))
    tm, task = TaskManager.from_task_file(anytime, trace=False)
    _problem, result = tm.plan(task)
    assert result.ok and result.search == "anytime"


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("  search: fastest\n", "planning.search: unknown search 'fastest'"),
        ("  search: anytime\n  optimal: true\n", "optimal: true asks for the optimal search, but search: is anytime"),
    ],
)
def test_a_bad_search_is_an_error_at_its_line(tmp_path: Path, setting: str, message: str) -> None:
    text = (TASKS / "wm_goal.yaml").read_text().replace("  max_replans: 3\n", "  max_replans: 3\n" + setting)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    tm, task = TaskManager.from_task_file(bad, trace=False)
    with pytest.raises(TaskFileError, match=message) as caught:
        PlanningOptions.of(task)
    line = next(i for i, row in enumerate(text.splitlines(), 1) if row.startswith("  search:"))
    assert caught.value.line == line and str(bad) in str(caught.value)
    tm.close()


def test_search_names() -> None:
    assert set(SEARCHES) == {"first", "lama-first", "anytime", "optimal"}
    assert search_named("first").restrict and not search_named("optimal").restrict
    assert search_named("anytime").anytime
    assert search_named("eager_greedy([ff()])").arguments == ("--search", "eager_greedy([ff()])")
    with pytest.raises(ValueError, match="unknown search"):
        search_named("quick")
    with pytest.raises(ValueError, match="unknown search"):
        PlanningOptions(search="quick")
    tm = make_tm([WmPick, WmPlace])
    handle = tm.achieve(MAKE_ROOM, options=PlanningOptions(optimal=True))
    assert handle.ok and handle.attempts[0].plan.search == "optimal"
    with pytest.raises(PlannerCrashed, match="unknown parameter"):
        Planner("fast-downward", params={"fast_downward_anytime_alias": "lama"}).solve(problem(make_world(), MAKE_ROOM))


def test_fast_downward_is_stopped_when_the_time_is_up() -> None:
    import multiprocessing

    from benchmarks.planning import generate_world
    from skiros.task.planning.pddl import build_problem
    from skiros.task.planning.planner import PlanStatus

    world = generate_world(60)  # blind search over the whole problem: far beyond a second
    pp = build_problem(world.wm, world.skills, world.goal)
    result = Planner("fast-downward", timeout=1.0, search="astar(blind())").solve(pp)
    assert result.status is PlanStatus.TIMEOUT and "found no plan in 1 s" in result.message
    assert result.seconds < 5.0  # stopped, not waited for
    assert multiprocessing.active_children() == []


def test_the_aliases_are_fast_downwards_own() -> None:
    """The searches spelled out in skiros are the ones Fast Downward's driver runs by those names."""
    import importlib.util
    import sys

    from skiros.task.planning.search import ALIASES

    driver = Path(importlib.util.find_spec("up_fast_downward").origin).parent / "downward" / "driver"
    spec = importlib.util.spec_from_file_location(
        "fd_driver_for_test", driver / "__init__.py", submodule_search_locations=[str(driver)]
    )
    package = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = package
    try:
        spec.loader.exec_module(package)
        theirs = importlib.import_module(f"{spec.name}.aliases").ALIASES
    finally:
        for name in [n for n in sys.modules if n.startswith(spec.name)]:
            del sys.modules[name]
    for name, ours in ALIASES.items():
        assert [a.replace(" ", "").replace("\n", "") for a in ours] == [
            a.replace(" ", "").replace("\n", "") for a in theirs[name]
        ], name
