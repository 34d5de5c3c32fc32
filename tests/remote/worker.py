"""A world-model client in its own process, for the remote tests (``python worker.py MODE URL ...``).

Modes (each prints JSON lines on stdout):

* ``increment URL COUNT SEED ELEMENT...``: COUNT transactions, each adding 1.0 to the x position of
  one of the ELEMENTs drawn at random, retried on conflicts; then waits for a line on stdin, catches
  up with the server and prints the replica's version and digest.
* ``pairs URL``: transactions moving two elements together (both x + 1.0) until killed; prints
  every committed version.
* ``hold URL``: opens a transaction block, changes the world in it, prints ``in-block`` and sleeps
  inside the block until killed.
"""

from __future__ import annotations

import json
import random
import sys
import time

from skiros.remote import ConflictError, RemoteWorldModel
from skiros.remote.replica import fingerprint
from skiros.world import Pose


def shift_x(tx, wm: RemoteWorldModel, element: str, dx: float) -> None:
    pose = wm.local_pose(element)
    x, y, z = pose.position
    tx.set_pose(element, Pose((x + dx, y, z), pose.orientation))


def say(**fields: object) -> None:
    print(json.dumps(fields), flush=True)


def increment(wm: RemoteWorldModel, count: int, seed: int, elements: list[str]) -> None:
    rng = random.Random(seed)
    done = conflicts = 0
    for _ in range(count):
        element = rng.choice(elements)
        for attempt in wm.transaction(retries=100):
            with attempt as tx:
                shift_x(tx, wm, element, 1.0)
            if attempt.conflict is not None:
                conflicts += 1
        done += 1
    say(event="done", done=done, conflicts=conflicts)
    sys.stdin.readline()
    wm.sync()
    say(event="final", version=wm.revision, epoch=wm.epoch, digest=fingerprint(wm), resyncs=wm.resyncs)


def pairs(wm: RemoteWorldModel) -> None:
    for _ in range(1_000_000):  # bounded; the test kills the process long before
        try:
            with wm.transaction() as tx:
                shift_x(tx, wm, ":alternator_1", 1.0)
                shift_x(tx, wm, ":alternator_2", 1.0)
        except ConflictError:
            continue
        say(event="committed", version=wm.revision)


def hold(wm: RemoteWorldModel) -> None:
    with wm.transaction() as tx:
        tx.add_element("kit:Alternator", id=":half_written", parent=":pallet")
        shift_x(tx, wm, ":alternator_1", 5.0)
        say(event="in-block")
        time.sleep(120)


def main(argv: list[str]) -> None:
    mode, url = argv[0], argv[1]
    wm = RemoteWorldModel.connect(url, timeout=5.0)
    say(event="connected", version=wm.revision)
    try:
        if mode == "increment":
            increment(wm, int(argv[2]), int(argv[3]), argv[4:])
        elif mode == "pairs":
            pairs(wm)
        elif mode == "hold":
            hold(wm)
        else:
            raise SystemExit(f"unknown mode {mode}")
    finally:
        wm.close()


if __name__ == "__main__":
    main(sys.argv[1:])
