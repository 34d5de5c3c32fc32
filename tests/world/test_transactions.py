from __future__ import annotations

import threading

import pyoxigraph as ox
import pytest

from skiros.world import (
    AddElement,
    ChangeSet,
    CycleError,
    Pose,
    Relate,
    Reparent,
    SanityCheckError,
    SetPose,
    WorldModel,
)
from skiros.world import namespaces as ns
from skiros.world.rdf_io import to_python


def _key(t) -> tuple:
    o = t.object
    return (t.subject.value, t.predicate.value, o.value if isinstance(o, ox.NamedNode) else to_python(o))


def snapshot(wm: WorldModel) -> set[tuple]:
    """The world graph by value (the store may normalize lexical forms, e.g. "1.0" -> "1")."""
    return {_key(t) for t in wm.world_triples()}


def store_snapshot(wm: WorldModel) -> set[tuple]:
    return {_key(t) for t in wm._store.triples("urn:skiros:graph:world")}


def test_failed_check_rolls_back_the_whole_change(lab: WorldModel) -> None:
    before, revision = snapshot(lab), lab.revision
    with pytest.raises(CycleError) as info:
        with lab.transaction() as tx:
            tx.add_element("kit:Alternator", parent=":pallet", label="new")
            tx.set_pose(":pallet", Pose((9.0, 9.0, 0.0)))
            tx.reparent(":lab_cell", ":gripper")
    assert "cycle" in str(info.value) and info.value.element == ":lab_cell"
    assert snapshot(lab) == before and store_snapshot(lab) == before
    assert lab.revision == revision


def test_raw_triples_that_break_the_tree_are_rolled_back(lab: WorldModel) -> None:
    before = snapshot(lab)
    with pytest.raises(SanityCheckError) as info:
        with lab.transaction() as tx:
            tx.add_triple(":table", "skiros:contain", ":pallet")  # a second parent
    assert info.value.check == "tree" and "2: " in info.value.reason
    with pytest.raises(CycleError):
        with lab.transaction() as tx:
            tx.remove_triple(":world", "skiros:contain", ":lab_cell")
            tx.add_triple(":gripper", "skiros:contain", ":lab_cell")
    with pytest.raises(SanityCheckError, match=r":pallet skiros:contain :ghost, which is not an element"):
        with lab.transaction() as tx:
            tx.add_triple(":pallet", "skiros:contain", ":ghost")
    assert snapshot(lab) == before


def test_an_untyped_element_that_is_still_pointed_to_is_refused(lab: WorldModel) -> None:
    before = snapshot(lab)
    with pytest.raises(SanityCheckError) as info:
        with lab.transaction() as tx:
            for p, values in list(lab._index.out[lab.iri(":alternator_1")].items()):
                for o in list(values):
                    tx.remove_triple(":alternator_1", p, o)
            tx.remove_triple(":alternator_1", ns.RDF_TYPE, lab.type_of(":alternator_1"))
    assert info.value.check == "reference" and ":pallet skiros:contain :alternator_1" in info.value.reason
    assert snapshot(lab) == before


def test_invalid_poses_are_refused(lab: WorldModel) -> None:
    with pytest.raises(SanityCheckError, match="non-finite"):
        with lab.transaction() as tx:
            tx.set_pose(":pallet", Pose((float("nan"), 0.0, 0.0)))
    with pytest.raises(SanityCheckError, match="unit quaternion"):
        with lab.transaction() as tx:
            tx.set_pose(":pallet", Pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 2.0)))
    with pytest.raises(SanityCheckError, match="unit quaternion"):
        with lab.transaction() as tx:
            tx.set_property(":pallet", "skiros:orientationW", 0.5)


def test_an_exception_in_the_block_rolls_back(lab: WorldModel) -> None:
    before = snapshot(lab)
    with pytest.raises(RuntimeError):
        with lab.transaction() as tx:
            tx.remove_element(":table")
            raise RuntimeError("skill crashed")
    assert snapshot(lab) == before


def test_nested_blocks_join_the_outer_transaction(lab: WorldModel) -> None:
    events: list[ChangeSet] = []
    lab.subscribe(events.append)
    with lab.transaction() as outer:
        outer.set_pose(":table", Pose((2.0, 0.0, 0.4)))
        with lab.transaction() as inner:
            assert inner is outer
            inner.set_label(":table", "big table")
    assert len(events) == 1
    assert lab.label(":table") == "big table"


def test_subscribers_get_one_net_change_event(lab: WorldModel) -> None:
    events: list[ChangeSet] = []
    subscription = lab.subscribe(events.append)
    with lab.transaction() as tx:
        part = tx.add_element("kit:Alternator", parent=":pallet")
        tx.set_label(":table", "x")
        tx.set_label(":table", "table")  # back to the original: no net change
    (change,) = events
    assert change.elements_added == {part}
    assert lab.iri(":table") not in change.elements_changed
    with lab.transaction() as tx:
        tx.remove_element(part)
    assert events[-1].elements_removed == {part}
    subscription.cancel()
    with lab.transaction() as tx:
        tx.set_label(":table", "y")
    assert len(events) == 2


def test_a_failing_subscriber_does_not_undo_the_commit(lab: WorldModel, caplog) -> None:
    def broken(change: ChangeSet) -> None:
        raise ValueError("monitor bug")

    lab.subscribe(broken)
    with lab.transaction() as tx:
        tx.set_label(":table", "still committed")
    assert lab.label(":table") == "still committed"
    assert "monitor bug" in caplog.text


def test_tell_applies_change_records_in_one_transaction(lab: WorldModel) -> None:
    new_id, *_ = lab.tell(
        AddElement("kit:Alternator", parent=":pallet", pose=Pose((0.0, 0.3, 0.135)), label="extra"),
        Relate(":alternator_1", "skiros:near", ":alternator_2"),
        SetPose(":table", Pose((1.0, 1.0, 0.4))),
        Reparent(":alternator_3", ":gripper"),
    )
    assert lab.label(new_id) == "extra" and lab.parent_of(":alternator_3") == lab.iri(":gripper")
    before = snapshot(lab)
    with pytest.raises(CycleError):
        lab.tell(SetPose(":table", Pose((5.0, 5.0, 0.4))), Reparent(":robot", ":wrist_camera"))
    assert snapshot(lab) == before


def test_reparent_keeps_the_world_pose_or_the_local_pose(lab: WorldModel) -> None:
    world = lab.pose_of(":alternator_1")
    with lab.transaction() as tx:
        tx.reparent(":alternator_1", ":gripper")
    assert lab.pose_of(":alternator_1").distance_to(world)[0] < 1e-12
    local = lab.local_pose(":alternator_1")
    with lab.transaction() as tx:
        tx.reparent(":alternator_1", ":compartment_a", keep_world_pose=False)
    assert lab.local_pose(":alternator_1") == local
    assert lab.element(":alternator_1").parent_relation == ns.CONTAIN
    with lab.transaction() as tx:
        tx.reparent(":alternator_1", ":gripper", relation="skiros:hasA")
    assert lab.element(":alternator_1").parent_relation == ns.HAS_A


def test_moving_a_parent_moves_its_subtree_with_one_write(lab: WorldModel) -> None:
    events: list[ChangeSet] = []
    lab.subscribe(events.append)
    before = lab.pose_of(":wrist_camera")
    with lab.transaction() as tx:
        tx.set_pose(":robot", Pose((1.0, 0.0, 0.0)))
    after = lab.pose_of(":wrist_camera")
    assert after.position == pytest.approx((before.position[0] + 1.0, before.position[1], before.position[2]))
    assert events[0].elements_changed == {lab.iri(":robot")}


def test_set_pose_in_another_frame(lab: WorldModel) -> None:
    target = Pose((0.1, 0.0, 0.2))
    with lab.transaction() as tx:
        tx.set_pose(":alternator_2", target, frame=":gripper")
    got = lab.pose_of(":alternator_2", ":gripper")
    assert got.distance_to(target)[0] < 1e-12 and lab.parent_of(":alternator_2") == lab.iri(":pallet")


def test_writers_in_two_threads_are_serialized(lab: WorldModel) -> None:
    errors: list[BaseException] = []

    def writer(n: int) -> None:
        try:
            for i in range(50):
                with lab.transaction() as tx:
                    tx.add_element("kit:Alternator", parent=":pallet", label=f"t{n}-{i}")
        except BaseException as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(n,)) for n in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len(lab.instances_of("kit:Alternator")) == 3 + 100


def test_reading_blocks_see_no_half_done_transaction(lab: WorldModel) -> None:
    started, release = threading.Event(), threading.Event()

    def writer() -> None:
        with pytest.raises(RuntimeError), lab.transaction() as tx:
            tx.reparent(":alternator_1", ":gripper")
            started.set()
            release.wait(5)
            raise RuntimeError("abort: roll back")

    thread = threading.Thread(target=writer)
    thread.start()
    started.wait(5)
    seen: list[str | None] = []
    reader = threading.Thread(target=lambda: seen.append(_parent_while_reading(lab)))
    reader.start()
    reader.join(0.2)
    assert reader.is_alive()  # waiting for the writer's transaction to end
    release.set()
    reader.join(5)
    thread.join(5)
    assert seen == [lab.iri(":pallet")]  # the rolled-back move was never visible to the block


def _parent_while_reading(wm: WorldModel) -> str | None:
    with wm.reading():
        return wm.parent_of(":alternator_1")
