"""``skiros validate FILE``: check an ontology, scene or task file before anything runs it."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import pluggy
import typer
from rich.markup import escape

from skiros.cli.common import EXIT_BAD_INPUT, console, err_console, plugins
from skiros.cli.task_commands import short_path, task_manager
from skiros.plugins import ontology_dirs
from skiros.skill import SkillManager
from skiros.skill.description import load_description, skill_classes_in
from skiros.world import Ontology, OntologyCatalog, WorldModel
from skiros.world.consistency import check_consistency
from skiros.world.validation import validate_file

RDF_SUFFIXES = (".owl", ".ttl", ".rdf", ".nt", ".xml")
TASK_SUFFIXES = (".yaml", ".yml")


def validate(
    file: Annotated[Path, typer.Argument(help="An ontology (.owl), scene (.ttl) or task (.yaml) file.")],
    reasoner: Annotated[
        bool, typer.Option("--reasoner/--no-reasoner", help="Check OWL consistency with HermiT (needs Java).")
    ] = True,
) -> None:
    """Check a file: syntax (with line numbers), names against the ontology, the spatial tree,
    poses; then OWL consistency with HermiT where Java is installed. A task file is checked
    fully without running: schema, skills, parameters, remaps, types against its scene.
    Exit code 2 on a problem."""
    if file.suffix.lower() in TASK_SUFFIXES:
        validate_task(file)
        return
    if file.suffix.lower() not in RDF_SUFFIXES:
        expected = ", ".join(RDF_SUFFIXES + TASK_SUFFIXES)
        message = f"{file}: cannot validate '{file.suffix}' files (expected {expected})"
        err_console.print(f"[red]error:[/red] {escape(message)}")
        raise typer.Exit(EXIT_BAD_INPUT)
    pm = plugins()
    report = validate_file(file, OntologyCatalog(ontology_dirs(pm)))
    summary = report.summary
    if report.kind == "ontology":
        summary += skills_summary(file, pm)
    console.print(f"[green]✓[/green] {escape(str(file))}: {escape(summary)}")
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


def skills_summary(file: Path, pm: pluggy.PluginManager) -> str:
    """Check the skill descriptions of an ontology file exactly as a skill manager loading them
    does (classes, properties, parameters, operators; raises
    :class:`~skiros.skill.description.SkillDescriptionError` with file and line), and the
    installed plugins' implementations of them; their summary."""
    onto = Ontology.load([file], OntologyCatalog([file.parent, *ontology_dirs(pm)]))
    described = skill_classes_in(onto, file)
    if not described:
        return ""
    for iri in described:
        load_description(onto, iri)
    wm = WorldModel(onto)
    implementations = [impl for found in pm.hook.skiros_skills() for impl in (found or ())]
    mine = [impl for impl in implementations if _describes(wm, impl, described)]
    SkillManager(wm, "validate").load(mine)
    names = ", ".join(wm.ns.compact(iri) for iri in described)
    implemented = {wm.iri(impl.description) for impl in mine}
    missing = [wm.ns.compact(iri) for iri in described if iri not in implemented]
    text = (
        f"; {len(described)} skill description(s) ({names}) load, {len(implemented)} implemented by installed plugins"
    )
    return text + (f" (not implemented by any: {', '.join(missing)})" if missing else "")


def _describes(wm: WorldModel, impl: object, described: list[str]) -> bool:
    """Whether the skill class ``impl`` names one of the ``described`` descriptions."""
    name = getattr(impl, "description", "")
    try:
        return bool(name) and wm.iri(name) in described
    except KeyError:  # a prefix this file does not know: another plugin's skill
        return False


def validate_task(file: Path) -> None:
    """Load the task's scene and skills and build its tree (every check of a run), run nothing."""
    tm, task = task_manager(file, trace=False)
    tm.validate(task)
    steps = task.steps()
    skills = ", ".join(dict.fromkeys(step.skill for step in steps))
    variables = ", ".join([*task.params, *task.aliases]) or "none"
    console.print(
        f"[green]✓[/green] {escape(str(file))}: task {escape(repr(task.name))}, {len(steps)} skill steps "
        f"({escape(skills)}), variables: {escape(variables)}, scene {escape(short_path(task.scene))}"
    )
