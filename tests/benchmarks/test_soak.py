"""The soak's bookkeeping on a short run (the growth itself is measured by ``make soak``, not asserted)."""

from __future__ import annotations

import json
from types import SimpleNamespace

from benchmarks.soak import RevisionWatch
from skiros.world import Ontology, WorldModel
from tests.conftest import REPO

METRICS = {
    f"soak_{m}"
    for m in (
        "cycles",
        "pallets",
        "pallets_failed",
        "rss_growth_ratio",
        "lost_changes",
        "commits",
        "rss_start_mb",
        "rss_end_mb",
        "bodies_start",
        "bodies_end",
        "fds_start",
        "fds_end",
        "triples_start",
        "triples_end",
        "trace_mb",
        "wall_s",
        "robot_s",
    )
}


def test_a_revision_that_does_not_reach_a_subscriber_in_order_is_lost() -> None:
    wm = WorldModel(Ontology.load([REPO / "ontology" / "kitting.owl"]))
    watch = RevisionWatch(wm)
    with wm.transaction() as tx:
        tx.add_element("skiros:Part", id=":a")
    assert watch.seen == 1 and watch.missing() == 0
    watch(SimpleNamespace(revision=wm.revision + 2))  # revisions +1 never came
    assert watch.missing() == 1
    wm.revision += 3  # and three more commits after the last it heard of
    assert watch.missing() == 2


def test_two_pallets_cleared_in_one_process_are_sampled_and_every_change_reaches_every_subscriber(
    run, tmp_path
) -> None:
    out = tmp_path / "soak.json"
    code, text, err = run("bench", "soak", "--cycles", "2", "--parts", "1", "--seed", "3", "--json", out)
    assert code == 0, text + err
    m = json.loads(out.read_text())["metrics"]
    assert set(m) == METRICS
    # one part kitted per pallet: the second pallet was loaded by the simulation in the same process
    assert m["soak_cycles"] == 2 and m["soak_pallets"] == 2 and m["soak_pallets_failed"] == 0
    assert m["soak_commits"] > 0 and m["soak_lost_changes"] == 0
    assert m["soak_bodies_end"] <= m["soak_bodies_start"] + 1  # the kitted part stays in the kit until it is full
    assert m["soak_trace_mb"] > 0 and m["soak_fds_end"] > 0 and m["soak_triples_end"] > 0
    assert m["soak_rss_start_mb"] > 0 and m["soak_rss_growth_ratio"] > 0  # the growth is measured, not asserted
    assert "lost world-model changes" in text and "0 of" in text
