"""Model files (meshes) that ``skiros:meshUri`` values name, found where the world's own files put them.

A ``skiros:meshUri`` is one of:

- ``package://NAME/path/in/it.obj`` — a file inside the installed Python package ``NAME`` (a
  plugin ships its meshes in its package, like ROS's ``package://``);
- an absolute path, or a ``file://`` URI;
- a relative path, found first next to the file that states it — the ontology file of the
  element's template (``skiros:fromTemplate``), the ontology file that describes the element, or
  the scene file — then in the working folder, then in the folders given (the plugins'
  ``skiros_mesh_dirs``, the simulator's shipped models).

So a plugin that writes ``skiros:meshUri "meshes/widget.obj"`` beside ``widget.owl`` works from any
working folder. A file that is not found raises :class:`ModelFileError` naming the URI, the
element and every place looked.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Iterable
from pathlib import Path

from skiros.world import namespaces as ns
from skiros.world.errors import WorldModelError
from skiros.world.world_model import WorldModel

PACKAGE_SCHEME = "package://"


class ModelFileError(WorldModelError):
    """A model file (mesh) that cannot be found: the message names the URI and where it looked."""


def defining_file(wm: WorldModel, element: str) -> Path | None:
    """The file that states ``element``'s model: its template's ontology file, the ontology file
    that describes it (a template itself), or the scene the world was loaded from."""
    iri = wm.iri(element)
    templates = wm.related(iri, ns.FROM_TEMPLATE) if wm.exists(iri) else []
    for candidate in (*templates, iri):
        path, _ = wm.ontology.locate(candidate)
        if path:
            return Path(path)
    return wm.source


def resolve_model_uri(uri: str, *, base: Path | None = None, dirs: Iterable[str | os.PathLike[str]] = ()) -> Path:
    """The file ``uri`` names (see the module doc): ``base`` is the folder of the file that states
    it, ``dirs`` the folders to look in after the working folder."""
    if uri.startswith(PACKAGE_SCHEME):
        package, _, relative = uri.removeprefix(PACKAGE_SCHEME).partition("/")
        try:
            spec = importlib.util.find_spec(package) if package else None
        except (ImportError, ValueError):
            spec = None
        if spec is None or not spec.submodule_search_locations:
            raise ModelFileError(f"{uri}: no installed Python package '{package}' to find it in")
        path = Path(next(iter(spec.submodule_search_locations))) / relative
        if not path.is_file():
            raise ModelFileError(f"{uri}: no file {relative} in the package {package} ({path})")
        return path
    path = Path(uri.removeprefix("file://")).expanduser()
    if path.is_absolute():
        if not path.is_file():
            raise ModelFileError(f"{uri}: no such file")
        return path
    folders = [*([base] if base is not None else []), Path.cwd(), *(Path(d) for d in dirs)]
    for folder in folders:
        if (folder / path).is_file():
            return folder / path
    raise ModelFileError(f"{uri}: not found (looked in {', '.join(str(f) for f in dict.fromkeys(folders))})")


def model_path(wm: WorldModel, element: str, uri: str, dirs: Iterable[str | os.PathLike[str]] = ()) -> Path:
    """The file of ``element``'s model ``uri``: relative URIs next to the file that states them first."""
    source = defining_file(wm, element)
    try:
        return resolve_model_uri(uri, base=source.parent if source is not None else None, dirs=dirs)
    except ModelFileError as exc:
        raise ModelFileError(f"skiros:meshUri of {wm.ns.compact(wm.iri(element))}: {exc}") from None
