"""The monitor's web server: one page, its assets, a websocket per page, images, meshes, traces.

Starlette on uvicorn, in a thread of its own (:class:`MonitorServer`), so a task can run in the
caller's thread (``skiros run --monitor``) or in the controller's worker. Routes:

``GET /`` and ``/static/…``
    the page and its assets, all shipped in the package (no CDN: it works offline).
``WS /ws?token=…``
    a ``hello``, the state's ``snapshot``, then ``batch``\\es of updates; the page's requests
    (:mod:`skiros.monitor.messages`) are answered with ``reply`` or ``error`` messages.
``GET /api/image/CAMERA/CHANNEL.png``, ``GET /api/mesh?uri=…``, ``GET /api/state``, ``POST /api/trace``
    the latest camera image, a part's mesh file, the state as JSON, a trace to replay.

Every route but the page and its assets needs the token (:mod:`skiros.monitor.exposure`).
"""

from __future__ import annotations

import asyncio
import contextlib
import re
import tempfile
import threading
import time
from collections.abc import AsyncIterator, Iterable
from pathlib import Path
from typing import Any

import uvicorn
from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.requests import Request as HttpRequest
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from skiros.core.errors import SkirosError
from skiros.monitor.control import ControlError, Controller, load_replay
from skiros.monitor.exposure import LOOPBACK, is_loopback, new_token, token_ok
from skiros.monitor.hub import MonitorHub, PageQueue, encode
from skiros.monitor.images import ImageStore
from skiros.monitor.messages import MessageError, Request, parse_request

STATIC = Path(__file__).resolve().parent / "static"
MESH_SUFFIXES = (".obj", ".stl")
MAX_TRACE_BYTES = 512 * 1024 * 1024
PROTOCOL_VERSION = 1


class MonitorServer:
    """Serves a :class:`~skiros.monitor.control.Controller`'s hub (see the module docstring). ``port`` 0 picks a free one."""

    def __init__(
        self,
        controller: Controller,
        *,
        host: str = LOOPBACK,
        port: int = 8765,
        token: str | None = None,
        mesh_dirs: Iterable[str | Path] = (),
    ) -> None:
        if not is_loopback(host) and not token:
            raise ValueError(f"listening on {host} (not loopback) needs a token")
        self.controller = controller
        self.hub: MonitorHub = controller.hub
        self.images: ImageStore = controller.images
        self.host, self.port = host, port
        self.token = token or new_token()
        self.mesh_dirs = [Path(d).resolve() for d in mesh_dirs]
        self.app = Starlette(
            routes=[
                Route("/", self._index),
                Mount("/static", StaticFiles(directory=STATIC), name="static"),
                WebSocketRoute("/ws", self._websocket),
                Route("/api/image/{camera}/{channel}.png", self._image),
                Route("/api/mesh", self._mesh),
                Route("/api/state", self._state),
                Route("/api/trace", self._trace, methods=["POST"]),
            ],
            lifespan=self._lifespan,
        )
        self._server: uvicorn.Server | None = None
        self._thread: threading.Thread | None = None
        self.pages_seen = 0

    # -- lifecycle ----------------------------------------------------------------------------
    @property
    def url(self) -> str:
        host = self.host if ":" not in self.host else f"[{self.host}]"
        return f"http://{host}:{self.port}/?token={self.token}"

    def start(self, timeout: float = 10.0) -> str:
        """Serve in a background thread; returns the page's URL (with the token)."""
        config = uvicorn.Config(
            self.app, host=self.host, port=self.port, log_level="warning", ws="websockets-sansio", lifespan="on"
        )
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._server.run, name="monitor-server", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise OSError(f"the monitor could not listen on {self.host}:{self.port}")
            time.sleep(0.01)
        sockets = [s for server in self._server.servers for s in server.sockets]
        if sockets:
            self.port = sockets[0].getsockname()[1]
        return self.url

    def stop(self) -> None:
        if self._server is not None:
            self._server.should_exit = True
        if self._thread is not None:
            self._thread.join(10.0)
        self._server = self._thread = None

    @contextlib.asynccontextmanager
    async def _lifespan(self, app: Starlette) -> AsyncIterator[None]:
        flusher = asyncio.create_task(self.hub.run())
        try:
            yield
        finally:
            flusher.cancel()

    # -- http ---------------------------------------------------------------------------------
    def _allowed(self, request: HttpRequest | WebSocket) -> bool:
        return token_ok(self.token, request.query_params, request.headers)

    async def _index(self, request: HttpRequest) -> Response:
        return FileResponse(STATIC / "index.html", headers={"cache-control": "no-store"})

    async def _image(self, request: HttpRequest) -> Response:
        if not self._allowed(request):
            return _refused()
        png = await run_in_threadpool(self.images.png, request.path_params["camera"], request.path_params["channel"])
        if png is None:
            return JSONResponse({"error": "no such camera image"}, status_code=404)
        return Response(png, media_type="image/png", headers={"cache-control": "no-store"})

    async def _mesh(self, request: HttpRequest) -> Response:
        if not self._allowed(request):
            return _refused()
        uri = request.query_params.get("uri", "")
        path = self.find_mesh(uri)
        if path is None:
            return JSONResponse({"error": f"no mesh file {uri!r} in the mesh folders"}, status_code=404)
        return FileResponse(path, media_type="text/plain")

    def find_mesh(self, uri: str) -> Path | None:
        """A mesh file inside one of the mesh folders (never elsewhere: no ``..`` escapes)."""
        raw = uri.removeprefix("file://")
        if not raw or not raw.lower().endswith(MESH_SUFFIXES):
            return None
        for folder in self.mesh_dirs:
            candidate = (folder / raw).resolve()
            if candidate.is_file() and candidate.is_relative_to(folder):
                return candidate
        return None

    async def _state(self, request: HttpRequest) -> Response:
        if not self._allowed(request):
            return _refused()
        self.hub.flush()
        return Response(self.hub.snapshot_text(), media_type="application/json")

    async def _trace(self, request: HttpRequest) -> Response:
        if not self._allowed(request):
            return _refused()
        body = await request.body()
        if len(body) > MAX_TRACE_BYTES:
            return JSONResponse({"error": "trace too large"}, status_code=413)
        name = request.query_params.get("name", "trace.jsonl")
        try:
            replay = await run_in_threadpool(_replay_of_text, body, name, self.controller.pm)
            self.controller.open_replay(replay)
        except (SkirosError, ControlError, ValueError) as exc:
            return JSONResponse({"error": re.sub(rf"\S*{_TEMP_NAME}", name, str(exc))}, status_code=400)
        return JSONResponse({"events": len(replay.events), "duration": replay.duration, "name": name})

    # -- websocket ------------------------------------------------------------------------------
    async def _websocket(self, websocket: WebSocket) -> None:
        if not self._allowed(websocket):
            await websocket.close(code=4401)
            return
        await websocket.accept()
        self.pages_seen += 1
        await websocket.send_text(encode(self._hello()))
        page = self.hub.connect()
        sender = asyncio.create_task(_send(websocket, page))
        try:
            while True:
                message = await websocket.receive()
                if message["type"] == "websocket.disconnect":
                    break
                text = message.get("text")
                if text is None:
                    page.offer(encode({"type": "error", "message": "send JSON text frames"}), self.hub.snapshot_text)
                    continue
                page.offer(encode(await self._answer(text, page)), self.hub.snapshot_text)
        except WebSocketDisconnect:
            pass
        finally:
            self.hub.disconnect(page)
            sender.cancel()

    def _hello(self) -> dict[str, Any]:
        c = self.controller
        mode = "replay" if c.replay is not None else ("live" if c.tm is not None else "idle")
        return {"type": "hello", "version": PROTOCOL_VERSION, "mode": mode, "server_time": time.time()}

    async def _answer(self, text: str, page: PageQueue) -> dict[str, Any]:
        try:
            request = parse_request(text)
        except MessageError as exc:
            return {"type": "error", "message": str(exc), "request": exc.request}
        try:
            return await self._do(request, page)
        except ControlError as exc:
            return {"type": "error", "message": str(exc), "request": request.request, "to": request.type}
        except Exception as exc:  # a bug must cost this request, not the server
            return {"type": "error", "message": f"{type(exc).__name__}: {exc}", "request": request.request}

    async def _do(self, request: Request, page: PageQueue) -> dict[str, Any]:
        reply: dict[str, Any] = {"type": "reply", "to": request.type, "request": request.request}
        if request.type == "resync":
            page.offer(self.hub.snapshot_text(), self.hub.snapshot_text)
            return reply
        if request.type == "element":  # read in the loop's thread, where the state changes
            world = self.hub.state.world
            detail = world.detail(request.fields["id"]) if world is not None else None
            if detail is None:
                raise ControlError(f"no element {request.fields['id']} in the world model")
            reply["element"] = detail
            return reply
        return await run_in_threadpool(self.controller.handle, request)


_TEMP_NAME = "monitor-trace-upload.jsonl"


def _replay_of_text(body: bytes, name: str, pm: Any) -> Any:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / _TEMP_NAME
        path.write_bytes(body)
        replay = load_replay(path, pm)
    replay.name = name
    return replay


async def _send(websocket: WebSocket, page: PageQueue) -> None:
    with contextlib.suppress(Exception):  # the page went away: the receive loop ends it
        while True:
            await websocket.send_text(await page.queue.get())


def _refused() -> Response:
    return JSONResponse({"error": "missing or wrong token (?token=… or the X-Skiros-Token header)"}, status_code=401)
