"""Particle snapshots for ParaView: VTK XML PolyData (.vtp) and .pvd collections.

A .vtp holds the particles as points with one vertex cell each (so ParaView
draws them), point data arrays, and the time as the TimeValue field. The
arrays are stored after the XML as raw little-endian binary ("appended"
format, each array preceded by its byte count as UInt64), written straight
from numpy. read_vtp and read_pvd read these files back (used by the tests
and by anything that post-processes a run without ParaView).
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Mapping, Sequence

import numpy

from .files import atomic_write

_VTK_TYPES = {
    numpy.dtype("<f8"): "Float64", numpy.dtype("<f4"): "Float32",
    numpy.dtype("<i8"): "Int64", numpy.dtype("<i4"): "Int32",
    numpy.dtype("u1"): "UInt8", numpy.dtype("<u8"): "UInt64",
}
_NUMPY_TYPES = {v: k for k, v in _VTK_TYPES.items()}
_HEADER = numpy.dtype("<u8")  # header_type="UInt64": the byte count before each array


def _le(a: numpy.ndarray) -> numpy.ndarray:
    a = numpy.ascontiguousarray(a)
    if a.dtype.kind == "f":
        return a.astype("<f8" if a.dtype.itemsize == 8 else "<f4", copy=False)
    if a.dtype.kind in "iu" and a.dtype.itemsize > 1:
        return a.astype(a.dtype.newbyteorder("<"), copy=False)
    return a


def write_vtp(path: str | os.PathLike, points: numpy.ndarray, point_data: Mapping[str, numpy.ndarray],
              time: float | None = None) -> None:
    """Write points (n, 3) with point data arrays of shape (n,) or (n, k)."""
    points = _le(numpy.asarray(points, dtype=numpy.float64))
    n = points.shape[0]
    if points.shape != (n, 3):
        raise ValueError(f"points must have shape (n, 3), not {points.shape}")
    blocks: list[numpy.ndarray] = []
    offset = 0

    def array_tag(name: str, a: numpy.ndarray, indent: str) -> str:
        nonlocal offset
        a = _le(a)
        if a.shape[0] != n:
            raise ValueError(f"point data {name!r} has {a.shape[0]} rows for {n} points")
        comps = 1 if a.ndim == 1 else a.shape[1]
        blocks.append(a)
        tag = (f'{indent}<DataArray type="{_VTK_TYPES[a.dtype]}" Name="{name}" NumberOfComponents="{comps}" '
               f'format="appended" offset="{offset}"/>\n')
        offset += _HEADER.itemsize + a.nbytes
        return tag

    ids = numpy.arange(n, dtype="<i8")
    xml = ['<?xml version="1.0"?>\n',
           '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n',
           "  <PolyData>\n"]
    if time is not None:
        xml.append('    <FieldData>\n'
                   f'      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">{float(time)!r}'
                   '</DataArray>\n    </FieldData>\n')
    xml.append(f'    <Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" '
               'NumberOfPolys="0">\n')
    xml.append("      <PointData>\n")
    for name, a in point_data.items():
        xml.append(array_tag(name, numpy.asarray(a), "        "))
    xml.append("      </PointData>\n      <Points>\n")
    xml.append(array_tag("Points", points, "        "))
    xml.append("      </Points>\n      <Verts>\n")
    xml.append(array_tag("connectivity", ids, "        "))
    xml.append(array_tag("offsets", ids + 1, "        "))
    xml.append("      </Verts>\n    </Piece>\n  </PolyData>\n")
    xml.append('  <AppendedData encoding="raw">\n   _')
    with atomic_write(path) as f:  # a reader never sees a half-written snapshot
        f.write("".join(xml).encode())
        for a in blocks:
            f.write(numpy.array([a.nbytes], dtype=_HEADER).tobytes())
            f.write(memoryview(a).cast("B"))
        f.write(b"\n  </AppendedData>\n</VTKFile>\n")


def read_vtp(path: str | os.PathLike) -> dict:
    """{'points': (n, 3), 'point_data': {name: array}, 'time': float | None, 'verts': connectivity}
    from a .vtp written by write_vtp (appended raw binary, or ascii arrays)."""
    raw = Path(path).read_bytes()
    cut = raw.find(b"<AppendedData")
    if cut >= 0:
        # The XML part ends where the binary starts; close it to parse it alone.
        root = ET.fromstring(raw[:cut] + b"</VTKFile>")
        start = raw.index(b"_", cut) + 1
        if not raw.rstrip().endswith(b"</VTKFile>"):
            raise ValueError(f"{path}: truncated (no closing </VTKFile>)")
    else:
        root, start = ET.fromstring(raw), None
    if root.tag != "VTKFile" or root.get("type") != "PolyData":
        raise ValueError(f"{path}: not a VTK PolyData file")
    if root.get("byte_order", "LittleEndian") != "LittleEndian" or root.get("header_type", "UInt32") != "UInt64":
        raise ValueError(f"{path}: only LittleEndian with UInt64 headers is read")
    piece = root.find("PolyData/Piece")
    n = int(piece.get("NumberOfPoints"))

    def load(el) -> numpy.ndarray:
        dtype = _NUMPY_TYPES[el.get("type")]
        comps = int(el.get("NumberOfComponents", "1"))
        if el.get("format") == "appended":
            at = start + int(el.get("offset"))
            nbytes = int(numpy.frombuffer(raw, _HEADER, 1, at)[0])
            a = numpy.frombuffer(raw, dtype, nbytes // dtype.itemsize, at + _HEADER.itemsize)
        elif el.get("format") == "ascii":
            a = numpy.array(el.text.split(), dtype=dtype)
        else:
            raise ValueError(f"{path}: DataArray format {el.get('format')!r} is not read")
        return a.reshape(-1, comps) if comps > 1 else a

    out = {"points": load(piece.find("Points/DataArray")), "point_data": {}, "time": None}
    for el in piece.findall("PointData/DataArray"):
        out["point_data"][el.get("Name")] = load(el)
    verts = {el.get("Name"): load(el) for el in piece.findall("Verts/DataArray")}
    out["verts"] = verts.get("connectivity")
    tv = root.find("PolyData/FieldData/DataArray[@Name='TimeValue']")
    if tv is not None:
        out["time"] = float(tv.text)
    for name, a in [("Points", out["points"])] + list(out["point_data"].items()):
        if a.shape[0] != n:
            raise ValueError(f"{path}: {name} has {a.shape[0]} tuples for {n} points")
    return out


def write_pvd(path: str | os.PathLike, entries: Sequence[tuple[float, str]]) -> None:
    """A ParaView collection of (time, file relative to the .pvd) entries."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for t, file in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0", file=str(file))
    ET.indent(root)
    with atomic_write(path) as f:
        f.write(ET.tostring(root, xml_declaration=True, encoding="utf-8") + b"\n")


def read_pvd(path: str | os.PathLike) -> list[tuple[float, str]]:
    root = ET.parse(path).getroot()
    if root.get("type") != "Collection":
        raise ValueError(f"{path}: not a VTK collection")
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]
