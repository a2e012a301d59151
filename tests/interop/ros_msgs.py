"""Cyclone DDS types made from our .msg files (msgs/msg/*.msg), the way a ROS 2 RMW does:
each message becomes an IDL struct named `<package>::msg::dds_::<Name>_`, fields in order,
`T[]` a sequence, `T[N]` an array. Written independently of the Rust types, so a test that
decodes our wire bytes with these checks the .msg files, the Rust types and the CDR all agree.
"""
from pathlib import Path

from cyclonedds.idl import make_idl_struct
from cyclonedds.idl import types as t

MSG_DIR = Path(__file__).resolve().parents[2] / "msgs" / "msg"

# The standard interfaces our messages use (their ROS 2 Jazzy fields).
STANDARD = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
}

PRIMITIVES = {
    "bool": bool,
    "byte": t.uint8,
    "char": t.uint8,
    "int8": t.int8,
    "uint8": t.uint8,
    "int16": t.int16,
    "uint16": t.uint16,
    "int32": t.int32,
    "uint32": t.uint32,
    "int64": t.int64,
    "uint64": t.uint64,
    "float32": t.float32,
    "float64": t.float64,
    "string": str,
}


def definition(name):
    """The .msg text of `package/Name`."""
    if name in STANDARD:
        return STANDARD[name]
    package, base = name.split("/")
    assert package == "valvetrack_msgs", name
    return (MSG_DIR / f"{base}.msg").read_text()


def fields_of(text, package):
    """(name, type) of the fields (constants and comments skipped), types package-qualified."""
    out = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line or "=" in line:
            continue
        ty, name = line.split()
        base = ty.split("[", 1)[0]
        if base not in PRIMITIVES and "/" not in base:
            ty = f"{package}/{ty}"
        out.append((name, ty))
    return out


_types = {}


def idl_type(name):
    """The Cyclone type of message `package/Name` (made once)."""
    if name not in _types:
        package, base = name.split("/")
        fields = {}
        for field, ty in fields_of(definition(name), package):
            fields[field] = field_type(ty)
        _types[name] = make_idl_struct(base, f"{package}::msg::dds_::{base}_", fields)
    return _types[name]


def field_type(ty):
    base, _, rest = ty.partition("[")
    elem = PRIMITIVES[base] if base in PRIMITIVES else idl_type(base)
    if not rest:
        return elem
    size = rest.rstrip("]")
    return t.array[elem, int(size)] if size else t.sequence[elem]
