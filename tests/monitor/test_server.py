"""The server: the token on every route but the page, malformed messages answered with errors,
mesh files only from the mesh folders."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from skiros.monitor import Monitor


@pytest.fixture
def monitor(tmp_path: Path) -> Monitor:
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "part.obj").write_text("v 0 0 0\n")
    (tmp_path / "secret.obj").write_text("v 1 1 1\n")
    mon = Monitor(port=0, extra_mesh_dirs=[tmp_path / "meshes"])
    mon.server.mesh_dirs = [(tmp_path / "meshes").resolve()]
    yield mon
    mon.controller.close()


def test_every_route_but_the_page_needs_the_token(monitor: Monitor) -> None:
    with TestClient(monitor.server.app) as client:
        assert client.get("/").status_code == 200
        assert client.get("/static/js/app.js").status_code == 200
        assert client.get("/api/state").status_code == 401
        assert client.get("/api/state?token=wrong").status_code == 401
        assert client.get(f"/api/state?token={monitor.token}").status_code == 200
        assert client.get("/api/state", headers={"X-Skiros-Token": monitor.token}).status_code == 200
        assert client.post("/api/trace", content=b"{}").status_code == 401
        with pytest.raises(WebSocketDisconnect), client.websocket_connect("/ws") as ws:  # closed: no token
            ws.receive_text()


def test_malformed_and_impossible_requests_get_errors_and_the_server_goes_on(monitor: Monitor) -> None:
    with TestClient(monitor.server.app) as client, client.websocket_connect(f"/ws?token={monitor.token}") as ws:
        assert json.loads(ws.receive_text())["type"] == "hello"
        assert json.loads(ws.receive_text())["type"] == "snapshot"
        for text in ("nonsense", '{"type": "explode"}', '{"type": "answer", "prompt": "x", "answer": 1}'):
            ws.send_text(text)
            reply = json.loads(ws.receive_text())
            assert reply["type"] == "error" and reply["message"]
        ws.send_bytes(b"\x00\x01")
        assert json.loads(ws.receive_text())["type"] == "error"
        ws.send_text('{"type": "preempt", "request": 5}')
        reply = json.loads(ws.receive_text())
        assert reply == {"type": "error", "message": "no task is running", "request": 5, "to": "preempt"}
        ws.send_text('{"type": "seek", "t": 1.0, "request": 6}')
        assert "no trace is open" in json.loads(ws.receive_text())["message"]
        ws.send_text('{"type": "element", "id": ":nothing", "request": 7}')
        assert json.loads(ws.receive_text())["type"] == "error"
        ws.send_text('{"type": "resync", "request": 8}')
        assert json.loads(ws.receive_text())["type"] == "snapshot"


def test_meshes_come_only_from_the_mesh_folders(monitor: Monitor) -> None:
    token = monitor.token
    with TestClient(monitor.server.app) as client:
        assert client.get(f"/api/mesh?uri=part.obj&token={token}").text == "v 0 0 0\n"
        assert client.get(f"/api/mesh?uri=../secret.obj&token={token}").status_code == 404
        assert client.get(f"/api/mesh?uri=part.txt&token={token}").status_code == 404


def test_a_bad_trace_from_the_page_is_refused_with_its_line(monitor: Monitor) -> None:
    with TestClient(monitor.server.app) as client:
        reply = client.post(
            f"/api/trace?token={monitor.token}&name=bad.jsonl",
            content=b'{"event": "task_start", "format": "skiros-trace"}\nnot json\n',
        )
        assert reply.status_code == 400 and "bad.jsonl:2: not a JSON object" in reply.json()["error"]


def test_listening_beyond_loopback_needs_a_token() -> None:
    from skiros.monitor.control import Controller
    from skiros.monitor.hub import MonitorHub
    from skiros.monitor.images import ImageStore
    from skiros.monitor.server import MonitorServer

    with pytest.raises(ValueError, match="needs a token"):
        MonitorServer(Controller(MonitorHub(), ImageStore()), host="0.0.0.0", token="")
