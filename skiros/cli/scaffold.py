"""Scaffolding for plugin authors: ``skiros new plugin`` and ``skiros new skill``.

:func:`new_plugin` writes a package that installs and runs at once (``pip install -e`` then
``pytest``): ``pyproject.toml`` with the entry point, an ontology with a leaf skill (parameters,
pre-, hold- and post-conditions) and a compound skill, their Python classes, the plugin's hooks,
a scene that imports the ontology, a sequence task, a goal task and a test of both. The files
come from ``skiros/cli/templates/plugin`` (package data): ``{{name}}``-style fields filled in,
``__package__`` in a path replaced by the package name.

:func:`new_skill` adds a skill to such a package: its description at the end of the ontology
file and its class at the end of the skills module, both named in the package's
``[tool.skiros]`` table. Nothing is half-written: a new package is written to a temporary folder
and moved into place; a new skill's two files are checked and written together.
"""

from __future__ import annotations

import importlib.util
import keyword
import re
import shutil
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from skiros.core.errors import SkirosError

if TYPE_CHECKING:
    import pluggy

TEMPLATES = Path(__file__).with_name("templates")
PACKAGE_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
PREFIX = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")
SKILL_NAME = re.compile(r"^[A-Z][A-Za-z0-9]*$")
SKILL_CHILD = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*:[A-Za-z_][A-Za-z0-9_]*$")


class ScaffoldError(SkirosError):
    """A plugin or skill that cannot be made as asked (a bad name, a folder that exists...)."""


def render(text: str, fields: dict[str, str]) -> str:
    """``text`` with every ``{{key}}`` of ``fields`` filled in."""
    for key, value in fields.items():
        text = text.replace("{{" + key + "}}", value)
    left = re.search(r"\{\{(\w+)\}\}", text)
    if left:  # a template naming a field nobody fills: a bug of the templates, said plainly
        raise ScaffoldError(f"template field {{{{{left.group(1)}}}}} has no value")
    return text


def check_package_name(name: str) -> None:
    """A plugin's name is its Python package: lower case, a valid identifier, not taken."""
    if not PACKAGE_NAME.match(name) or keyword.iskeyword(name):
        raise ScaffoldError(
            f"'{name}' is not a valid plugin name: use a Python package name (lower-case letters, digits and _, "
            "starting with a letter), such as my_cell"
        )
    if importlib.util.find_spec(name) is not None:
        raise ScaffoldError(f"'{name}' is already an importable module here; choose another name")


def new_plugin(name: str, directory: Path, *, prefix: str | None = None, namespace: str | None = None) -> Path:
    """Write the plugin package ``name`` into ``directory/name`` (which must not exist); returns it.

    ``prefix`` (default: the name) is the ontology's prefix in Turtle and task files, ``namespace``
    (default ``http://example.org/skiros/NAME.owl#``) the IRI its classes and properties start with."""
    check_package_name(name)
    prefix = prefix or name
    if not PREFIX.match(prefix):
        raise ScaffoldError(f"'{prefix}' is not a valid prefix (letters, digits, _ and -, starting with a letter)")
    namespace = namespace or f"http://example.org/skiros/{name}.owl#"
    if not re.match(r"^[a-z][a-z0-9+.-]*://\S+[#/]$", namespace):
        raise ScaffoldError(f"'{namespace}' is not a namespace IRI: it ends with # or / (http://example.org/x.owl#)")
    target = directory / name
    if target.exists():
        raise ScaffoldError(f"{target} exists; choose another name or folder (--dir)")
    if directory.exists() and not directory.is_dir():
        raise ScaffoldError(f"{directory} is a file, not a folder")
    ontology_iri = namespace.rstrip("#/")
    fields = {
        "name": name,
        "dist": name.replace("_", "-"),
        "prefix": prefix,
        "namespace": namespace,
        "ontology_iri": ontology_iri,
        "scene_iri": f"{ontology_iri.removesuffix('.owl')}/scenes/cell",
        "scene_namespace": f"{ontology_iri.removesuffix('.owl')}/scenes/cell#",
    }
    directory.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=directory))
    try:
        source = TEMPLATES / "plugin"
        for template in sorted(source.rglob("*.tmpl")):
            relative = str(template.relative_to(source)).removesuffix(".tmpl").replace("__package__", name)
            out = staging / relative
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(render(template.read_text(encoding="utf-8"), fields), encoding="utf-8")
        staging.rename(target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return target


@dataclass(frozen=True)
class PluginLayout:
    """Where a plugin keeps what ``skiros new skill`` edits (its ``[tool.skiros]`` table)."""

    root: Path
    ontology: Path
    skills: Path
    prefix: str
    namespace: str

    @classmethod
    def read(cls, root: Path) -> PluginLayout:
        """The layout in ``root/pyproject.toml``; a :class:`ScaffoldError` saying what is missing."""
        project = root / "pyproject.toml"
        if not project.is_file():
            raise ScaffoldError(f"{root} has no pyproject.toml: give the folder of a plugin made by skiros new plugin")
        try:
            table = tomllib.loads(project.read_text(encoding="utf-8")).get("tool", {}).get("skiros")
        except tomllib.TOMLDecodeError as exc:
            raise ScaffoldError(f"{project}: not valid TOML: {exc}") from None
        keys = ("ontology", "skills", "prefix", "namespace")
        if not isinstance(table, dict) or any(not isinstance(table.get(k), str) for k in keys):
            raise ScaffoldError(
                f"{project} has no [tool.skiros] table with {', '.join(keys)} (skiros new plugin writes one)"
            )
        layout = cls(root, root / table["ontology"], root / table["skills"], table["prefix"], table["namespace"])
        for path in (layout.ontology, layout.skills):
            if not path.is_file():
                raise ScaffoldError(f"{project}: [tool.skiros] names {path}, which is not a file")
        return layout


def new_skill(
    root: Path,
    name: str,
    *,
    children: list[str] | None = None,
    target_type: str = "skiros:SpatialThing",
    pm: pluggy.PluginManager | None = None,
) -> PluginLayout:
    """Add the skill ``name`` to the plugin in ``root``: a leaf skill with a ``target`` of class
    ``target_type``, or with ``children`` (prefixed skill names) a compound skill that runs them
    in sequence. The class and the children must be known to the plugin's ontology, what it
    imports, or the ontology files of ``pm``'s plugins (default: the installed ones). Returns the
    layout (the two files written)."""
    from skiros.world.errors import ParseError
    from skiros.world.rdf_io import read_rdf

    if not SKILL_NAME.match(name):
        raise ScaffoldError(f"'{name}' is not a valid skill name: use CamelCase letters and digits, such as OpenLid")
    layout = PluginLayout.read(root)
    ontology_text = layout.ontology.read_text(encoding="utf-8")
    skills_text = layout.skills.read_text(encoding="utf-8")
    if re.search(rf"^{re.escape(layout.prefix)}:{name}\s", ontology_text, re.M) or f"{layout.namespace}{name}>" in (
        ontology_text
    ):
        raise ScaffoldError(f"{layout.ontology} already describes {layout.prefix}:{name}")
    if re.search(rf"^class {name}\b", skills_text, re.M):
        raise ScaffoldError(f"{layout.skills} already has a class {name}")
    if not re.match(r"^[A-Za-z][A-Za-z0-9_-]*:[A-Za-z_][A-Za-z0-9_]*$", target_type):
        raise ScaffoldError(f"--type {target_type}: give a prefixed class name such as skiros:Container")
    for child in children or ():
        if not SKILL_CHILD.match(child):
            raise ScaffoldError(f"--of {child}: give a prefixed skill name such as {layout.prefix}:Inspect")
    words = re.sub(r"(?<!^)(?=[A-Z])", " ", name).lower()
    local = target_type.split(":", 1)[1]
    fields = {
        "skill": name,
        "prefix": layout.prefix,
        "label": words,
        "comment": f"{words[:1].upper()}{words[1:]}",
        "target_type": target_type,
        "type_local": re.sub(r"[^A-Za-z0-9]", "_", local).lower(),
        "type_label": re.sub(r"(?<!^)(?=[A-Z])", " ", local).lower(),
        "children_text": ", ".join(children or ()),
        "children_code": "\n".join(f'            skill("{child}"),' for child in children or ()),
    }
    kind = "compound" if children else "leaf"
    new_ontology = (
        ontology_text.rstrip("\n") + "\n" + render((TEMPLATES / "skill" / f"{kind}.owl.tmpl").read_text(), fields)
    )
    new_skills = skills_text.rstrip("\n") + "\n" + render((TEMPLATES / "skill" / f"{kind}.py.tmpl").read_text(), fields)
    check = layout.ontology.with_name(f".{layout.ontology.name}.new")
    try:
        check.write_text(new_ontology, encoding="utf-8")
        read_rdf(check)  # the ontology still parses (a prefix the file does not declare would not)
        _check_names(check, layout, None if children else target_type, children or [], pm)
    except ParseError as exc:
        raise ScaffoldError(f"{layout.ontology}: the new description would not parse: {exc.reason}") from None
    finally:
        check.unlink(missing_ok=True)
    _write_both(layout.ontology, new_ontology, layout.skills, new_skills)
    return layout


def _check_names(
    ontology_file: Path,
    layout: PluginLayout,
    target_type: str | None,
    children: list[str],
    pm: pluggy.PluginManager | None,
) -> None:
    """Refuse a ``--type`` that names no class and an ``--of`` that names no skill (a
    ``skiros:Skill`` subclass) of the plugin's ontology (as it would be), its imports and the
    plugins' ontology files: the description would not load otherwise."""
    from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
    from skiros.world import Ontology, OntologyCatalog, UnknownNameError
    from skiros.world import namespaces as ns
    from skiros.world.namespaces import Namespaces

    pm = pm if pm is not None else plugin_manager(on_error=lambda _name, _exc: None)
    own = layout.ontology.resolve()
    others = [f for f in ontology_files(pm) if Path(f).resolve() != own]  # the plugin itself, installed: as it was
    onto = Ontology.load([ontology_file, *others], OntologyCatalog([ontology_file.parent, *ontology_dirs(pm)]))
    names = Namespaces(onto.prefixes)
    wanted = [("--type", target_type, "class")] if target_type else []
    wanted += [("--of", child, "skill") for child in children]
    for option, name, kind in wanted:
        try:
            iri = names.expand(name)
        except UnknownNameError as exc:
            raise ScaffoldError(f"{option} {name}: {exc.args[0]}") from None
        if kind == "skill" and onto.is_class(iri) and not onto.is_subclass(iri, ns.SKIROS + "Skill"):
            raise ScaffoldError(f"{option} {name}: a class, but not a skill (a subclass of skiros:Skill)")
        if not onto.is_class(iri):
            where = f"{layout.ontology.name}, what it imports or an installed plugin's ontology"
            raise ScaffoldError(f"{option} {name}: no {kind} of that name in {where}{onto.suggest(iri)}")


def _write_both(first: Path, first_text: str, second: Path, second_text: str) -> None:
    """Write two files, each through a temporary file and a rename; the first is restored if the
    second cannot be written."""
    old = first.read_text(encoding="utf-8")
    _replace(first, first_text)
    try:
        _replace(second, second_text)
    except BaseException:
        _replace(first, old)
        raise


def _replace(path: Path, text: str) -> None:
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_text(text, encoding="utf-8")
    temporary.replace(path)
