"""Round-trip properties of the world model (issue 16 item 1), on random changes of the kitting lab:
a world saved and loaded again is the same graph (labels and descriptions of any text, poses of
any value), and a transaction that fails leaves the world exactly as it was (graph, store and
revision)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from skiros.core.errors import SkirosError
from skiros.world import Pose, WorldModel
from tests.conftest import KITTING_LAB
from tests.world.test_transactions import snapshot, store_snapshot

ELEMENTS = [":pallet", ":gripper", ":alternator_1", ":alternator_2", ":compartment_c", ":table", ":camera_left"]
CLASSES = ["kit:Alternator", "skiros:Part", "skiros:Container", "skiros:Location", "skiros:Measurement"]
SETTINGS = settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)

texts = st.text(max_size=40)  # quotes, backslashes, newlines, any code point the store takes
coords = st.floats(-10, 10, allow_nan=False)
poses = st.builds(Pose.from_xyz_rpy, coords, coords, coords, coords, coords, coords)
element = st.sampled_from(ELEMENTS)
operations = st.lists(
    st.one_of(
        st.tuples(st.just("add"), st.sampled_from(CLASSES), element, poses, texts),
        st.tuples(st.just("reparent"), element, element),
        st.tuples(st.just("label"), element, texts),
        st.tuples(st.just("describe"), element, st.lists(texts, max_size=3)),
        st.tuples(st.just("pose"), element, poses),
        st.tuples(st.just("remove"), element),
    ),
    min_size=1,
    max_size=6,
)


def apply(tx: Any, op: tuple[Any, ...]) -> None:
    kind, *args = op
    if kind == "add":
        cls, parent, pose, label = args
        tx.add_element(cls, parent=parent, pose=pose, label=label or None)
    elif kind == "reparent":
        tx.reparent(*args)
    elif kind == "label":
        tx.set_label(*args)
    elif kind == "describe":
        tx.set_property(args[0], "skiros:description", args[1])
    elif kind == "pose":
        tx.set_pose(*args)
    else:
        tx.remove_element(args[0], recursive=True)


def change(wm: WorldModel, ops: list[tuple[Any, ...]]) -> None:
    """Each operation in its own transaction; one the world refuses must leave it exactly as it was."""
    for op in ops:
        before, store, revision = snapshot(wm), store_snapshot(wm), wm.revision
        try:
            with wm.transaction() as tx:
                apply(tx, op)
        except SkirosError:
            assert (snapshot(wm), store_snapshot(wm), wm.revision) == (before, store, revision), op


@SETTINGS
@given(ops=operations)
def test_a_saved_world_loads_as_the_same_graph(tmp_path: Path, ops: list[tuple[Any, ...]]) -> None:
    wm = WorldModel.from_scene(str(KITTING_LAB))
    change(wm, ops)
    path = tmp_path / "saved.ttl"
    wm.save(str(path))
    again = WorldModel.from_scene(str(path))
    assert snapshot(again) == snapshot(wm)


@SETTINGS
@given(ops=operations, fail_at=st.integers(0, 5))
def test_a_failed_transaction_leaves_the_world_exactly_as_it_was(ops: list[tuple[Any, ...]], fail_at: int) -> None:
    wm = WorldModel.from_scene(str(KITTING_LAB))
    before, store, revision = snapshot(wm), store_snapshot(wm), wm.revision
    with pytest.raises((SkirosError, RuntimeError)):
        with wm.transaction() as tx:
            for i, op in enumerate(ops):
                if i == fail_at:
                    raise RuntimeError("the block gave up half-way")
                apply(tx, op)
            raise RuntimeError("the block gave up at its end")
    assert (snapshot(wm), store_snapshot(wm), wm.revision) == (before, store, revision)
