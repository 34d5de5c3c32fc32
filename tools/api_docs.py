"""Build the API reference (HTML, with pdoc) from the docstrings, and fail on any problem.

    python tools/api_docs.py out/api                   # skiros and the plugin libraries
    python tools/api_docs.py OUT PACKAGE [PACKAGE...]  # other packages

Every module of the packages gets a page, also where a package's ``__all__`` lists only the
names it re-exports (pdoc itself would then leave its submodules out). A problem fails the
build, with exit code 1 and one line per problem on stderr, and leaves ``OUT`` as it was:

- a warning pdoc gives (a module that does not import, an annotation it cannot parse, ...);
- a cross-reference that does not resolve: a ``:class:`/``:func:`/``:meth:`/``:mod:`/... role
  in a docstring naming something pdoc cannot link to in the reference (a typo, a moved or
  private name). Names of other libraries (``py_trees.decorators.Decorator``) are not checked.

Docstrings are reStructuredText (pdoc's ``restructuredtext`` format: ``literal``, roles, fields).
"""

from __future__ import annotations

import argparse
import builtins
import importlib
import importlib.util
import pkgutil
import re
import shutil
import sys
import tempfile
import types
import typing
import warnings
from collections.abc import Iterator, Sequence
from functools import cached_property
from pathlib import Path

import pdoc.doc
import pdoc.extract
import pdoc.render
import pdoc.render_helpers

#: skiros and the plugin libraries of this repository
PACKAGES = ("skiros", "skills", "primitives", "devices", "benchmarks")

#: a cross-reference role of a docstring: ``:class:`~skiros.world.WorldModel```
ROLE = re.compile(r"(?::py)?:(mod|func|data|const|class|meth|attr|exc|obj):`([^`]+)`")
#: a rendered ``~a.b.C`` reference that pdoc linked: shown as ``C``, as Sphinx does
TILDE_LINK = re.compile(r'<code>~(<a href="[^"]*">)(?:[\w.]+\.)?(\w+(?:\(\))?</a>)</code>')
#: a rendered ``~a.b.C`` reference to another library (not linked): shown without the ``~``
TILDE_NAME = re.compile(r"<code>~([\w.]+(?:\(\))?)</code>")


class AllSubmodules(pdoc.doc.Module):
    """A pdoc module whose submodules are all its public child modules, whatever its ``__all__``
    says (``skiros.world`` re-exports ``WorldModel`` and lists only such names)."""

    @cached_property
    def submodules(self) -> list[pdoc.doc.Module]:
        path = getattr(self.obj, "__path__", None)
        children = pkgutil.iter_modules(path, f"{self.modulename}.") if path is not None else ()
        return [AllSubmodules.from_name(c.name) for c in children if not c.name.rpartition(".")[2].startswith("_")]


def module_names(packages: Sequence[str]) -> list[str]:
    """Every public module of ``packages`` (names with a leading underscore and ``__main__`` left out)."""
    names: list[str] = []
    for package in packages:
        module = importlib.import_module(package)
        names.append(package)
        if not hasattr(module, "__path__"):
            continue
        for info in pkgutil.walk_packages(module.__path__, f"{package}."):
            if not any(part.startswith("_") for part in info.name.split(".")):
                names.append(info.name)
    return names


def _documented(namespace: pdoc.doc.Namespace) -> Iterator[pdoc.doc.Doc]:
    """The members a module or class defines itself (not the names it imports), classes' members too."""
    for member in namespace.own_members:
        yield member
        if isinstance(member, pdoc.doc.Class):
            yield from _documented(member)


def _is_external(identifier: str, packages: Sequence[str]) -> bool:
    """True for a built-in (``str``) or a name of another library (its first part a module that is
    not documented here)."""
    if "." not in identifier:
        return hasattr(builtins, identifier)
    first = identifier.split(".", 1)[0]
    if identifier.startswith(".") or first in packages:
        return False
    try:
        return importlib.util.find_spec(first) is not None
    except (ImportError, ValueError):
        return False


def broken_references(all_modules: dict[str, pdoc.doc.Module], packages: Sequence[str]) -> list[str]:
    """The cross-references of the docstrings that pdoc cannot link, as ``module:qualname: role `name```."""
    template = pdoc.render.env.get_template("module.html.jinja2")
    problems: dict[str, None] = {}  # in order, once each
    for module in all_modules.values():
        context = template.new_context({"module": module, "all_modules": all_modules})
        for _ in template.root_render_func(context):  # defines the template's is_public macro in the context
            pass
        own = [doc for doc in _documented(module) if doc.taken_from[0] == module.modulename]
        for doc in [module, *own]:
            for role, target in ROLE.findall(doc.docstring):
                identifier = target.lstrip("~").removesuffix("()")
                if _is_external(identifier, packages):
                    continue
                code = f"<code>{identifier}{'()' if role in ('func', 'meth') else ''}</code>"
                html = pdoc.render_helpers.linkify(context, code, namespace=doc.qualname, shorten=False)
                if "<a " not in html:
                    where = f"{module.modulename}:{doc.qualname}" if doc is not module else module.modulename
                    problems[f"{where}: :{role}:`{target}` does not resolve in the API reference"] = None
    return list(problems)


def build(out: Path, packages: Sequence[str] = PACKAGES) -> list[str]:
    """Render the reference of ``packages`` into ``out``; returns the problems (``out`` unchanged if any)."""
    pdoc.render.configure(docformat="restructuredtext", footer_text="skiros", show_source=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        all_modules = {name: AllSubmodules.from_name(name) for name in module_names(packages)}
        for module in all_modules.values():
            _resolve_named_tuple_fields(module.obj)
        pages = {
            name: _short_names(pdoc.render.html_module(module, all_modules)) for name, module in all_modules.items()
        }
        index = pdoc.render.html_index(all_modules)
        search = pdoc.render.search_index(all_modules)
        problems = broken_references(all_modules, packages)
    problems[:0] = [f"pdoc: {w.category.__name__}: {w.message}" for w in caught if _from_pdoc(w)]
    if problems:
        return problems
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    for name, html in pages.items():
        page = staging / f"{name.replace('.', '/')}.html"
        page.parent.mkdir(parents=True, exist_ok=True)
        page.write_text(html, encoding="utf-8")
    (staging / "index.html").write_text(index, encoding="utf-8")
    if search:
        (staging / "search.js").write_text(search, encoding="utf-8")
    if out.exists():
        shutil.rmtree(out)
    staging.rename(out)
    return []


def _short_names(html: str) -> str:
    """``:class:`~a.b.C``` shows ``C`` (pdoc keeps the ``~`` and the whole name)."""
    return TILDE_NAME.sub(r"<code>\1</code>", TILDE_LINK.sub(r"<code>\1\2</code>", html))


def _resolve_named_tuple_fields(module: types.ModuleType) -> None:
    """Evaluate the field annotations of the module's ``NamedTuple`` classes in the module.

    Python 3.11's ``typing.NamedTuple`` keeps postponed annotations (``from __future__ import
    annotations``) of its ``__new__`` as forward references without their module, which pdoc
    then cannot resolve (``Pose(position: Vector3, ...)``).
    """
    for cls in vars(module).values():
        if not (isinstance(cls, type) and issubclass(cls, tuple) and cls.__module__ == module.__name__):
            continue
        annotations = getattr(cls.__new__, "__annotations__", None)
        if annotations and any(isinstance(a, typing.ForwardRef) for a in annotations.values()):
            try:
                annotations.update(typing.get_type_hints(cls.__new__, globalns=vars(module)))
            except Exception:  # left as it is: pdoc warns, and the build fails
                pass


def _from_pdoc(warning: warnings.WarningMessage) -> bool:
    """Warnings pdoc gives about what it documents (not a library's deprecation notice on import)."""
    return "/pdoc/" in warning.filename.replace("\\", "/") or not issubclass(
        warning.category, DeprecationWarning | PendingDeprecationWarning
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="the folder of the HTML reference (replaced)")
    parser.add_argument("packages", nargs="*", default=list(PACKAGES), help="packages to document")
    args = parser.parse_args(argv)
    problems = build(args.out, args.packages)
    for problem in problems:
        print(f"error: {problem}", file=sys.stderr)
    if problems:
        print(f"error: {len(problems)} problem(s); {args.out} left as it was", file=sys.stderr)
        return 1
    print(f"API reference of {', '.join(args.packages)} in {args.out}/index.html")
    return 0


if __name__ == "__main__":
    sys.exit(main())
