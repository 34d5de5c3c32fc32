"""``skiros wm serve``: open a world (in memory or on disk) and serve it until stopped.

The command line declares the options (:mod:`skiros.cli.wm`); this module does the work, so
that tests and launch files can run a server in-process too.
"""

from __future__ import annotations

import os
import re
import signal
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import zenoh

from skiros.plugins import ontology_dirs, ontology_files, plugin_manager, reasoners
from skiros.remote.errors import ConfigurationError
from skiros.remote.keys import WorldKeys, check_world_name
from skiros.remote.server import ServerLimits, WorldServer
from skiros.remote.session import DEFAULT_LISTEN, open_session, server_config
from skiros.world.ontology import OntologyCatalog
from skiros.world.scene_io import load_scene, open_persistent, scene_path
from skiros.world.store import ONTOLOGY_GRAPH, OxigraphStore
from skiros.world.world_model import WorldModel

STORES = ("memory", "oxigraph")


def default_world_name(scene: str) -> str:
    """The world name a scene is served under when none is given: its file name without suffix."""
    return check_world_name(re.sub(r"[^A-Za-z0-9_.-]", "_", Path(scene).stem) or "world")


def open_world(
    scene: str, *, store: str = "memory", path: str | os.PathLike[str] | None = None, pm: Any = None
) -> tuple[WorldModel, str]:
    """The world to serve, with every plugin's ontologies and reasoners, and a line saying where it came from.

    ``oxigraph`` keeps the world in ``path``: a new store starts from ``scene``; an existing one
    reopens as last committed (``scene`` is then not read again).
    """
    if store not in STORES:
        raise ConfigurationError(f"--store must be one of {', '.join(STORES)}, not '{store}'")
    if store == "memory" and path is not None:
        raise ConfigurationError("--path is where --store oxigraph keeps the world; the memory store has none")
    if store == "oxigraph" and path is None:
        raise ConfigurationError("--store oxigraph needs --path DIR (where the world is kept)")
    pm = pm if pm is not None else plugin_manager()
    ontologies, catalog = ontology_files(pm), OntologyCatalog(ontology_dirs(pm))
    file = str(scene_path(scene))
    if store == "memory":
        wm = load_scene(file, ontologies=ontologies, catalog=catalog)
        origin = f"scene {file}, in memory"
    else:
        disk = OxigraphStore(path)
        fresh = next(iter(disk.triples(ONTOLOGY_GRAPH)), None) is None
        if fresh:
            load_scene(file, ontologies=ontologies, catalog=catalog)  # a bad scene leaves the store empty
            wm = load_scene(file, ontologies=ontologies, catalog=catalog, store=disk)
            origin = f"scene {file}, kept in {path}"
        else:
            disk.close()
            wm = open_persistent(path)  # type: ignore[arg-type]
            origin = f"the world kept in {path} (as last committed; {scene} not read)"
    for reasoner in reasoners(pm):
        wm.add_reasoner(reasoner)
    return wm, origin


def serve(
    wm: WorldModel,
    world: str,
    *,
    listen: Sequence[str] = (DEFAULT_LISTEN,),
    connect: Sequence[str] = (),
    auth: str | os.PathLike[str] | None = None,
    read_only: Sequence[str] = (),
    limits: ServerLimits | None = None,
    zenoh_config: str | os.PathLike[str] | None = None,
    say: Callable[[str], None] = print,
    stop: threading.Event | None = None,
) -> None:
    """Serve ``wm`` as ``world`` until ``stop`` is set, SIGTERM or Ctrl-C; then close it (store flushed).

    ``say`` gets the readiness line (``serving world …``) once the server answers, and warnings.
    """
    keys = WorldKeys(world)
    listen = list(listen) or [DEFAULT_LISTEN]
    config = server_config(keys, listen=listen, connect=connect, auth=auth, read_only=read_only, extra=zenoh_config)
    session = open_session(config, f"world '{world}' on {', '.join(listen)}")
    server = WorldServer(wm, session, world, limits=limits)
    stop = stop if stop is not None else threading.Event()
    restore = stop_on_sigterm(stop)
    try:
        refuse_second(session, keys.alive, f"world '{world}'")
        warn_if_exposed(listen, auth, say, "tell the world")
        server.start()
        access = f", user/password auth ({len(read_only)} read-only user(s))" if auth else ""
        say(
            f"serving world '{world}' ({len(wm)} elements, version {wm.revision}, epoch {server.epoch}) "
            f"on {', '.join(listen)}{access}"
        )
        while not stop.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        restore()
        server.close()
        session.close()
        wm.close()


def refuse_second(session: zenoh.Session, alive: str, what: str) -> None:
    """A ConfigurationError if another server's liveliness token ``alive`` is on this Zenoh network already."""
    if any(r.ok is not None for r in session.liveliness().get(alive, timeout=0.3)):
        raise ConfigurationError(f"another server already serves {what} on this Zenoh network")


def warn_if_exposed(listen: Sequence[str], auth: object, say: Callable[[str], None], risk: str) -> None:
    """Say a warning when a server listens beyond loopback without authentication (anyone could ``risk``)."""
    if auth is None and not all(is_loopback(e) for e in listen):
        say(f"warning: listening on {', '.join(listen)} without --auth: anyone who reaches it can {risk}")


def is_loopback(endpoint: str) -> bool:
    """True if a Zenoh endpoint (``tcp/127.0.0.1:7447``) listens on this machine's loopback only."""
    host = endpoint.split("/", 1)[-1].rsplit(":", 1)[0].strip("[]")
    return host in ("127.0.0.1", "localhost", "::1") or host.startswith("127.")


def stop_on_sigterm(stop: threading.Event) -> Callable[[], None]:
    """Make SIGTERM set ``stop`` (main thread only); returns what undoes it."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())

    def undo() -> None:
        signal.signal(signal.SIGTERM, previous)

    return undo
