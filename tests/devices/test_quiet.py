"""PyBullet's C-level prints (build time on import, ``argv[0]=`` on connect) are silenced."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from devices.sim.quiet import quiet_output
from tests.conftest import REPO


def test_importing_the_simulation_and_connecting_prints_nothing() -> None:
    code = (
        "import devices.sim\n"  # first: it imports pybullet, quietly
        "import pybullet_utils.bullet_client as bc\n"
        "from devices.sim.quiet import quiet_output\n"
        "import pybullet as p\n"
        "with quiet_output():\n"
        "    client = bc.BulletClient(connection_mode=p.DIRECT)\n"
        "client.disconnect()\n"
        "print('done')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert (out.stdout, out.stderr) == ("done\n", "")


def test_the_block_is_silent_and_output_around_it_is_kept(capfd: pytest.CaptureFixture[str]) -> None:
    print("before", flush=True)
    with quiet_output():
        os.write(1, b"C-level stdout\n")
        os.write(2, b"C-level stderr\n")
    print("after", flush=True)
    os.write(2, b"stderr after\n")
    out, err = capfd.readouterr()
    assert out == "before\nafter\n" and err == "stderr after\n"
