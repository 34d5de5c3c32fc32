"""Property-based tests of the spatial tree and of the Pose algebra.

Random sequences of tree operations (add a child, re-parent, set a pose, set a pose in
another frame) run on the kitting lab scene and on generated worlds. After every
operation each world pose is recomputed by brute force — once by composing local poses
with ``Pose.__mul__`` while walking ``parent_of``, once with 4×4 matrices — and compared
with ``wm.pose_of``; the tree must stay a tree rooted at ``wm.root``.
"""

from __future__ import annotations

import math
import random
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from skiros.world import CycleError, Pose, PoseError, SanityCheckError, WorldModel

TOL = 1e-9

SPATIAL_CLASSES = [
    "skiros:Part",
    "kit:Alternator",
    "skiros:Container",
    "skiros:Location",
    "skiros:Grasp",
    "skiros:Frame",
    "skiros:Measurement",
]
TREE_RELATIONS = ["skiros:contain", "skiros:hasA"]

PROPERTY_SETTINGS = settings(
    max_examples=100,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


# -- fixtures and helpers ---------------------------------------------------------------
@pytest.fixture(scope="module")
def repo_root() -> Path:
    return Path(__file__).parents[2]


@pytest.fixture(scope="module")
def scene_file(repo_root: Path) -> Path:
    return repo_root / "ontology" / "scenes" / "kitting_lab.ttl"


@pytest.fixture(scope="module")
def ontology(scene_file: Path):
    """The ontology of the kitting lab (skiros + kitting), reused by generated worlds."""
    return WorldModel.from_scene(str(scene_file)).ontology


coords = st.floats(min_value=-5.0, max_value=5.0, allow_nan=False, allow_infinity=False)
positions = st.tuples(coords, coords, coords)


def _normalize(q: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    n = math.sqrt(sum(v * v for v in q))
    return tuple(v / n for v in q)  # type: ignore[return-value]


unit_quaternions = (
    st.tuples(*[st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)] * 4)
    .filter(lambda q: math.sqrt(sum(v * v for v in q)) > 0.1)
    .map(_normalize)
)
poses = st.builds(Pose, positions, unit_quaternions)


def quat_distance(a, b) -> float:
    """Largest component difference between two quaternions, up to sign (q and -q are one rotation)."""
    qa, qb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(min(np.abs(qa - qb).max(), np.abs(qa + qb).max()))


def assert_pose_close(actual: Pose, expected: Pose, tol: float = TOL, what: str = "") -> None:
    dp = float(np.abs(np.asarray(actual.position) - np.asarray(expected.position)).max())
    dq = quat_distance(actual.orientation, expected.orientation)
    assert dp <= tol and dq <= tol, f"{what}: {actual} != {expected} (Δp {dp:.3g}, Δq {dq:.3g})"


def assert_matrix_close(actual: np.ndarray, expected: np.ndarray, tol: float = TOL, what: str = "") -> None:
    diff = float(np.abs(actual - expected).max())
    assert diff <= tol, f"{what}: matrices differ by {diff:.3g}"


def spatial_elements(wm: WorldModel) -> list[str]:
    return sorted(e for e in wm.elements() if wm.is_spatial(e))


def brute_world_pose(wm: WorldModel, e: str) -> Pose:
    """Compose local poses from the root down, walking parent_of."""
    chain = [e]
    node = wm.parent_of(e)
    while node is not None:
        chain.append(node)
        node = wm.parent_of(node)
    pose = Pose.identity()
    for node in reversed(chain):
        pose = pose * wm.local_pose(node)
    return pose


def brute_world_matrix(wm: WorldModel, e: str) -> np.ndarray:
    """The same, independently, as a product of 4×4 matrices (leaf first)."""
    m = np.eye(4)
    node: str | None = e
    while node is not None:
        m = wm.local_pose(node).as_matrix() @ m
        node = wm.parent_of(node)
    return m


def snapshot(wm: WorldModel) -> tuple[int, frozenset[str]]:
    return wm.revision, frozenset(str(t) for t in wm.world_triples())


def check_tree(wm: WorldModel) -> None:
    """The spatial tree is a tree: one root, one parent per other spatial element, no cycles."""
    root = wm.root
    assert root is not None
    assert wm.parent_of(root) is None
    assert wm.ancestors(root) == []
    elements = spatial_elements(wm)
    child_count = {e: 0 for e in elements}
    for e in wm.elements():
        for c in wm.children_of(e):
            assert wm.parent_of(c) == e
            child_count[c] += 1
    for e in elements:
        if e == root:
            assert child_count[e] == 0
            continue
        assert child_count[e] == 1, f"{e} is listed as a child {child_count[e]} times"
        incoming = wm.relations_of(e, "skiros:frameParentOf", direction="in")
        assert len(incoming) == 1, f"{e} has {len(incoming)} tree edges in: {incoming}"
        ancestors = wm.ancestors(e)
        assert len(set(ancestors)) == len(ancestors), f"cycle above {e}: {ancestors}"
        assert ancestors[0] == wm.parent_of(e)
        assert ancestors[-1] == root, f"ancestors of {e} end at {ancestors[-1]}, not at the root {root}"
        assert wm.is_inside(e, root)
        for a in ancestors:
            assert e in wm.descendants(a) or a == root
    assert set(wm.descendants(root)) == set(elements) - {root}


def check_poses(wm: WorldModel, rnd: random.Random, pairs: int = 12) -> dict[str, Pose]:
    """pose_of agrees with both brute-force recomputations; relative poses agree with world poses."""
    world: dict[str, Pose] = {}
    for e in spatial_elements(wm):
        got = wm.pose_of(e)
        assert_pose_close(got, brute_world_pose(wm, e), what=f"pose_of({e}) vs composed local poses")
        assert_matrix_close(got.as_matrix(), brute_world_matrix(wm, e), what=f"pose_of({e}) vs matrix product")
        world[e] = got
    names = list(world)
    for _ in range(pairs):
        e, f = rnd.choice(names), rnd.choice(names)
        rel = wm.pose_of(e, f)
        assert_pose_close(rel, world[f].inverse() * world[e], what=f"pose_of({e}, {f})")
        expected = np.linalg.inv(brute_world_matrix(wm, f)) @ brute_world_matrix(wm, e)
        assert_matrix_close(rel.as_matrix(), expected, tol=1e-8, what=f"pose_of({e}, {f}) vs matrices")
    return world


def check_all(wm: WorldModel, rnd: random.Random) -> dict[str, Pose]:
    check_tree(wm)
    return check_poses(wm, rnd)


# -- the operations -----------------------------------------------------------------------
def op_add_child(wm: WorldModel, data) -> None:
    parent = data.draw(st.sampled_from(spatial_elements(wm)), label="parent")
    cls = data.draw(st.sampled_from(SPATIAL_CLASSES), label="class")
    relation = data.draw(st.sampled_from(TREE_RELATIONS), label="relation")
    pose = data.draw(poses, label="pose")
    before = {e: wm.pose_of(e) for e in spatial_elements(wm)}
    with wm.transaction() as tx:
        new = tx.add_element(cls, parent=parent, pose=pose, relation=relation)
    assert wm.parent_of(new) == parent
    assert wm.children_of(new) == []
    assert_pose_close(wm.local_pose(new), pose, what="local pose of a new child")
    assert_pose_close(wm.pose_of(new), wm.pose_of(parent) * pose, what="world pose of a new child")
    for e, p in before.items():  # nothing else moved
        assert_pose_close(wm.pose_of(e), p, what=f"{e} after adding {new}")


def op_reparent(wm: WorldModel, data) -> None:
    root = wm.root
    movable = [e for e in spatial_elements(wm) if e != root]
    e = data.draw(st.sampled_from(movable), label="element")
    target = data.draw(st.sampled_from(spatial_elements(wm)), label="new parent")
    keep = data.draw(st.booleans(), label="keep_world_pose")
    relation = data.draw(st.sampled_from([None, *TREE_RELATIONS]), label="relation")
    subtree = [e, *wm.descendants(e)]
    world_before = {x: wm.pose_of(x) for x in spatial_elements(wm)}
    local_before = {x: wm.local_pose(x) for x in subtree}
    if wm.is_inside(target, e):  # target is e or below it: refused, nothing changes
        state = snapshot(wm)
        parent = wm.parent_of(e)
        with pytest.raises(CycleError), wm.transaction() as tx:
            tx.reparent(e, target, relation=relation, keep_world_pose=keep)
        assert snapshot(wm) == state
        assert wm.parent_of(e) == parent
        for x, p in world_before.items():
            assert wm.pose_of(x) == p, f"{x} moved although the re-parent was refused"
        return
    with wm.transaction() as tx:
        tx.reparent(e, target, relation=relation, keep_world_pose=keep)
    assert wm.parent_of(e) == target
    assert set(wm.descendants(e)) == set(subtree[1:])
    for x in subtree[1:]:  # the subtree moves as a whole: its inner local poses are untouched
        assert_pose_close(wm.local_pose(x), local_before[x], what=f"local pose of {x} below the moved {e}")
    if keep:
        for x in subtree:
            assert_pose_close(wm.pose_of(x), world_before[x], what=f"world pose of {x} after keep_world_pose")
    else:
        assert_pose_close(wm.local_pose(e), local_before[e], what=f"local pose of {e} (keep_world_pose=False)")
        for x in subtree:
            expected = wm.pose_of(target) * local_before[e] * world_before[e].inverse() * world_before[x]
            assert_pose_close(wm.pose_of(x), expected, tol=1e-8, what=f"world pose of {x} carried along")
    for x, p in world_before.items():
        if x not in subtree:
            assert_pose_close(wm.pose_of(x), p, what=f"{x} outside the moved subtree")


def op_set_pose(wm: WorldModel, data) -> None:
    e = data.draw(st.sampled_from(spatial_elements(wm)), label="element")
    pose = data.draw(poses, label="pose")
    subtree = [e, *wm.descendants(e)]
    relative_before = {x: wm.pose_of(x, e) for x in subtree}
    others_before = {x: wm.pose_of(x) for x in spatial_elements(wm) if x not in subtree}
    with wm.transaction() as tx:
        tx.set_pose(e, pose)
    assert_pose_close(wm.local_pose(e), pose, what=f"local pose of {e} after set_pose")
    for x in subtree:
        assert_pose_close(wm.pose_of(x, e), relative_before[x], what=f"{x} relative to the moved {e}")
        assert_pose_close(wm.pose_of(x), wm.pose_of(e) * relative_before[x], tol=1e-8, what=f"{x} carried along")
    for x, p in others_before.items():
        assert_pose_close(wm.pose_of(x), p, what=f"{x} outside the moved subtree")


def op_set_pose_in_frame(wm: WorldModel, data) -> None:
    root = wm.root
    movable = [e for e in spatial_elements(wm) if e != root]
    e = data.draw(st.sampled_from(movable), label="element")
    frames = [f for f in spatial_elements(wm) if not wm.is_inside(f, e)]
    frame = data.draw(st.sampled_from(frames), label="frame")
    pose = data.draw(poses, label="pose")
    with wm.transaction() as tx:
        tx.set_pose(e, pose, frame)
    assert_pose_close(wm.pose_of(e, frame), pose, tol=1e-8, what=f"pose_of({e}, {frame}) after set_pose in it")


OPERATIONS = {
    "add_child": op_add_child,
    "reparent": op_reparent,
    "set_pose": op_set_pose,
    "set_pose_in_frame": op_set_pose_in_frame,
}


def run_operations(wm: WorldModel, data, max_ops: int = 15) -> None:
    rnd = data.draw(st.randoms(use_true_random=False), label="pair sampler")
    check_all(wm, rnd)
    n = data.draw(st.integers(min_value=1, max_value=max_ops), label="number of operations")
    for _ in range(n):
        name = data.draw(st.sampled_from(sorted(OPERATIONS)), label="operation")
        OPERATIONS[name](wm, data)
        check_all(wm, rnd)


# -- properties over random operation sequences ------------------------------------------
@PROPERTY_SETTINGS
@given(data=st.data())
def test_random_operations_on_kitting_lab(scene_file: Path, data) -> None:
    wm = WorldModel.from_scene(str(scene_file))
    run_operations(wm, data)


@st.composite
def generated_worlds(draw, ontology):
    """A world with a random tree of 1..25 elements under the root, with random poses."""
    wm = WorldModel(ontology)
    n = draw(st.integers(min_value=1, max_value=25), label="size")
    nodes = [wm.root]
    with wm.transaction() as tx:
        root_pose = draw(st.one_of(st.just(Pose.identity()), poses), label="root pose")
        tx.set_pose(wm.root, root_pose)
        for i in range(n):
            parent = nodes[draw(st.integers(min_value=0, max_value=i), label="parent index")]
            cls = draw(st.sampled_from(SPATIAL_CLASSES), label="class")
            relation = draw(st.sampled_from(TREE_RELATIONS), label="relation")
            nodes.append(tx.add_element(cls, parent=parent, pose=draw(poses, label="pose"), relation=relation))
    return wm


@PROPERTY_SETTINGS
@given(data=st.data())
def test_random_operations_on_generated_world(ontology, data) -> None:
    wm = data.draw(generated_worlds(ontology), label="world")
    run_operations(wm, data)


@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_refused_cycle_leaves_world_unchanged(scene_file: Path, data) -> None:
    """Moving an element under itself or one of its descendants raises CycleError and changes nothing."""
    wm = WorldModel.from_scene(str(scene_file))
    candidates = [e for e in spatial_elements(wm) if e != wm.root and wm.descendants(e)]
    e = data.draw(st.sampled_from(candidates), label="element")
    target = data.draw(st.sampled_from([e, *wm.descendants(e)]), label="target inside its subtree")
    keep = data.draw(st.booleans(), label="keep_world_pose")
    state = snapshot(wm)
    poses_before = {x: wm.pose_of(x) for x in spatial_elements(wm)}
    with pytest.raises(CycleError), wm.transaction() as tx:
        tx.reparent(e, target, keep_world_pose=keep)
    assert snapshot(wm) == state
    assert {x: wm.pose_of(x) for x in spatial_elements(wm)} == poses_before
    check_tree(wm)


def test_root_cannot_be_reparented(scene_file: Path) -> None:
    wm = WorldModel.from_scene(str(scene_file))
    state = snapshot(wm)
    with pytest.raises(SanityCheckError), wm.transaction() as tx:
        tx.reparent(wm.root, ":table")
    assert snapshot(wm) == state
    check_tree(wm)


def test_failed_transaction_rolls_back_earlier_tree_changes(scene_file: Path) -> None:
    """A valid re-parent followed by a cycle in the same transaction is undone as a whole."""
    wm = WorldModel.from_scene(str(scene_file))
    state = snapshot(wm)
    with pytest.raises(CycleError), wm.transaction() as tx:
        tx.reparent(":alternator_1", ":gripper")
        tx.set_pose(":robot", Pose((1.0, 2.0, 0.0)))
        tx.reparent(":robot", ":alternator_1")
    assert snapshot(wm) == state
    assert wm.parent_of(":alternator_1") == wm.iri(":pallet")
    check_tree(wm)
    check_poses(wm, random.Random(0))


def test_reparent_under_non_spatial_element_is_refused(scene_file: Path) -> None:
    wm = WorldModel.from_scene(str(scene_file))
    with wm.transaction() as tx:
        hypothesis = tx.add_element("skiros:Hypothesis")
    state = snapshot(wm)
    try:
        with wm.transaction() as tx:
            tx.reparent(":table", hypothesis)
    except SanityCheckError:
        pass
    assert snapshot(wm) == state
    check_tree(wm)


def test_add_child_under_non_spatial_element_is_refused(scene_file: Path) -> None:
    wm = WorldModel.from_scene(str(scene_file))
    with wm.transaction() as tx:
        hypothesis = tx.add_element("skiros:Hypothesis")
    with pytest.raises(SanityCheckError), wm.transaction() as tx:
        tx.add_element("skiros:Part", parent=hypothesis)
    check_tree(wm)


# -- Pose algebra -----------------------------------------------------------------------
SPECIAL_QUATERNIONS = [
    (1.0, 0.0, 0.0, 0.0),
    (0.0, 1.0, 0.0, 0.0),
    (0.0, 0.0, 1.0, 0.0),
    (0.0, 0.0, 0.0, 1.0),
    (math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0),
    (0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0),
    (0.5, 0.5, 0.5, 0.5),
    (0.5, -0.5, 0.5, -0.5),
]


@settings(max_examples=300, deadline=None)
@given(poses, poses, poses)
def test_composition_is_associative(a: Pose, b: Pose, c: Pose) -> None:
    assert_pose_close((a * b) * c, a * (b * c), what="(a*b)*c vs a*(b*c)")


@settings(max_examples=300, deadline=None)
@given(poses, poses)
def test_composition_matches_matrix_product(a: Pose, b: Pose) -> None:
    assert_matrix_close((a * b).as_matrix(), a.as_matrix() @ b.as_matrix(), what="(a*b) vs A@B")


@settings(max_examples=300, deadline=None)
@given(poses, positions)
def test_transform_point_matches_matrix(a: Pose, point) -> None:
    expected = (a.as_matrix() @ np.array([*point, 1.0]))[:3]
    assert np.allclose(a.transform_point(point), expected, atol=TOL, rtol=0)
    assert np.allclose(a.rotate_vector(point), a.as_matrix()[:3, :3] @ np.array(point), atol=TOL, rtol=0)


@settings(max_examples=300, deadline=None)
@given(poses)
def test_inverse(a: Pose) -> None:
    assert_pose_close(a * a.inverse(), Pose.identity(), what="a * a^-1")
    assert_pose_close(a.inverse() * a, Pose.identity(), what="a^-1 * a")
    assert_pose_close(a.inverse().inverse(), a, what="(a^-1)^-1")
    assert_matrix_close(a.inverse().as_matrix(), np.linalg.inv(a.as_matrix()), what="inverse vs matrix inverse")


@settings(max_examples=300, deadline=None)
@given(poses)
@example(Pose((0.0, 0.0, 0.0), SPECIAL_QUATERNIONS[0]))
@example(Pose((1.0, 2.0, 3.0), SPECIAL_QUATERNIONS[1]))
@example(Pose((0.0, 0.0, 0.0), SPECIAL_QUATERNIONS[2]))
@example(Pose((0.0, 0.0, 0.0), SPECIAL_QUATERNIONS[4]))
@example(Pose((0.0, 0.0, 0.0), SPECIAL_QUATERNIONS[5]))
@example(Pose((0.0, 0.0, 0.0), SPECIAL_QUATERNIONS[7]))
def test_matrix_round_trip(p: Pose) -> None:
    m = p.as_matrix()
    assert_matrix_close(m[:3, :3] @ m[:3, :3].T, np.eye(3), what="rotation block is orthonormal")
    assert abs(np.linalg.det(m[:3, :3]) - 1.0) <= TOL
    back = Pose.from_matrix(m)
    assert_pose_close(back, p, what="from_matrix(as_matrix(p))")
    assert back.orientation[3] >= 0.0  # from_matrix normalizes to w >= 0
    assert abs(math.sqrt(sum(v * v for v in back.orientation)) - 1.0) <= TOL


@pytest.mark.parametrize("q", SPECIAL_QUATERNIONS)
def test_matrix_round_trip_special_rotations(q) -> None:
    p = Pose((0.1, -0.2, 0.3), q)
    assert_pose_close(Pose.from_matrix(p.as_matrix()), p, what=f"round trip of {q}")


angles = st.floats(min_value=-math.pi + 1e-3, max_value=math.pi - 1e-3, allow_nan=False)
pitches = st.floats(min_value=-math.pi / 2 + 0.05, max_value=math.pi / 2 - 0.05, allow_nan=False)


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


@settings(max_examples=300, deadline=None)
@given(coords, coords, coords, angles, pitches, angles)
def test_rpy_round_trip(x: float, y: float, z: float, roll: float, pitch: float, yaw: float) -> None:
    p = Pose.from_xyz_rpy(x, y, z, roll, pitch, yaw)
    assert p.position == (x, y, z)
    assert abs(math.sqrt(sum(v * v for v in p.orientation)) - 1.0) <= TOL
    # fixed axes x-y-z: R = Rz(yaw) Ry(pitch) Rx(roll)
    assert_matrix_close(p.as_matrix()[:3, :3], _rpy_matrix(roll, pitch, yaw), what="from_xyz_rpy vs Rz Ry Rx")
    assert np.allclose(p.rpy(), (roll, pitch, yaw), atol=1e-8, rtol=0)


@settings(max_examples=300, deadline=None)
@given(poses)
def test_pose_to_rpy_and_back(p: Pose) -> None:
    roll, pitch, yaw = p.rpy()
    if abs(abs(pitch) - math.pi / 2) < 0.05:  # gimbal lock: roll and yaw are not separable
        return
    again = Pose.from_xyz_rpy(*p.position, roll, pitch, yaw)
    assert_pose_close(again, p, tol=1e-8, what="from_xyz_rpy(rpy(p))")


@pytest.mark.parametrize(
    "pose",
    [
        Pose((math.nan, 0.0, 0.0)),
        Pose((0.0, math.inf, 0.0)),
        Pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, math.nan)),
        Pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 2.0)),
        Pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)),
    ],
)
def test_validated_rejects_bad_poses(pose: Pose) -> None:
    with pytest.raises(PoseError):
        pose.validated()


@settings(max_examples=100, deadline=None)
@given(positions, unit_quaternions)
def test_set_pose_refuses_non_unit_quaternion_and_keeps_world(scene_file: Path, position, q) -> None:
    wm = WorldModel.from_scene(str(scene_file))
    state = snapshot(wm)
    scaled = tuple(2.0 * v for v in q)
    with pytest.raises(SanityCheckError, match="unit quaternion"), wm.transaction() as tx:
        tx.set_pose(":table", Pose(position, scaled))
    assert snapshot(wm) == state
