"""``skiros new plugin`` and ``skiros new skill``: start a skill plugin, add skills to it."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from skiros.cli.common import console, output_folder, plugins
from skiros.cli.scaffold import new_plugin, new_skill
from skiros.cli.task_commands import short_path

app = typer.Typer(no_args_is_help=True, help="Start a skill plugin, or add a skill to one.")


@app.command("plugin")
def plugin(
    name: Annotated[str, typer.Argument(help="The plugin's Python package name (my_cell).")],
    directory: Annotated[
        Path, typer.Option("--dir", callback=output_folder, help="The folder to make the plugin's folder in.")
    ] = Path("."),
    prefix: Annotated[str | None, typer.Option(help="The ontology's prefix (default: the name).")] = None,
    namespace: Annotated[
        str | None, typer.Option(help="The ontology's namespace IRI (default: http://example.org/skiros/NAME.owl#).")
    ] = None,
) -> None:
    """Make a skill plugin that installs and runs at once: pyproject.toml with the entry point,
    an ontology with a leaf and a compound skill, their classes, a scene, a sequence task, a
    goal task and a test of both."""
    root = new_plugin(name, directory, prefix=prefix, namespace=namespace)
    shown = escape(short_path(root))
    console.print(f"[green]✓[/green] made the plugin {escape(name)} in {shown}:")
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        console.print(f"  {escape(str(path.relative_to(root)))}")
    console.print(
        f"next: [bold]pip install -e {shown}[/bold], then [bold]pytest {shown}[/bold] and "
        f"[bold]skiros run {shown}/{escape(name)}/tasks/inspect.yaml[/bold]"
    )


@app.command("skill")
def skill(
    name: Annotated[str, typer.Argument(help="The skill's class name, CamelCase (OpenLid).")],
    plugin_dir: Annotated[
        Path, typer.Option("--plugin", file_okay=False, help="The plugin's folder (the one with pyproject.toml).")
    ] = Path("."),
    children: Annotated[
        list[str] | None,
        typer.Option("--of", help="Make a compound skill of these skills, in sequence (repeat --of)."),
    ] = None,
    target_type: Annotated[
        str, typer.Option("--type", help="The class of a leaf skill's target parameter.")
    ] = "skiros:SpatialThing",
) -> None:
    """Add a skill to a plugin made by `skiros new plugin`: its description at the end of the
    plugin's ontology and its class at the end of its skills module."""
    layout = new_skill(plugin_dir, name, children=children, target_type=target_type, pm=plugins())
    console.print(f"[green]✓[/green] added {escape(layout.prefix)}:{escape(name)}:")
    console.print(f"  its description: {escape(short_path(layout.ontology))}")
    console.print(f"  its class:       {escape(short_path(layout.skills))}")
    console.print(
        f"next: describe its conditions, then [bold]skiros validate {escape(short_path(layout.ontology))}[/bold]"
    )
