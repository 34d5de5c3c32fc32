"""``skiros wm ...``: look into a world model from the shell."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table
from rich.tree import Tree

from skiros.cli.common import console, format_pose, load_world, output_folder
from skiros.world import WorldModel
from skiros.world.scene_io import skill_registrations

app = typer.Typer(no_args_is_help=True, help="Inspect world models (scenes).")


def frame_tree(wm: WorldModel, root: str | None = None, *, poses: bool = False, max_depth: int | None = None) -> Tree:
    """The spatial tree below ``root`` (default: the world root) as a rich Tree."""
    short = wm.ns.compact

    def node_text(e: str) -> str:
        label = wm.label(e)
        text = f"[bold]{escape(label)}[/bold]  " if label else ""
        text += f"[cyan]{short(wm.type_of(e))}[/cyan]  [dim]{short(e)}[/dim]"
        if poses:
            text += f"  [green]{format_pose(wm.local_pose(e))}[/green]"
        return text

    start = wm.iri(root) if root else wm.root
    if start is None:
        return Tree("(empty world)")
    tree = Tree(node_text(start))
    stack = [(start, tree, 0)]
    while stack:
        e, branch, depth = stack.pop()
        if max_depth is not None and depth >= max_depth:
            continue
        branches = [(child, branch.add(node_text(child)), depth + 1) for child in wm.children_of(e)]
        stack.extend(reversed(branches))
    return tree


@app.command("show")
def show(
    scene: Annotated[str, typer.Argument(help="Scene file (Turtle), or the name of a scene shipped with skiros.")],
    poses: Annotated[bool, typer.Option("--poses", help="Print each frame's pose relative to its parent.")] = False,
    root: Annotated[str | None, typer.Option(help="Show only the subtree of this element (e.g. ':lab_cell').")] = None,
    depth: Annotated[int | None, typer.Option(min=1, help="Stop this many levels below the root.")] = None,
    show_all: Annotated[
        bool, typer.Option("--all", help="Also list the skill managers' skill registrations (skiros:hasSkill).")
    ] = False,
) -> None:
    """Print the frame tree of a scene with types and labels, then the non-spatial elements."""
    wm = load_world(scene)
    if root is not None and not wm.exists(_element(wm, root)):
        raise typer.BadParameter(f"no element {root} in the scene", param_hint="--root")
    console.print(frame_tree(wm, root, poses=poses, max_depth=depth))
    hidden = set() if show_all else skill_registrations(wm)
    others = [e for e in wm.elements() if not wm.is_spatial(e) and e not in hidden]
    if others and root is None:
        console.print(f"\n[bold]{len(others)} non-spatial elements[/bold]")
        for e in others:
            label = wm.label(e)
            console.print(
                f"  {wm.ns.compact(e)}  [cyan]{wm.ns.compact(wm.type_of(e))}[/cyan]" + (f"  {label}" if label else "")
            )
    if hidden and root is None:
        console.print(f"[dim]{len(hidden)} skill registrations left out (--all lists them)[/dim]")


def _element(wm: WorldModel, name: str) -> str:
    """The IRI of ``name``, or ``name`` itself when it is not a valid name (it then exists nowhere)."""
    try:
        return wm.iri(name)
    except KeyError:
        return name


@app.command("query")
def query(
    scene: Annotated[str, typer.Argument(help="Scene file (Turtle), or the name of a shipped scene.")],
    sparql: Annotated[str, typer.Argument(help="A SPARQL query; the scene's and skiros's prefixes are predefined.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print the rows as JSON.")] = False,
) -> None:
    """Run a SPARQL query over a scene and its ontologies."""
    wm = load_world(scene)
    result = wm.sparql(sparql)
    if as_json:
        console.print_json(json.dumps(result))
        return
    if isinstance(result, bool):
        console.print("yes" if result else "no")
        return
    if not result:
        console.print("(no results)")
        return
    if isinstance(result[0], dict):
        table = Table(*result[0].keys())
        for row in result:
            table.add_row(
                *("" if v is None else (wm.ns.compact(v) if isinstance(v, str) else str(v)) for v in row.values())
            )
    else:
        table = Table("subject", "predicate", "object")
        for s, p, o in result:
            table.add_row(*(wm.ns.compact(v) if isinstance(v, str) else str(v) for v in (s, p, o)))
    console.print(table)
    console.print(f"[dim]{len(result)} rows[/dim]")


@app.command("serve")
def serve(
    scene: Annotated[str, typer.Argument(help="Scene file (Turtle), or the name of a scene shipped with skiros.")],
    store: Annotated[
        str, typer.Option(help="memory, or oxigraph: kept on disk at --path, a restart loses no commit.")
    ] = "memory",
    path: Annotated[
        Path | None,
        typer.Option(callback=output_folder, help="Folder of the oxigraph store (reopened if it exists)."),
    ] = None,
    world: Annotated[
        str | None, typer.Option(help="The world's name in the key space skiros/<world>/… (default: the scene's).")
    ] = None,
    listen: Annotated[
        list[str] | None, typer.Option("--listen", help="Zenoh endpoint to listen on (repeatable).")
    ] = None,
    connect: Annotated[
        list[str] | None, typer.Option("--connect", help="Zenoh endpoint to connect to, e.g. a router (repeatable).")
    ] = None,
    auth: Annotated[
        Path | None, typer.Option(help="Require Zenoh user/password authentication: a file of user:password lines.")
    ] = None,
    read_only: Annotated[
        list[str] | None, typer.Option("--read-only", help="A user of --auth who may ask but not tell (repeatable).")
    ] = None,
    history: Annotated[int, typer.Option(min=0, help="Commits kept for clients that missed some.")] = 2000,
    max_request_bytes: Annotated[int, typer.Option(min=1, help="Larger requests get an error reply.")] = 16 * 2**20,
    zenoh_config: Annotated[
        Path | None, typer.Option(help="A Zenoh JSON5 configuration merged under these settings (TLS, …).")
    ] = None,
    interfaces: Annotated[
        bool,
        typer.Option(
            "--interfaces/--no-interfaces",
            help="Also serve seed 003's five interfaces (generic, file, physical, perception, decision; docs/aimm.md).",
        ),
    ] = False,
) -> None:
    """Serve a world model to other processes over Zenoh until Ctrl-C or SIGTERM (see docs/remote.md).

    Loopback only unless --listen says otherwise; prints one 'serving world …' line when ready."""
    from skiros.remote.interface_services import InterfaceServices
    from skiros.remote.serve import DEFAULT_LISTEN, default_world_name, open_world
    from skiros.remote.serve import serve as serve_world
    from skiros.remote.server import ServerLimits

    name = world or default_world_name(scene)
    limits = ServerLimits(max_request_bytes=max_request_bytes, history=history)
    wm, origin = open_world(scene, store=store, path=path)
    console.print(f"[dim]{escape(origin)}[/dim]")

    def say(line: str) -> None:  # flushed: a launcher reads the readiness line from a pipe
        console.print(escape(line), soft_wrap=True)
        console.file.flush()

    serve_world(
        wm,
        name,
        listen=listen or [DEFAULT_LISTEN],
        connect=connect or [],
        auth=auth,
        read_only=read_only or [],
        limits=limits,
        zenoh_config=zenoh_config,
        say=say,
        services=[InterfaceServices()] if interfaces else [],
    )
