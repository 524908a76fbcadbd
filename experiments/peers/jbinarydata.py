"""DualSPHysics' binary container (JBinaryData, the .bi4 files): a writer and a reader.

Written from reading DualSPHysics 5.4's src/source/JBinaryData.cpp (at ef3721a);
nothing of it is copied. The layout, little-endian, 32-bit sizes (si64 = 0):

  header (64 bytes, JBinaryData::MakeFileHead / StHeadFmtBin): titu[60] =
    "#FileJBD " + the root item's name, blank-padded to 58 chars, '\\n' at 58,
    0 at 59; byteorder (0 little-endian, Functions.h TpByteOrder); si64; 2 unused.
  item (InItem / InItemBase): uint size of the definition, then the definition:
    str "\\nITEM\\n", str name, bool hide, bool hidevalues, str fmtfloat,
    str fmtdouble, uint narrays, uint nitems, uint size of the values block;
    then the values block (SaveValues: str "\\nVALUES", uint count, each
    value as str name, int type, data: InValue), the arrays, the sub-items.
  array (InArray / InArrayBase): uint size of the definition, then str
    "\\nARRAY", str name, bool hide, int type, uint count, uint size of the
    data; then the data (count values of the type; text arrays are strs).
  str = uint length + bytes; bool = int 0/1 (InBool). Types: JBinaryDataDef::TpData.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# JBinaryData.h JBinaryDataDef::TpData; numpy dtype of one value and components per value
TYPES = {"text": 1, "bool": 2, "char": 3, "uchar": 4, "short": 5, "ushort": 6, "int": 7, "uint": 8,
         "llong": 9, "ullong": 10, "float": 11, "double": 12, "int3": 20, "uint3": 21, "float3": 22,
         "double3": 23}
NAMES = {v: k for k, v in TYPES.items()}
_DTYPE = {"bool": ("<i4", 1), "char": ("i1", 1), "uchar": ("u1", 1), "short": ("<i2", 1), "ushort": ("<u2", 1),
          "int": ("<i4", 1), "uint": ("<u4", 1), "llong": ("<i8", 1), "ullong": ("<u8", 1), "float": ("<f4", 1),
          "double": ("<f8", 1), "int3": ("<i4", 3), "uint3": ("<u4", 3), "float3": ("<f4", 3),
          "double3": ("<f8", 3)}
CODE_ITEM, CODE_VALUES, CODE_ARRAY = "\nITEM\n", "\nVALUES", "\nARRAY"  # JBinaryData.cpp, top
HEAD_SIZE = 64


class FormatError(ValueError):
    """The file is not a JBinaryData file of the kind asked for; the message says where."""


@dataclass
class Item:
    """One JBinaryData item: named values (name -> (type, value)), arrays (name -> (type, ndarray)), sub-items."""

    name: str
    values: dict = field(default_factory=dict)
    arrays: dict = field(default_factory=dict)
    items: list = field(default_factory=list)
    fmt_float: str = "%.7E"  # JBinaryData's defaults (JBinaryData::Reset)
    fmt_double: str = "%.15E"

    def set(self, name: str, kind: str, value) -> "Item":
        if kind not in TYPES:
            raise ValueError(f"value {name!r}: unknown JBinaryData type {kind!r}")
        self.values[name] = (kind, value)
        return self

    def array(self, name: str, kind: str, data) -> "Item":
        if kind not in _DTYPE:
            raise ValueError(f"array {name!r}: type {kind!r} is not a numeric JBinaryData type")
        dt, comps = _DTYPE[kind]
        a = np.ascontiguousarray(data, dtype=dt)
        if (comps == 1 and a.ndim != 1) or (comps == 3 and (a.ndim != 2 or a.shape[1] != 3)):
            raise ValueError(f"array {name!r}: a {kind} array must have shape (n,)" + ("" if comps == 1 else " x 3")
                             + f", got {a.shape}")
        self.arrays[name] = (kind, a)
        return self

    def item(self, name: str) -> "Item":
        for it in self.items:
            if it.name == name:
                return it
        raise KeyError(f"item {self.name!r} has no item {name!r} (it has {', '.join(i.name for i in self.items)})")

    def value(self, name: str):
        if name not in self.values:
            raise KeyError(f"item {self.name!r} has no value {name!r}")
        return self.values[name][1]

    def get_array(self, name: str) -> np.ndarray:
        if name not in self.arrays:
            raise KeyError(f"item {self.name!r} has no array {name!r} (it has {', '.join(self.arrays)})")
        return self.arrays[name][1]


# ----------------------------------------------------------------------------
# writing


def _s(text: str) -> bytes:
    b = text.encode("latin-1")
    return struct.pack("<I", len(b)) + b


def _value(name: str, kind: str, v) -> bytes:
    out = _s(name) + struct.pack("<i", TYPES[kind])
    if kind == "text":
        return out + _s(str(v))
    dt, comps = _DTYPE[kind]
    a = np.asarray(v, dtype=dt).reshape(-1)
    if a.size != comps:
        raise ValueError(f"value {name!r}: a {kind} holds {comps} number(s), got {a.size}")
    return out + a.tobytes()


def _item_bytes(it: Item) -> bytes:
    values = _s(CODE_VALUES) + struct.pack("<I", len(it.values)) + b"".join(
        _value(n, k, v) for n, (k, v) in it.values.items())
    head = (_s(CODE_ITEM) + _s(it.name) + struct.pack("<ii", 0, 0) + _s(it.fmt_float) + _s(it.fmt_double)
            + struct.pack("<III", len(it.arrays), len(it.items), len(values)))
    out = [struct.pack("<I", len(head)), head, values]
    for name, (kind, a) in it.arrays.items():
        data = a.tobytes()
        count = a.shape[0]
        adef = _s(CODE_ARRAY) + _s(name) + struct.pack("<iiII", 0, TYPES[kind], count, len(data))
        out += [struct.pack("<I", len(adef)), adef, data]
    out += [_item_bytes(sub) for sub in it.items]
    return b"".join(out)


def header(filecode: str) -> bytes:
    """JBinaryData::MakeFileHead(si64 = false, filecode)."""
    titu = ("#FileJBD " + filecode)[:58].ljust(58).encode("latin-1") + b"\n\0"
    return titu + bytes([0, 0, 0, 0])


def write(path: Path, root: Item) -> None:
    """Write `root` and all below it; the file code is the root's name (JBinaryData::SaveFile)."""
    body = _item_bytes(root)
    if len(body) >= 4228102018:  # JBinaryData::MaxSizeSi32: DualSPHysics switches to 64-bit sizes there
        raise ValueError(f"{path}: {len(body)} bytes is past the 32-bit layout this writer makes")
    Path(path).write_bytes(header(root.name) + body)


# ----------------------------------------------------------------------------
# reading


class _Cursor:
    def __init__(self, data: bytes, path):
        self.data, self.at, self.path = data, 0, path

    def take(self, n: int) -> bytes:
        if self.at + n > len(self.data):
            raise FormatError(f"{self.path}: truncated at byte {self.at} (wanted {n} more of {len(self.data)})")
        b = self.data[self.at:self.at + n]
        self.at += n
        return b

    def u32(self) -> int:
        return struct.unpack("<I", self.take(4))[0]

    def i32(self) -> int:
        return struct.unpack("<i", self.take(4))[0]

    def s(self) -> str:
        return self.take(self.u32()).decode("latin-1")

    def code(self, want: str) -> None:
        at = self.at
        got = self.s()
        if got != want:
            raise FormatError(f"{self.path}: byte {at}: validation code {got!r}, expected {want!r}")


def _read_value(c: _Cursor):
    name = c.s()
    t = c.i32()
    if t not in NAMES:
        raise FormatError(f"{c.path}: value {name!r} has unknown type {t}")
    kind = NAMES[t]
    if kind == "text":
        return name, kind, c.s()
    dt, comps = _DTYPE[kind]
    a = np.frombuffer(c.take(np.dtype(dt).itemsize * comps), dtype=dt)
    v = a[0].item() if comps == 1 else tuple(x.item() for x in a)
    return name, kind, (bool(v) if kind == "bool" else v)


def _read_item(c: _Cursor) -> Item:
    c.u32()  # size of the definition
    c.code(CODE_ITEM)
    it = Item(c.s())
    c.i32(), c.i32()  # hide, hidevalues
    it.fmt_float, it.fmt_double = c.s(), c.s()
    narrays, nitems, svalues = c.u32(), c.u32(), c.u32()
    if svalues:
        c.code(CODE_VALUES)
        for _ in range(c.u32()):
            name, kind, v = _read_value(c)
            it.values[name] = (kind, v)
    for _ in range(narrays):
        c.u32()
        c.code(CODE_ARRAY)
        name = c.s()
        c.i32()  # hide
        t, count, size = c.i32(), c.u32(), c.u32()
        if t not in NAMES:
            raise FormatError(f"{c.path}: array {name!r} has unknown type {t}")
        kind = NAMES[t]
        if kind == "text":
            it.arrays[name] = (kind, [c.s() for _ in range(count)])
            continue
        dt, comps = _DTYPE[kind]
        if size != np.dtype(dt).itemsize * comps * count:
            raise FormatError(f"{c.path}: array {name!r}: {size} bytes for {count} {kind} values")
        a = np.frombuffer(c.take(size), dtype=dt)
        it.arrays[name] = (kind, a.reshape(count, 3) if comps == 3 else a)
    it.items = [_read_item(c) for _ in range(nitems)]
    return it


def read(path: Path, filecode: str | None = None) -> Item:
    """Read a whole JBinaryData file; with `filecode`, check the header names it (JBinaryData::CheckHead)."""
    data = Path(path).read_bytes()
    if len(data) < HEAD_SIZE or not data.startswith(b"#FileJBD "):
        raise FormatError(f"{path}: not a JBinaryData file (no '#FileJBD ' header)")
    code = data[9:58].decode("latin-1").rstrip()
    if filecode is not None and code != filecode:
        raise FormatError(f"{path}: file code {code!r}, expected {filecode!r}")
    if data[60] not in (0, 10):
        raise FormatError(f"{path}: byte order {data[60]} (only little-endian files are read)")
    if data[61]:
        raise FormatError(f"{path}: 64-bit sizes (si64): not read by this reader")
    c = _Cursor(data, path)
    c.at = HEAD_SIZE
    return _read_item(c)
