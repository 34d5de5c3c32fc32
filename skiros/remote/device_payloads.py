"""Payloads of the device key space: a JSON header, and numpy arrays as raw bytes.

A request or reply under ``skiros/<world>/sim/…`` is a Zenoh payload holding the bytes of its
arrays one after the other, and an attachment holding one JSON object, the header:
``{"format": 1, …fields…, "arrays": [{"name", "dtype", "shape"}, …]}`` (the arrays in payload
order, little-endian, C order). Camera images and trajectories travel as raw bytes (a 640×480
RGB-D frame with its segmentation is 3.4 MB), never as JSON lists. Error replies are one JSON
object in the payload, as in the world model's key space.

The device interfaces' own dataclasses (``JointTrajectory``, ``RGBDFrame``, ``CameraIntrinsics``,
``Motion``, ``OperatorReport``, …) are encoded generically from their fields and type hints:
arrays go to the payload, poses are ``[x, y, z, qx, qy, qz, qw]``, tuples lists, enums their
value. Decoding checks every field against its hint and says which one is wrong. Floats are
written with Python's shortest round-trip repr, so a value read back is bit-for-bit the value
sent (a remote run computes on exactly the numbers an in-process one would).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, TypeVar

import numpy as np

from skiros.remote.errors import DeviceRequestError
from skiros.world.pose import Pose

#: the header format version; a payload of another version is refused
FORMAT = 1
#: the array types a payload may hold
DTYPES = frozenset({"bool", "uint8", "int8", "uint16", "int16", "uint32", "int32", "int64", "float32", "float64"})

T = TypeVar("T")


@dataclass
class Message:
    """A decoded payload: the header's fields and the arrays by name."""

    header: dict[str, Any]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)


def encode(header: Mapping[str, Any], arrays: Mapping[str, np.ndarray] | None = None) -> tuple[bytes, bytes]:
    """``(attachment, payload)``: the JSON header (``format`` and the array list added) and the arrays' bytes."""
    specs, blobs = [], []
    for name, array in (arrays or {}).items():
        data = np.ascontiguousarray(array)
        if data.dtype.name not in DTYPES:
            raise DeviceRequestError(
                f"array '{name}' of type {data.dtype} cannot be sent (types: {', '.join(sorted(DTYPES))})"
            )
        if data.dtype.byteorder == ">":
            data = data.astype(data.dtype.newbyteorder("<"))
        specs.append({"name": name, "dtype": data.dtype.name, "shape": list(data.shape)})
        blobs.append(data.tobytes())
    text = json.dumps({"format": FORMAT, **header, "arrays": specs}, separators=(",", ":"), ensure_ascii=False)
    return text.encode(), b"".join(blobs)


def decode(attachment: bytes | None, payload: bytes, what: str) -> Message:
    """A payload read back and checked; a :class:`~skiros.remote.errors.DeviceRequestError` names ``what`` it
    was and what is wrong with it."""
    if not attachment:
        raise DeviceRequestError(f"{what}: no header (a JSON object in the Zenoh attachment)")
    try:
        header = json.loads(attachment.decode("utf-8"))
    except UnicodeDecodeError:
        raise DeviceRequestError(f"{what}: the header is not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise DeviceRequestError(f"{what}: the header is not JSON ({exc.msg} at character {exc.pos})") from None
    if not isinstance(header, dict):
        raise DeviceRequestError(f"{what}: the header must be a JSON object, not {type(header).__name__}")
    if header.pop("format", None) != FORMAT:
        raise DeviceRequestError(f"{what}: the header's format is not the supported format {FORMAT}")
    specs = header.pop("arrays", [])
    if not isinstance(specs, list):
        raise DeviceRequestError(f"{what}: 'arrays' must be a list of {{name, dtype, shape}}")
    arrays: dict[str, np.ndarray] = {}
    offset = 0
    for i, spec in enumerate(specs):
        name, dtype, shape = _array_spec(spec, f"{what}: array {i}")
        count = math.prod(shape)
        size = count * np.dtype(dtype).itemsize
        if offset + size > len(payload):
            raise DeviceRequestError(
                f"{what}: array '{name}' ({dtype} {shape}) needs {size} bytes, the payload has {len(payload) - offset} left"
            )
        data = np.frombuffer(payload, dtype=np.dtype(dtype).newbyteorder("<"), count=count, offset=offset)
        arrays[name] = data.reshape(shape).astype(dtype, copy=True)  # native order, writable
        offset += size
    if offset != len(payload):
        raise DeviceRequestError(f"{what}: the payload has {len(payload) - offset} bytes more than its arrays")
    return Message(header, arrays)


def _array_spec(spec: Any, what: str) -> tuple[str, str, tuple[int, ...]]:
    if not isinstance(spec, dict) or set(spec) != {"name", "dtype", "shape"}:
        raise DeviceRequestError(f"{what}: must be an object with exactly 'name', 'dtype' and 'shape'")
    name, dtype, shape = spec["name"], spec["dtype"], spec["shape"]
    if not isinstance(name, str) or not name:
        raise DeviceRequestError(f"{what}: 'name' must be a non-empty string")
    if dtype not in DTYPES:
        raise DeviceRequestError(f"{what}: dtype {dtype!r:.40} is not one of {', '.join(sorted(DTYPES))}")
    if not isinstance(shape, list) or not all(type(n) is int and 0 <= n < 2**31 for n in shape) or len(shape) > 8:
        raise DeviceRequestError(f"{what}: 'shape' must be a list of at most 8 non-negative integers")
    return name, dtype, tuple(shape)


def error_reply(kind: str, message: str) -> bytes:
    """The JSON payload of an error reply: ``kind`` is ``device``, ``value``, ``request`` or ``internal``."""
    return json.dumps({"format": FORMAT, "error": {"type": kind, "message": message}}, ensure_ascii=False).encode()


def read_error(data: bytes) -> tuple[str, str]:
    """``(kind, message)`` of an error reply (``internal`` with the raw bytes when it cannot be read)."""
    try:
        error = json.loads(data.decode("utf-8"))["error"]
        return str(error["type"]), str(error["message"])
    except (UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError):
        return "internal", f"unreadable error reply {data[:200]!r}"


# -- the interfaces' dataclasses ----------------------------------------------------------------
def fields_of(obj: Any, arrays: dict[str, np.ndarray], prefix: str = "") -> dict[str, Any]:
    """The JSON fields of a dataclass instance; its arrays are added to ``arrays`` (named ``prefix`` + field)."""
    if not dataclasses.is_dataclass(obj) or isinstance(obj, type):
        raise TypeError(f"{obj!r:.60} is not a dataclass instance")
    return {f.name: _to_json(getattr(obj, f.name), arrays, prefix + f.name) for f in dataclasses.fields(obj)}


def _to_json(value: Any, arrays: dict[str, np.ndarray], name: str) -> Any:
    if isinstance(value, np.ndarray):
        arrays[name] = value
        return {"array": name}
    if isinstance(value, Pose):
        return pose_to_list(value)
    if isinstance(value, Enum):
        return value.value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return fields_of(value, arrays, name + ".")
    if isinstance(value, tuple | list):
        return [_to_json(v, arrays, f"{name}.{i}") for i, v in enumerate(value)]
    if isinstance(value, dict):
        return {str(k): _to_json(v, arrays, f"{name}.{k}") for k, v in value.items()}
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, str | int | float | bool):
        return value
    raise TypeError(f"field '{name}': {type(value).__name__} cannot be sent")


def build(cls: type[T], data: Any, arrays: Mapping[str, np.ndarray], what: str) -> T:
    """An instance of the dataclass ``cls`` from its JSON fields (and arrays), every field checked against its type hint."""
    if not isinstance(data, dict):
        raise DeviceRequestError(f"{what}: must be an object of {cls.__name__}'s fields")
    hints, fields = _shape(cls)  # type: ignore[arg-type]  # a class is hashable
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise DeviceRequestError(f"{what}: unknown field(s) {', '.join(unknown)} of {cls.__name__}")
    values: dict[str, Any] = {}
    for name, f in fields.items():
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise DeviceRequestError(f"{what}: missing field '{name}' of {cls.__name__}")
            continue
        values[name] = _from_json(data[name], hints[name], arrays, f"{what}.{name}")
    try:
        return cls(**values)
    except (ValueError, TypeError) as exc:
        raise DeviceRequestError(f"{what}: not a valid {cls.__name__}: {exc}") from None


@functools.cache
def _shape(cls: Any) -> tuple[dict[str, Any], dict[str, dataclasses.Field[Any]]]:
    """A dataclass's type hints and fields (resolved once: resolving hints compiles their text)."""
    return typing.get_type_hints(cls), {f.name: f for f in dataclasses.fields(cls)}


def _from_json(value: Any, hint: Any, arrays: Mapping[str, np.ndarray], what: str) -> Any:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any or hint is object:
        return value
    if origin is types.UnionType or origin is typing.Union:
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in (a for a in args if a is not type(None)):
            try:
                return _from_json(value, arg, arrays, what)
            except DeviceRequestError as exc:
                errors.append(str(exc))
        raise DeviceRequestError(errors[0] if len(errors) == 1 else f"{what}: {value!r:.60} fits none of {hint}")
    if hint is np.ndarray:
        key = value.get("array") if isinstance(value, dict) and set(value) == {"array"} else None
        if not isinstance(key, str) or key not in arrays:
            raise DeviceRequestError(f'{what}: must name one of the payload\'s arrays ({{"array": name}})')
        return arrays[key]
    if hint is Pose:
        return pose_from(value, what)
    if isinstance(hint, type) and issubclass(hint, Enum):
        try:
            return hint(value)
        except ValueError:
            known = ", ".join(str(m.value) for m in hint)
            raise DeviceRequestError(f"{what}: {value!r:.40} is not one of {known}") from None
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return build(hint, value, arrays, what)
    if origin is tuple:
        if not isinstance(value, list):
            raise DeviceRequestError(f"{what}: must be a list, not {type(value).__name__}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_from_json(v, args[0], arrays, f"{what}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise DeviceRequestError(f"{what}: must have {len(args)} items, not {len(value)}")
        return tuple(_from_json(v, a, arrays, f"{what}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if origin is dict or hint is dict:
        if not isinstance(value, dict):
            raise DeviceRequestError(f"{what}: must be an object, not {type(value).__name__}")
        item = args[1] if len(args) == 2 else Any
        return {k: _from_json(v, item, arrays, f"{what}.{k}") for k, v in value.items()}
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise DeviceRequestError(f"{what}: must be a number, not {type(value).__name__} {value!r:.40}")
        return float(value)
    if hint in (int, str, bool):
        if not isinstance(value, hint) or (hint is int and isinstance(value, bool)):
            raise DeviceRequestError(f"{what}: must be {hint.__name__}, not {type(value).__name__} {value!r:.40}")
        return value
    raise DeviceRequestError(f"{what}: values of type {hint} cannot be read")


def pose_to_list(pose: Pose) -> list[float]:
    """``[x, y, z, qx, qy, qz, qw]``."""
    return [float(v) for v in (*pose.position, *pose.orientation)]


def pose_from(value: Any, what: str) -> Pose:
    """A pose from ``[x, y, z, qx, qy, qz, qw]``; a DeviceRequestError if it is not one."""
    if (
        not isinstance(value, list)
        or len(value) != 7
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    ):
        raise DeviceRequestError(f"{what}: a pose is a list of 7 numbers [x, y, z, qx, qy, qz, qw]")
    try:
        return Pose(tuple(float(v) for v in value[:3]), tuple(float(v) for v in value[3:]))  # type: ignore[arg-type]
    except ValueError as exc:
        raise DeviceRequestError(f"{what}: {exc}") from None
