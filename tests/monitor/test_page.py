"""The page in a real browser (Debian's headless Chromium through selenium).

The 1000-node tree runs in the default suite; the kitting demo (the tree appears, statuses
change, a preempt from the page stops the task, a replay shows the run's final state) is slow.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest

from skiros.monitor import Monitor
from tests.monitor.browser import chromium, needs_browser, screenshot, wait_for

ROOT = Path(__file__).resolve().parents[2]
KITTING = ROOT / "tasks" / "kitting_lab.yaml"


def synthetic_tree(n: int) -> dict[str, Any]:
    """A tree of ``n`` nodes: sequences of 9 skills under one root sequence."""
    nodes = [{"id": 0, "parent": None, "name": "root", "kind": "sequence"}]
    parent = 0
    for i in range(1, n):
        if (i - 1) % 10 == 0:
            nodes.append({"id": i, "parent": 0, "name": f"block {i}", "kind": "sequence"})
            parent = i
        else:
            nodes.append({"id": i, "parent": parent, "name": f"step {i}", "kind": "skill", "skill": f"demo:Step{i}"})
    return {"event": "tree", "nodes": nodes}


def rows(driver: Any) -> int:
    return driver.execute_script("return document.querySelectorAll('.node-row').length")


def status_of(driver: Any, node: int) -> str | None:
    return driver.execute_script(
        f"const r = document.querySelector('.node-row[data-node-id=\"{node}\"]'); return r && r.dataset.status"
    )


@needs_browser
def test_a_1000_node_tree_renders_and_scrolls(tmp_path: Path) -> None:
    mon = Monitor(port=0)
    mon.hub.post(synthetic_tree(1000))
    url = mon.start()
    try:
        with chromium(tmp_path) as driver:
            driver.get(url)
            wait_for(
                lambda: driver.execute_script("return window.monitor && window.monitor.store.nodes.length") == 1000,
                20,
                "the tree",
            )
            assert "1000 nodes" in driver.find_element("id", "tree-count").text
            assert 10 < rows(driver) < 200  # virtualized: the rows in view, not a thousand
            mon.hub.post(
                {
                    "event": "status",
                    "nodes": {"0": "running", "1": "running", "2": "success"},
                    "tick": 1,
                    "sim_time": 0.05,
                }
            )
            wait_for(lambda: status_of(driver, 2) == "success", 10, "a status change in the DOM")
            assert status_of(driver, 1) == "running"
            driver.execute_script("const v = document.getElementById('tree-viewport'); v.scrollTop = v.scrollHeight;")
            wait_for(lambda: status_of(driver, 999) == "idle", 10, "the last node after scrolling")
            screenshot(driver, "tree_1000")
    finally:
        mon.close()


@needs_browser
@pytest.mark.slow
def test_the_kitting_demo_live_preempted_and_replayed(tmp_path: Path) -> None:
    mon = Monitor(port=0, pace=10.0)  # ten robot seconds per wall second: the page sees it go
    task = mon.load_task(KITTING)
    url = mon.start()
    try:
        with chromium(tmp_path) as driver:
            driver.get(url)
            wait_for(lambda: rows(driver) > 20, 30, "the kitting tree before the run")
            assert status_of(driver, 0) == "idle"
            driver.find_element("id", "btn-start").click()
            wait_for(lambda: status_of(driver, 0) == "running", 30, "the run to start")
            seen: set[str] = set()

            def statuses() -> bool:
                seen.update(
                    driver.execute_script(
                        "return [...document.querySelectorAll('.node-row')].map(r => r.dataset.status)"
                    )
                )
                return {"success", "running", "answered"} <= seen

            wait_for(statuses, 60, "statuses to change as the run goes")
            driver.find_element("css selector", '.tabs button[data-tab="cameras"]').click()
            wait_for(
                lambda: driver.execute_script("return document.querySelectorAll('#cameras img[src]').length") >= 2,
                60,
                "camera images",
            )
            wait_for(
                lambda: driver.execute_script("return document.getElementById('run-clock').textContent").startswith(
                    ("2", "3")
                ),
                60,
                "20 s of robot time",
            )
            shot = screenshot(driver, "kitting_running")
            docs = ROOT / "docs" / "images"
            docs.mkdir(parents=True, exist_ok=True)
            shutil.copy(shot, docs / "monitor_kitting.png")
            driver.find_element("id", "btn-preempt").click()
            wait_for(
                lambda: driver.find_element("id", "run-status").get_attribute("data-status") == "failure",
                30,
                "the preempt",
            )
            assert mon.controller.wait(30)
            assert "preempted from the monitor" in driver.find_element("id", "run-clock").text
            live_state = mon.hub.state
            assert live_state.run["status"] == "failure"
            final_status = dict(live_state.tree.status)
            screenshot(driver, "kitting_preempted")
            # the replay of that run's trace, opened from the page, ends in the same state
            traces = sorted(Path("out/traces").glob("kitting-lab-*.jsonl"), key=lambda p: p.stat().st_mtime)
            trace = traces[-1]
            driver.find_element("id", "trace-file").send_keys(str(trace.resolve()))
            wait_for(lambda: driver.find_element("id", "mode").text == "replay", 60, "the replay")
            wait_for(lambda: mon.hub.state.tree.status == final_status, 30, "the replayed final state")
            shown = driver.execute_script(
                "return Object.fromEntries([...window.monitor.store.status].map(([k, v]) => [k, v]))"
            )
            assert {int(k): v for k, v in shown.items()} == final_status
            # scrub back to the start and forwards again
            driver.execute_script("window.monitor.send('seek', {t: 0.0})")
            wait_for(
                lambda: all(v != "success" for v in mon.hub.state.tree.status.values()), 30, "the start of the run"
            )
            driver.execute_script("window.monitor.send('seek', {t: 1e9})")
            wait_for(lambda: mon.hub.state.tree.status == final_status, 30, "the end again")
            screenshot(driver, "kitting_replayed")
    finally:
        mon.close()
    assert task.name == "kitting lab"
