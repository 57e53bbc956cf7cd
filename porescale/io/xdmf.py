"""The XDMF index of a run file.

XDMF
----
``<stem>.xdmf`` (XDMF 3) holds a temporal collection with one Polyvertex grid per snapshot; its
``DataItem``\\s are HyperSlabs selecting the snapshot's rows (and, for extras, columns) of the
datasets above.  Positions are the XY geometry, ``velocity`` and other (n, 2)/(n, 3) fields are
Vector attributes, the rest Scalar.  The file is rewritten (atomically, via ``os.replace``) after
each snapshot, so it is valid at any time and lists the committed snapshots.  (If the writer dies
in the middle of a snapshot the HDF5 datasets can be longer than the XDMF declares; the
referenced rows are still the right ones, and VTK's XDMF reader accepts this.)  The files were
checked with VTK's ``vtkXdmfReader`` (ParaView's "XDMF Reader"): times, point counts and
values match; an empty snapshot (0 particles) reads as an empty grid, with warnings.

ParaView, ``h5ls`` and other tools open the file as it is, also after its writer was killed (the
format has no "open for write" flag; see :mod:`porescale.io.writer`).  ``pressure`` is the
physical pressure (format version 2); tests/test_readers.py reads every snapshot with VTK's
``vtkXdmfReader`` when VTK is installed.

meshio does not read this index: its XDMF readers take neither HyperSlab data items nor a point
set that changes from one time to the next (``TimeSeriesReader`` reads the points of the first
grid only), and particles move.  ``porescale export RUN --vtk OUT`` (:mod:`porescale.io.export`)
writes ``.vtu`` files that meshio, VTK and ParaView read.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from porescale.io.format import _POOLS, CORE_FIELDS

# ---- XDMF text -------------------------------------------------------------------------------
# Each grid's text is built once, with placeholders for the current lengths of the datasets it
# references (they grow with every snapshot); a rewrite joins the cached grids and substitutes
# the lengths.  The placeholders contain "<", which XML-escaped names cannot.
_XDMF_ROWS, _XDMF_POOL = "<@rows>", {"float": "<@float>", "int": "<@int>"}
_XDMF_HEAD = """<?xml version="1.0" encoding="utf-8"?>
<Xdmf Version="3.0" xmlns:xi="http://www.w3.org/2001/XInclude">
  <Domain>
    <Grid Name="particles" GridType="Collection" CollectionType="Temporal">
"""
_XDMF_TAIL = """    </Grid>
  </Domain>
</Xdmf>
"""


def _number_type(dtype: np.dtype) -> tuple[str, int]:
    dtype = np.dtype(dtype)
    if dtype.kind == "f":
        return "Float", dtype.itemsize
    if dtype.kind == "i":
        return ("Char" if dtype.itemsize == 1 else "Int"), dtype.itemsize
    if dtype.kind in "ub":
        return ("UChar" if dtype.itemsize == 1 else "UInt"), dtype.itemsize
    raise TypeError(f"no XDMF number type for {dtype}")


def _xdmf_hyperslab(ind: str, ref: str, dtype: np.dtype, full: tuple[str, ...],
                    start: tuple[int, ...], count: tuple[int, ...], out: tuple[int, ...]) -> str:
    rank = len(full)
    nt, prec = _number_type(dtype)
    sel = " ".join(map(str, (*start, *(1,) * rank, *count)))
    return (f'{ind}<DataItem ItemType="HyperSlab" Type="HyperSlab" Dimensions="{" ".join(map(str, out))}">\n'
            f'{ind}  <DataItem Dimensions="3 {rank}" Format="XML" NumberType="Int">{sel}</DataItem>\n'
            f'{ind}  <DataItem Dimensions="{" ".join(full)}" NumberType="{nt}" Precision="{prec}" '
            f'Format="HDF">{ref}</DataItem>\n'
            f'{ind}</DataItem>\n')


def _xdmf_grid(h5name: str, index: int, time: float, step: int, offset: int, n: int,
               extras: Sequence[dict]) -> str:
    """The text of one snapshot's grid (with dataset-length placeholders)."""
    ind = " " * 6
    out = [f'{ind}<Grid Name="snapshot_{index:06d}" GridType="Uniform">\n',
           f'{ind}  <Time Value="{time!r}"/>\n',
           f'{ind}  <Information Name="step" Value="{int(step)}"/>\n',
           f'{ind}  <Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1"/>\n',
           f'{ind}  <Geometry GeometryType="XY">\n',
           _xdmf_hyperslab(ind + "    ", escape(f"{h5name}:/particles/position"), np.dtype(np.float64),
                           (_XDMF_ROWS, "2"), (offset, 0), (n, 2), (n, 2)),
           f'{ind}  </Geometry>\n']

    def attribute(name: str, kind: str, body: str) -> None:
        out.append(f'{ind}  <Attribute Name={quoteattr(name)} AttributeType="{kind}" Center="Node">\n')
        out.append(body)
        out.append(f'{ind}  </Attribute>\n')

    for name, (trailing, dtype) in CORE_FIELDS.items():
        if name == "position":
            continue
        full = (_XDMF_ROWS,) + tuple(map(str, trailing))
        attribute(name, "Vector" if trailing else "Scalar",
                  _xdmf_hyperslab(ind + "    ", escape(f"{h5name}:/particles/{name}"), dtype, full,
                                  (offset,) + (0,) * len(trailing), (n,) + trailing,
                                  (n,) + trailing))
    for rec in extras:
        w = rec["width"]
        kind = "Scalar" if not rec["shape"] else ("Vector" if w in (2, 3) else "Matrix")
        dsname, dtype, _ = _POOLS[rec["pool"]]
        attribute(rec["name"], kind,
                  _xdmf_hyperslab(ind + "    ", escape(f"{h5name}:/particles/{dsname}"), dtype,
                                  (_XDMF_ROWS, _XDMF_POOL[rec["pool"]]), (offset, rec["column"]),
                                  (n, w), (n,) if not rec["shape"] else (n, w)))
    out.append(f"{ind}</Grid>\n")
    return "".join(out)


class _XdmfText:
    """The XDMF document as cached pieces, so that a rewrite costs one ``str.join``.

    Grid texts carry placeholders for the dataset lengths; the pool widths (which change rarely)
    are substituted when a grid is added (all grids are redone when a width changed), and the
    text is kept split at the row-count placeholder, which changes with every snapshot.
    """

    def __init__(self):
        self.grids: list[str] = []
        self.widths: dict[str, int] = {}
        self.parts: list[str] = [_XDMF_HEAD]

    def _with_widths(self, text: str) -> str:
        for key, token in _XDMF_POOL.items():
            text = text.replace(token, str(self.widths.get(key, 0)))
        return text

    def add(self, grid: str, pool_width: Mapping[str, int]) -> None:
        self.grids.append(grid)
        if dict(pool_width) != self.widths:
            self.widths = dict(pool_width)
            self.parts = self._with_widths(_XDMF_HEAD + "".join(self.grids)).split(_XDMF_ROWS)
            return
        new = self._with_widths(grid).split(_XDMF_ROWS)
        self.parts[-1] += new[0]
        self.parts.extend(new[1:])

    def text(self, n_rows: int) -> str:
        return str(n_rows).join(self.parts) + _XDMF_TAIL
