"""Snapshots: HDF5 round trip, derived viewing fields, and the XDMF index that ParaView opens."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from hvisph.io.snapshots import (
    DEFAULT_FIELDS,
    STRESS_COMPONENTS,
    SnapshotWriter,
    list_snapshots,
    read_snapshot,
    von_mises_stress,
    xdmf_text,
)
from hvisph.sph.state import Particles, spatial_dim


def random_particles(n: int, geometry: str, seed: int = 0) -> Particles:
    rng = np.random.default_rng(seed)
    p = Particles.allocate(n, spatial_dim(geometry))
    for name, a in p.arrays().items():
        if a.dtype == np.float64:
            a[...] = rng.normal(size=a.shape)
    p.mat[:] = rng.integers(0, 3, n)
    p.body[:] = rng.integers(0, 2, n)
    p.active[:] = rng.random(n) < 0.7
    return p


@pytest.mark.parametrize("geometry", ["planar", "rz", "3d"])
def test_round_trip_values_equal(tmp_path, geometry):
    path = tmp_path / "snapshots.h5"
    writer = SnapshotWriter(path, geometry)
    states = [random_particles(50, geometry, seed=s) for s in range(3)]
    times, steps = [0.0, 1.25e-7, 2.5e-7], [0, 17, 34]
    for p, t, s in zip(states, times, steps):
        writer.write(p, t, s)

    infos = list_snapshots(path)
    assert [i.time_s for i in infos] == times
    assert [i.step for i in infos] == steps
    assert {i.geometry for i in infos} == {geometry}
    for k, p in enumerate(states):
        t, arrays = read_snapshot(path, k)
        assert t == times[k]
        for name in DEFAULT_FIELDS:
            expected = getattr(p, name)
            assert arrays[name].dtype == expected.dtype, name
            np.testing.assert_array_equal(arrays[name], expected, err_msg=name)
    assert read_snapshot(path)[0] == times[-1]  # index -1 = latest
    with pytest.raises(IndexError, match="3 snapshots"):
        read_snapshot(path, 3)


def test_von_mises_against_hand_values():
    # Uniaxial stress sigma along axis 0: deviator (2/3, -1/3, -1/3) sigma, S:S = 2/3 sigma^2,
    # sqrt(3/2 * 2/3) sigma = sigma. Pure shear tau in the 0-1 plane: S:S = 2 tau^2 -> sqrt(3) tau.
    # Shear in the 1-2 plane must count the same (the off-diagonals count twice in S:S).
    sigma, tau = 300e6, 100e6
    S = np.array([
        [2 * sigma / 3, -sigma / 3, -sigma / 3, 0, 0, 0],
        [0, 0, 0, tau, 0, 0],
        [0, 0, 0, 0, 0, tau],
    ])
    # a handful of flops in double precision: a few ulp
    np.testing.assert_allclose(von_mises_stress(S), [sigma, np.sqrt(3) * tau, np.sqrt(3) * tau], rtol=1e-14)


def test_rz_viewing_axes_and_derived_fields(tmp_path):
    # r-z state positions are (z, r); viewing points are (r, z, 0) so z points up in ParaView.
    p = Particles.allocate(2, 2)
    p.x[:] = [[3.0, 1.0], [-2.0, 0.5]]
    p.v[:] = [[4.0, 3.0], [0.0, -1.0]]
    p.S[0] = [2e8, -1e8, -1e8, 0, 0, 0]  # uniaxial 3e8 along z: sigma_vm = 3e8
    path = tmp_path / "s.h5"
    SnapshotWriter(path, "rz").write(p, 0.0, 0)
    _, a = read_snapshot(path)
    np.testing.assert_array_equal(a["points"], [[1.0, 3.0, 0.0], [0.5, -2.0, 0.0]])
    np.testing.assert_array_equal(a["velocity"], [[3.0, 4.0, 0.0], [-1.0, 0.0, 0.0]])
    np.testing.assert_allclose(a["speed"], [5.0, 1.0], rtol=1e-15)  # 3-4-5 triangle
    np.testing.assert_allclose(a["von_mises"], [3e8, 0.0], rtol=1e-14)
    assert a["active"].dtype == bool


def _data_items_hdf(elem):
    return [d for d in elem.iter("DataItem") if d.get("Format") == "HDF"]


@pytest.mark.parametrize("geometry", ["planar", "rz", "3d"])
def test_xdmf_references_existing_datasets(tmp_path, geometry):
    path = tmp_path / "snapshots.h5"
    writer = SnapshotWriter(path, geometry)
    xdmf = tmp_path / "snapshots.xdmf"
    assert len(ET.parse(xdmf).getroot().findall("./Domain/Grid/Grid")) == 0
    for k, n in enumerate([20, 20, 30]):  # a change of particle count gets its own point list
        writer.write(random_particles(n, geometry, seed=k), time_s=1e-7 * k, step=10 * k)
        root = ET.parse(xdmf).getroot()  # rewritten after each snapshot, well-formed each time
        assert len(root.findall("./Domain/Grid/Grid")) == k + 1

    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    series = root.find("./Domain/Grid")
    assert series.get("GridType") == "Collection" and series.get("CollectionType") == "Temporal"
    grids = series.findall("Grid")
    precision = {"Float": "f", "Int": "i", "UInt": "u", "Char": "i", "UChar": "u"}
    with h5py.File(path, "r") as f:
        for info, grid in zip(list_snapshots(path), grids):
            assert float(grid.find("Time").get("Value")) == info.time_s
            topo = grid.find("Topology")
            assert topo.get("TopologyType") == "Polyvertex" and int(topo.get("NumberOfElements")) == info.n
            np.testing.assert_array_equal(f[_data_items_hdf(topo)[0].text.split(":")[1]][()], np.arange(info.n))
            for item in _data_items_hdf(grid):
                h5_name, ds_path = item.text.strip().split(":")
                assert h5_name == "snapshots.h5"
                ds = f[ds_path]  # KeyError if the dataset does not exist
                assert tuple(int(d) for d in item.get("Dimensions").split()) == ds.shape
                assert ds.shape[0] == info.n
                assert precision[item.get("NumberType")] == ds.dtype.kind
                assert int(item.get("Precision")) == ds.dtype.itemsize
            geo = grid.find("Geometry")
            assert geo.get("GeometryType") == "XYZ"
            assert _data_items_hdf(geo)[0].get("Dimensions") == f"{info.n} 3"
            names = {a.get("Name") for a in grid.findall("Attribute")}
            assert {"velocity", "speed", "von_mises", "rho", "damage", "active", *STRESS_COMPONENTS[geometry]} <= names
            # each stress component is a HyperSlab: start (0, k), stride (1, 1), count (n, 1) of S (n, 6)
            for k, name in enumerate(STRESS_COMPONENTS[geometry]):
                slab = grid.find(f"./Attribute[@Name='{name}']/DataItem")
                assert slab.get("ItemType") == "HyperSlab" and slab.get("Dimensions") == f"{info.n} 1"
                sel = [int(v) for v in slab.find("DataItem").text.split()]
                assert sel == [0, k, 1, 1, info.n, 1]
                assert slab.findall("DataItem")[1].text.endswith(f"/{info.name}/S")


def test_resume_appends_discards_later_and_incomplete(tmp_path):
    path = tmp_path / "s.h5"
    w = SnapshotWriter(path, "planar")
    for k in range(4):
        w.write(random_particles(10, "planar", k), time_s=float(k), step=100 * k)
    # a run killed mid-write leaves a group without the complete flag
    with h5py.File(path, "a") as f:
        f.create_group("t000004").attrs.update({"time_s": 4.0, "step": 400, "n": 10, "complete": False})
    assert len(list_snapshots(path)) == 4  # never shown

    w2 = SnapshotWriter(path, "planar")  # the resumed run
    w2.discard_after(150)  # its checkpoint is at step 150
    assert [i.step for i in list_snapshots(path)] == [0, 100]
    w2.write(random_particles(10, "planar", 9), time_s=1.5, step=200)
    assert [i.step for i in list_snapshots(path)] == [0, 100, 200]
    assert len(ET.parse(tmp_path / "s.xdmf").getroot().findall("./Domain/Grid/Grid")) == 3
    # the writer builds each grid's text once; the new t000002 takes a discarded snapshot's name, and its
    # index must be the one built from the file alone
    with h5py.File(path, "r") as f:
        assert (tmp_path / "s.xdmf").read_text() == xdmf_text(f, "s.h5")

    with pytest.raises(ValueError, match="'planar' snapshots.*'rz'"):
        SnapshotWriter(path, "rz")


def test_bad_input_is_named(tmp_path):
    with pytest.raises(ValueError, match="geometry"):
        SnapshotWriter(tmp_path / "a.h5", "2d")
    with pytest.raises(ValueError, match="velocity_x"):
        SnapshotWriter(tmp_path / "b.h5", "planar", fields=("x", "velocity_x"))
    with pytest.raises(ValueError, match="3 position components.*'planar' has 2"):
        SnapshotWriter(tmp_path / "c.h5", "planar").write(Particles.allocate(3, 3), 0.0, 0)


def test_writer_not_blocked_by_open_viewer(tmp_path):
    # A viewer (another process, default HDF5 file locking) holds the file open while the run writes.
    path = tmp_path / "s.h5"
    w = SnapshotWriter(path, "planar")
    w.write(random_particles(5, "planar"), 0.0, 0)
    hold_open = f"import h5py, sys; f = h5py.File({str(path)!r}, 'r'); print('open', flush=True); sys.stdin.read()"
    viewer = subprocess.Popen([sys.executable, "-c", hold_open], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert viewer.stdout.readline().strip() == "open"
        w.write(random_particles(5, "planar", 1), 1.0, 1)
    finally:
        viewer.communicate("")
    assert len(list_snapshots(path)) == 2
