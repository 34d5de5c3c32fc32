"""``skiros validate FILE``: check an ontology or scene file before anything runs it."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from skiros.cli.common import EXIT_BAD_INPUT, console, err_console
from skiros.plugins import ontology_dirs, plugin_manager
from skiros.world import OntologyCatalog
from skiros.world.consistency import check_consistency
from skiros.world.validation import validate_file

RDF_SUFFIXES = (".owl", ".ttl", ".rdf", ".nt", ".xml")


def validate(
    file: Annotated[Path, typer.Argument(help="An ontology (.owl) or scene (.ttl) file.")],
    reasoner: Annotated[
        bool, typer.Option("--reasoner/--no-reasoner", help="Check OWL consistency with HermiT (needs Java).")
    ] = True,
) -> None:
    """Check a file: syntax (with line numbers), names against the ontology, the spatial tree,
    poses; then OWL consistency with HermiT where Java is installed. Exit code 2 on a problem."""
    if file.suffix.lower() not in RDF_SUFFIXES:
        expected = ", ".join(RDF_SUFFIXES)
        message = f"{file}: cannot validate '{file.suffix}' files (expected {expected})"
        err_console.print(f"[red]error:[/red] {escape(message)}")
        raise typer.Exit(EXIT_BAD_INPUT)
    report = validate_file(file, OntologyCatalog(ontology_dirs(plugin_manager())))
    console.print(f"[green]✓[/green] {escape(str(file))}: {report.summary}")
    if not reasoner:
        return
    result = check_consistency(report.triples)
    if result.consistent is None:
        err_console.print(f"[yellow]warning:[/yellow] {escape(result.message)}")
    elif result.consistent:
        console.print(f"[green]✓[/green] {result.message}")
    else:
        err_console.print(f"[red]error:[/red] {escape(str(file))}: {escape(result.message)}")
        raise typer.Exit(EXIT_BAD_INPUT)
