"""Particle snapshots: one HDF5 group per output time, with an XDMF index that ParaView and VisIt open.

HDF5 layout (``snapshots.h5``)::

    /                        attrs: geometry ("planar" | "rz" | "3d"), hvisph_version
    /t000000, /t000001, ...  one group per snapshot, in output order; attrs time_s, step, n, complete
        x, v, rho, e, p, S, eps_p, damage, T, mat, body, active, m, h
                             the state arrays, named and laid out as in :class:`hvisph.sph.state.Particles`
                             (``active`` is stored as uint8 because XDMF readers know no HDF5 boolean)
        points   (n, 3)      viewing positions, see below
        velocity (n, 3)      viewing velocity, same axes as ``points``
        speed    (n,)        |v|
        von_mises (n,)       sigma_vm = sqrt(3/2 S:S), S:S = S00^2 + S11^2 + S22^2 + 2 (S01^2 + S02^2 + S12^2)
                             (the deviatoric part only: the pressure does not enter the von Mises stress)
    /polyvertex_<n>          int32 0..n-1, the XDMF point list shared by every snapshot of n particles

Viewing axes (``points``, ``velocity``): planar ``(x, y, 0)``; 3-D ``(x, y, z)``; r-z ``(r, z, 0)``, i.e. the
state's ``(z, r)`` swapped so that ParaView's default view (x to the right, y up) shows the meridian
half-plane with the radius across and the impact axis z pointing up. ``x`` and ``v`` keep the state's own
order, so :func:`read_snapshot` returns the state exactly as it was.

The XDMF file (``snapshots.xdmf`` beside the HDF5 file) is XDMF 3: a temporal collection with one
``Polyvertex`` grid per snapshot, whose attributes point at the HDF5 datasets by path; the stress
components are exposed one by one (``S_zz``, ``S_rr``, ... named for the geometry) through HyperSlab
items. The HDF5 file is opened only while a snapshot is written, and the XDMF file is rewritten
atomically afterwards, so a viewer can open the run at any moment and sees only complete snapshots.
The writer opens the file without HDF5 file locking, so a viewer holding it open does not stop the run.

A snapshot is complete once its ``complete`` attribute is set, last; readers skip incomplete ones and a new
writer deletes them. A resumed run calls :meth:`SnapshotWriter.discard_after` with its checkpoint step.
(HDF5 does not give back the space of deleted groups; ``h5repack`` does.) A snapshot that cannot be written
(disk full, ...) raises :class:`~hvisph.io.runfolder.RunFolderWriteError` naming the file; one its
filesystem has no room for is refused before HDF5 writes a byte (:func:`~hvisph.io.runfolder.check_free_space`).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import h5py
import numpy as np
from numba import njit

import hvisph
from hvisph.materials.strength import von_mises
from hvisph.io.runfolder import (HDF5_DATASET_OVERHEAD, HDF5_FILE_OVERHEAD, atomic_write_text, check_free_space,
                                 writing)
from hvisph.sph.state import Particles, spatial_dim

#: state arrays written by default: all a viewer needs (cs, epsdot_p and x0 are left out to save space)
DEFAULT_FIELDS = ("x", "v", "rho", "e", "p", "S", "eps_p", "damage", "T", "mat", "body", "active", "m", "h")

#: names of the stress components S[:, k] per geometry; the always-zero S02, S12 of planar and r-z are not shown
STRESS_COMPONENTS = {
    "planar": ("S_xx", "S_yy", "S_zz", "S_xy"),
    "rz": ("S_zz", "S_rr", "S_tt", "S_zr"),
    "3d": ("S_xx", "S_yy", "S_zz", "S_xy", "S_xz", "S_yz"),
}

_XDMF_NUMBER = {"f": "Float", "i": "Int", "u": "UInt"}


class SnapshotInfo(NamedTuple):
    """One stored snapshot: its group number and name, simulated time, solver step and particle count."""

    index: int
    name: str
    time_s: float
    step: int
    n: int
    geometry: str


@njit(cache=True)
def von_mises_stress(S: np.ndarray) -> np.ndarray:
    """Von Mises stress sigma_vm = sqrt(3/2 S:S) of each row of the deviatoric stresses ``S`` (n, 6), by the
    material law's own :func:`hvisph.materials.strength.von_mises` (the off-diagonals count twice in S:S)."""
    out = np.empty(S.shape[0])
    for i in range(S.shape[0]):
        out[i] = von_mises(S[i])
    return out


def viewing_vectors(a: np.ndarray, geometry: str) -> np.ndarray:
    """State vectors (n, dim) as (n, 3) viewing vectors: planar (x, y, 0), rz (r, z, 0), 3d (x, y, z)."""
    out = np.zeros((a.shape[0], 3), dtype=a.dtype)
    if geometry == "rz":
        out[:, 0], out[:, 1] = a[:, 1], a[:, 0]
    else:
        out[:, : a.shape[1]] = a
    return out


def _group_name(index: int) -> str:
    return f"t{index:06d}"


def _is_snapshot(name: str) -> bool:
    return name.startswith("t") and name[1:].isdigit()


def _complete_groups(f: h5py.File) -> list[h5py.Group]:
    return [g for name, g in sorted(f.items()) if _is_snapshot(name) and g.attrs.get("complete", False)]


class SnapshotWriter:
    """Append snapshots of a :class:`Particles` state to ``path_h5`` and keep ``<path>.xdmf`` up to date.

    An existing file of the same geometry is appended to (a resumed run); snapshots a previous writer left
    incomplete (killed mid-write) are deleted. ``fields`` picks the state arrays to store.
    """

    def __init__(self, path_h5: str | os.PathLike, geometry: str, fields: Sequence[str] = DEFAULT_FIELDS):
        spatial_dim(geometry)  # validates the name
        known = set(Particles.__dataclass_fields__)
        unknown = [f for f in fields if f not in known]
        if unknown:
            raise ValueError(f"snapshot fields {unknown} are not Particles arrays (known: {sorted(known)})")
        self.path = Path(path_h5)
        self.xdmf_path = self.path.with_suffix(".xdmf")
        self.geometry = geometry
        self.fields = tuple(fields)
        self._grids: dict[str, str] = {}  # the XDMF text of each snapshot's grid (xdmf_text)
        check_free_space(self.path, HDF5_FILE_OVERHEAD)
        with writing(self.path), self._open() as f:
            stored = f.attrs.setdefault("geometry", geometry)
            if stored != geometry:
                raise ValueError(f"{str(self.path)!r} holds {stored!r} snapshots, the writer was given {geometry!r}")
            f.attrs["hvisph_version"] = hvisph.__version__
            for name in [n for n, g in f.items() if _is_snapshot(n) and not g.attrs.get("complete", False)]:
                del f[name]
        self._write_xdmf()

    def _open(self) -> h5py.File:
        # no HDF5 file lock: a viewer holding the file open must not make the run fail
        return h5py.File(self.path, "a", locking=False)

    def write(self, particles: Particles, time_s: float, step: int) -> SnapshotInfo:
        """Store one snapshot and rewrite the XDMF index; returns its :class:`SnapshotInfo`."""
        dim = spatial_dim(self.geometry)
        if particles.dim != dim:
            raise ValueError(
                f"particles have {particles.dim} position components, geometry {self.geometry!r} has {dim}"
            )
        n = particles.n
        # the stored arrays, and points, velocity, speed, von_mises and a point list (HDF5 cannot be left to
        # meet a full disk: check_free_space)
        stored = sum(getattr(particles, field).nbytes for field in self.fields)
        check_free_space(self.path, stored + n * (3 * 8 + 3 * 8 + 8 + 8 + 4)
                         + HDF5_DATASET_OVERHEAD * (len(self.fields) + 6))
        with writing(self.path), self._open() as f:
            index = 1 + max((int(k[1:]) for k in f if _is_snapshot(k)), default=-1)
            name = _group_name(index)
            g = f.create_group(name)
            g.attrs.update({"time_s": float(time_s), "step": int(step), "n": n, "complete": False})
            for field in self.fields:
                a = getattr(particles, field)
                g.create_dataset(field, data=a.astype(np.uint8) if a.dtype == np.bool_ else a)
            g.create_dataset("points", data=viewing_vectors(particles.x, self.geometry))
            velocity = viewing_vectors(particles.v, self.geometry)
            g.create_dataset("velocity", data=velocity)
            g.create_dataset("speed", data=np.sqrt(np.sum(velocity * velocity, axis=1)))
            g.create_dataset("von_mises", data=von_mises_stress(particles.S))
            if f"polyvertex_{n}" not in f:
                f.create_dataset(f"polyvertex_{n}", data=np.arange(n, dtype=np.int32))
            g.attrs["complete"] = True
        self._write_xdmf()
        return SnapshotInfo(index, name, float(time_s), int(step), n, self.geometry)

    def discard_after(self, step: int) -> None:
        """Delete snapshots with ``step`` greater than ``step`` (written after the checkpoint a run resumes
        from), so the resumed run's snapshots follow on in time."""
        with writing(self.path), self._open() as f:
            for g in _complete_groups(f):
                if g.attrs["step"] > step:
                    del f[g.name]
        self._grids.clear()               # a later snapshot takes a deleted one's name
        self._write_xdmf()

    def _write_xdmf(self) -> None:
        with h5py.File(self.path, "r", locking=False) as f:
            atomic_write_text(self.xdmf_path, xdmf_text(f, self.path.name, self._grids))


def _data_item(parent: ET.Element, ds: h5py.Dataset, h5_name: str) -> ET.Element:
    kind = _XDMF_NUMBER.get(ds.dtype.kind)
    if kind is None:
        raise TypeError(f"dataset {ds.name} has dtype {ds.dtype}, which XDMF cannot describe")
    if ds.dtype.itemsize == 1:
        kind = "Char" if kind == "Int" else "UChar"
    item = ET.SubElement(
        parent, "DataItem", Dimensions=" ".join(map(str, ds.shape)), NumberType=kind,
        Precision=str(ds.dtype.itemsize), Format="HDF",
    )
    item.text = f"{h5_name}:{ds.name}"
    return item


def _column_item(parent: ET.Element, ds: h5py.Dataset, h5_name: str, column: int) -> None:
    """HyperSlab selecting column ``column`` of an (n, k) dataset: start (0, column), stride (1, 1), count (n, 1)."""
    n = ds.shape[0]
    slab = ET.SubElement(parent, "DataItem", ItemType="HyperSlab", Dimensions=f"{n} 1")
    sel = ET.SubElement(slab, "DataItem", Dimensions="3 2", NumberType="Int", Format="XML")
    sel.text = f"0 {column} 1 1 {n} 1"
    _data_item(slab, ds, h5_name)


def _attribute(grid: ET.Element, name: str, kind: str) -> ET.Element:
    return ET.SubElement(grid, "Attribute", Name=name, AttributeType=kind, Center="Node")


_XDMF_HEAD = ('<?xml version="1.0" ?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n<Xdmf Version="3.0">\n  <Domain>\n'
              '    <Grid Name="particles" GridType="Collection" CollectionType="Temporal">\n')
_XDMF_TAIL = "    </Grid>\n  </Domain>\n</Xdmf>\n"
_GRID_LEVEL = 3                    # Xdmf > Domain > temporal collection > one snapshot's grid


def _grid_text(f: h5py.File, g: h5py.Group, h5_name: str, geometry: str) -> str:
    """One snapshot's ``Polyvertex`` grid of the temporal collection, indented for its place there."""
    n = int(g.attrs["n"])
    grid = ET.Element("Grid", Name=g.name.lstrip("/"), GridType="Uniform")
    ET.SubElement(grid, "Time", Value=repr(float(g.attrs["time_s"])))
    topo = ET.SubElement(grid, "Topology", TopologyType="Polyvertex", NumberOfElements=str(n), NodesPerElement="1")
    _data_item(topo, f[f"polyvertex_{n}"], h5_name)
    _data_item(ET.SubElement(grid, "Geometry", GeometryType="XYZ"), g["points"], h5_name)
    _data_item(_attribute(grid, "velocity", "Vector"), g["velocity"], h5_name)
    for name, ds in g.items():
        if ds.ndim == 1:
            _data_item(_attribute(grid, name, "Scalar"), ds, h5_name)
    if "S" in g:
        for column, name in enumerate(STRESS_COMPONENTS[geometry]):
            _column_item(_attribute(grid, name, "Scalar"), g["S"], h5_name, column)
    ET.indent(grid, level=_GRID_LEVEL)
    return "  " * _GRID_LEVEL + ET.tostring(grid, encoding="unicode") + "\n"


def xdmf_text(f: h5py.File, h5_name: str, grids: dict[str, str] | None = None) -> str:
    """The XDMF 3 document indexing every complete snapshot of the open snapshot file ``f``, whose datasets
    are referenced as ``h5_name:/group/dataset`` (the HDF5 file sits beside the XDMF file).

    ``grids`` (group name -> its grid's text) is a cache the caller keeps between calls: a snapshot's
    grid is built once, so indexing the k-th snapshot costs one grid, not k."""
    geometry = f.attrs["geometry"]
    cache = {} if grids is None else grids
    parts = []
    for g in _complete_groups(f):
        if g.name not in cache:
            cache[g.name] = _grid_text(f, g, h5_name, geometry)
        parts.append(cache[g.name])
    return _XDMF_HEAD + "".join(parts) + _XDMF_TAIL


def list_snapshots(path: str | os.PathLike) -> list[SnapshotInfo]:
    """The complete snapshots of a snapshot file, in output order."""
    with h5py.File(path, "r") as f:
        geometry = str(f.attrs["geometry"])
        return [
            SnapshotInfo(
                i, g.name.lstrip("/"), float(g.attrs["time_s"]), int(g.attrs["step"]), int(g.attrs["n"]), geometry
            )
            for i, g in enumerate(_complete_groups(f))
        ]


def read_snapshot(path: str | os.PathLike, index: int = -1) -> tuple[float, dict[str, np.ndarray]]:
    """``(time_s, arrays)`` of snapshot ``index`` (Python indexing over :func:`list_snapshots`; -1 = latest).

    ``arrays`` holds the stored state arrays (``active`` as bool again) and the derived ``points``,
    ``velocity``, ``speed`` and ``von_mises``.
    """
    with h5py.File(path, "r") as f:
        groups = _complete_groups(f)
        if not -len(groups) <= index < len(groups):
            raise IndexError(f"{os.fspath(path)!r} holds {len(groups)} snapshots, index {index} is out of range")
        g = groups[index]
        arrays = {name: ds[()] for name, ds in g.items()}
        time_s = float(g.attrs["time_s"])
    if "active" in arrays:
        arrays["active"] = arrays["active"].astype(bool)
    return time_s, arrays
