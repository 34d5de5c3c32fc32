"""Reading and writing RDF files (Turtle, RDF/XML, N-Triples) with pyoxigraph.

pyoxigraph parses an order of magnitude faster than rdflib and reports syntax errors
with line and column, which :class:`~skiros.world.errors.ParseError` carries on.
Literals become Python values here, and Python values literals, in one place.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import pyoxigraph as ox

from skiros.world import namespaces as ns
from skiros.world.errors import ParseError

_FLOAT_TYPES = {ns.XSD_DOUBLE, ns.XSD_FLOAT, ns.XSD_DECIMAL}
_INT_TYPES = {
    ns.XSD_INTEGER,
    ns.XSD_INT,
    ns.XSD + "long",
    ns.XSD + "short",
    ns.XSD + "nonNegativeInteger",
    ns.XSD + "positiveInteger",
    ns.XSD + "unsignedInt",
}

Value = str | float | int | bool
_RDF_TYPE, _OWL_ONTOLOGY, _OWL_IMPORTS, _XSD_DOUBLE, _XSD_STRING = (
    ox.NamedNode(i) for i in (ns.RDF_TYPE, ns.OWL_ONTOLOGY, ns.OWL_IMPORTS, ns.XSD_DOUBLE, ns.XSD_STRING)
)


@dataclass
class ParsedFile:
    """The triples of one file with its prefixes, ontology IRI and imports. ``triples`` are
    the parser's statements as it gives them (quads of the default graph, which have the
    ``subject``, ``predicate`` and ``object`` of a triple: building 100 000 triples again costs
    as much as parsing them)."""

    path: str
    triples: list[ox.Quad | ox.Triple]
    prefixes: dict[str, str]
    ontology_iri: str | None = None
    imports: list[str] = field(default_factory=list)

    def line_of(self, iri: str) -> int | None:
        """Best-effort line number of the first mention of ``iri`` (full or prefixed) in the file."""
        return find_line(self.path, iri, self.prefixes)

    def subject_line_of(self, iri: str) -> int | None:
        """Best-effort line number where ``iri`` is declared (``X a ...``), or else where a line
        starts with it."""
        return find_line(self.path, iri, self.prefixes, at_line_start=True, typed=True) or find_line(
            self.path, iri, self.prefixes, at_line_start=True
        )


def _format_for(path: str, data: bytes) -> ox.RdfFormat:
    suffix = Path(path).suffix.lower()
    if suffix in (".nt",):
        return ox.RdfFormat.N_TRIPLES
    if suffix in (".rdf", ".xml"):
        return ox.RdfFormat.RDF_XML
    if suffix in (".ttl", ".turtle"):
        return ox.RdfFormat.TURTLE
    head = data[:512].lstrip()
    if head.startswith(b"<?xml") or head.startswith(b"<rdf:RDF"):
        return ox.RdfFormat.RDF_XML
    return ox.RdfFormat.TURTLE


def read_rdf(path: str | os.PathLike[str]) -> ParsedFile:
    """Parse an RDF file; raise :class:`~skiros.world.errors.ParseError` with file, line and column on bad syntax."""
    path = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise ParseError(f"cannot read file: {exc.strerror or exc}", path) from None
    fmt = _format_for(path, data)
    parser = ox.parse(data, format=fmt, base_iri=Path(path).resolve().as_uri())
    try:
        quads = list(parser)
    except SyntaxError as exc:
        message = str(exc)
        match = re.match(
            r"Parser error at line (\d+) (?:column|between columns) (\d+)(?: and \d+)?: (.*)",
            message,
            re.S,
        )
        if match:
            reason = re.sub(r" \(line \d+\)$", "", match.group(3).strip())
            raise ParseError(reason, path, int(match.group(1)), int(match.group(2))) from None
        raise ParseError(message, path, getattr(exc, "lineno", None), getattr(exc, "offset", None)) from None
    parsed = ParsedFile(path, quads, dict(parser.prefixes))
    rdf_type, ontology, imports = _RDF_TYPE, _OWL_ONTOLOGY, _OWL_IMPORTS
    for t in quads:
        if type(t.subject) is ox.Triple or type(t.object) is ox.Triple:
            line = next(
                (n for n, text in enumerate(data.decode("utf-8", "replace").splitlines(), 1) if "<<" in text), None
            )
            raise ParseError("RDF 1.2 triple terms (<< … >>) are not supported", path, line)
        p = t.predicate
        if p == rdf_type:
            if t.object == ontology and type(t.subject) is ox.NamedNode:
                parsed.ontology_iri = parsed.ontology_iri or t.subject.value
        elif p == imports and type(t.object) is ox.NamedNode:
            parsed.imports.append(t.object.value)
    return parsed


def find_line(
    path: str, iri: str, prefixes: dict[str, str], *, at_line_start: bool = False, typed: bool = False
) -> int | None:
    """The first line of ``path`` that mentions ``iri`` in full or prefixed form (with
    ``at_line_start``: that starts with it, where a block of statements about it begins)."""
    needles = [f"<{iri}>"]
    for prefix, namespace in prefixes.items():
        if iri.startswith(namespace) and len(iri) > len(namespace):
            needles.append(f"{prefix}:{iri[len(namespace) :]}")
    start = r"^\s*" if at_line_start else r"(?<![\w\-:])"
    pattern = re.compile(
        start
        + "(?:"
        + "|".join(re.escape(n) for n in needles)
        + r")(?![\w\-])"
        + (r"\s+(?:a|rdf:type)\b" if typed else "")
    )
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            for number, line in enumerate(handle, start=1):
                if pattern.search(line):
                    return number
    except OSError:
        return None
    return None


def term_value(term: ox.NamedNode | ox.BlankNode | ox.Literal | ox.Triple) -> str:
    """The IRI, blank-node id or lexical form of a term (a triple term, which no world holds, in N-Triples)."""
    return str(term) if isinstance(term, ox.Triple) else term.value


def to_python(literal: ox.Literal) -> Value:
    """The Python value of a literal: float, int, bool or str."""
    datatype = literal.datatype.value
    text = literal.value
    try:
        if datatype in _FLOAT_TYPES:
            return float(text)
        if datatype in _INT_TYPES:
            return int(text)
        if datatype == ns.XSD_BOOLEAN:
            return text in ("true", "1")
    except ValueError:
        return text
    return text


def literal_value(literal: ox.Literal, datatype: str | None) -> Value:
    """``coerce(to_python(literal), datatype)``, with a quick way for the common doubles and strings."""
    if datatype == ns.XSD_DOUBLE and literal.datatype == _XSD_DOUBLE:
        try:
            return float(literal.value)
        except ValueError:
            pass  # the general way says what is wrong
    elif datatype == ns.XSD_STRING and literal.datatype == _XSD_STRING and not literal.language:
        return literal.value
    return coerce(to_python(literal), datatype)


def coerce(value: object, datatype: str | None) -> Value:
    """Convert ``value`` to the Python type of an XSD ``datatype``; raise ``ValueError`` if it cannot."""
    if datatype is None or datatype in (ns.OWL + "real", ns.RDFS + "Literal"):
        if isinstance(value, (str, float, int, bool)):
            return value
        raise ValueError(f"{value!r} is not a literal value")
    if datatype in _FLOAT_TYPES:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{value!r} is not a number")
        return float(value)
    if datatype in _INT_TYPES:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ValueError(f"{value!r} is not an integer")
        return value
    if datatype == ns.XSD_BOOLEAN:
        if not isinstance(value, bool):
            raise ValueError(f"{value!r} is not a boolean")
        return value
    if datatype in (ns.XSD_STRING, ns.XSD + "anyURI", ns.RDF + "langString"):
        if not isinstance(value, str):
            raise ValueError(f"{value!r} is not a string")
        return value
    return value if isinstance(value, str) else str(value)


def to_literal(value: Value, datatype: str | None = None) -> ox.Literal:
    """The literal of a Python value, typed by ``datatype`` or by the value's own type."""
    if isinstance(value, bool):
        return ox.Literal("true" if value else "false", datatype=ox.NamedNode(ns.XSD_BOOLEAN))
    if isinstance(value, float) or datatype in _FLOAT_TYPES:
        number = float(value)
        text = (
            repr(number)
            if math.isfinite(number)
            else ("NaN" if math.isnan(number) else ("INF" if number > 0 else "-INF"))
        )
        return ox.Literal(text, datatype=ox.NamedNode(datatype if datatype in _FLOAT_TYPES else ns.XSD_DOUBLE))
    if isinstance(value, int):
        return ox.Literal(str(value), datatype=ox.NamedNode(datatype if datatype in _INT_TYPES else ns.XSD_INTEGER))
    return ox.Literal(str(value))


def write_atomically(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename, so a reader or a crash
    never sees a half-written file. A special file that exists (``/dev/null``, a pipe) is written
    to as it is: a rename would put a regular file in its place."""
    target = Path(path)
    if target.exists() and not target.is_file() and not target.is_dir():
        with target.open("wb") as handle:
            handle.write(data)
        return
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def serialize_turtle(triples: Iterable[ox.Triple], prefixes: dict[str, str]) -> bytes:
    """Turtle text of ``triples``, using ``prefixes``."""
    data = ox.serialize(triples, format=ox.RdfFormat.TURTLE, prefixes=prefixes)
    assert data is not None  # without an output file, serialize returns the bytes
    return data
