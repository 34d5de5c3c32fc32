"""``skiros demo``: a tour of the world model on the kitting lab scene — queries, the spatial tree,
a pick and a drive, hypotheses, a change the sanity checks refuse, save and reload. (The robot
demo, ``make demo``, runs a task: ``skiros run tasks/kitting_lab.yaml``.)"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from skiros.cli.common import EXIT_BAD_INPUT, console, err_console, format_pose, load_world, new_output_file
from skiros.cli.wm import frame_tree
from skiros.world import CycleError, Pose, WorldModel


def demo(
    out: Annotated[
        Path, typer.Option(dir_okay=False, callback=new_output_file, help="Where to save the changed scene.")
    ] = Path("out/kitting_lab_after.ttl"),
) -> None:
    """Load the kitting lab, ask it questions, pick a part, move the robot, track hypotheses, save."""
    wm = load_world("kitting_lab.ttl")
    short = wm.ns.compact
    console.rule("[bold]1. the kitting lab scene")
    console.print(frame_tree(wm))

    console.rule("[bold]2. ask")
    parts = wm.instances_of("skiros:Part", scene=":lab_cell")
    console.print(f"parts in the lab cell: {', '.join(short(p) for p in parts)}")
    console.print(f"alternator_1 in the world:   {format_pose(wm.pose_of(':alternator_1'))}")
    console.print(f"alternator_1 in the gripper: {format_pose(wm.pose_of(':alternator_1', ':gripper'))}")
    spatial = wm.reasoner("spatial")
    for r in spatial.infer(wm, [":alternator_1", ":alternator_2", ":pallet"]):
        console.print(f"  spatial reasoner: {short(r.subject)} {short(r.predicate)} {short(r.object)}")

    console.rule("[bold]3. pick, then drive: one write moves the whole subtree")
    before = wm.pose_of(":alternator_1")
    with wm.transaction() as tx:
        tx.reparent(":alternator_1", ":gripper")
    console.print(
        f"alternator_1 now under {short(wm.parent_of(':alternator_1') or 'nothing')}, world pose kept: "
        f"{wm.pose_of(':alternator_1').distance_to(before)[0]:.1e} m moved"
    )
    with wm.transaction() as tx:
        tx.set_pose(":robot", Pose.from_xyz_rpy(1.0, 0.0, 0.0, yaw=0.5))
    console.print(f"robot drove 1 m: alternator_1 is now at {format_pose(wm.pose_of(':alternator_1'))}")

    console.rule("[bold]4. hypotheses in the graph (seed 000, Fig. 6)")
    with wm.transaction() as tx:
        m1 = tx.add_element(
            "skiros:Measurement", label="detection 1", parent=":camera_left", pose=Pose((0.3, 0.0, 1.0))
        )
        m2 = tx.add_element(
            "skiros:Measurement", label="detection 2", parent=":camera_left", pose=Pose((0.5, 0.0, 1.0))
        )
    about = [":alternator_2", ":alternator_3", ":compressor_1"]
    h1, h2 = wm.hypotheses.create_alternatives(
        [{m1: ":alternator_2", m2: ":alternator_3"}, {m1: ":alternator_3", m2: ":compressor_1"}],
        about=about,
        confidences=[0.6, 0.4],
    )
    for h in (h1, h2):
        console.print(
            f"{short(h)}: detected {[short(o) for o in wm.hypotheses.detected_under(h)]}, "
            f"missing {[short(o) for o in wm.hypotheses.missing_under(h)]}, "
            f"alternatives {[short(a) for a in wm.hypotheses.alternatives_of(h)]}"
        )
    wm.hypotheses.resolve(h1)
    console.print(
        f"resolved {short(h1)}: {short(m1)} is a measurement of {short(wm.related(m1, 'skiros:measurementOf')[0])}; "
        f"{short(h2)} removed: {not wm.exists(h2)}"
    )

    console.rule("[bold]5. sanity checks roll back")
    size = len(wm)
    try:
        with wm.transaction() as tx:
            tx.add_element("skiros:Part", label="spare part", parent=":table")
            tx.reparent(":robot", ":gripper")
    except CycleError as exc:
        console.print(f"refused: {escape(str(exc))}")
    console.print(f"elements before {size}, after {len(wm)}: nothing half-written")

    console.rule("[bold]6. save and reload")
    try:
        wm.save(str(out))
    except OSError as exc:
        err_console.print(
            f"[red]error:[/red] {escape(str(out))}: cannot write the scene: {escape(exc.strerror or str(exc))}"
        )
        raise typer.Exit(EXIT_BAD_INPUT) from None
    again = WorldModel.from_scene(str(out))
    same = set(map(str, again.world_triples())) == set(map(str, wm.world_triples()))
    console.print(f"saved {out} ({len(wm)} elements); reloaded graph identical: {same}")
