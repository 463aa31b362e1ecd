"""The Python module hord (pytest; CTest label `python`).

Run by CTest with PYTHONPATH=<build>/python and HORD_CLI=<build>/bin/hord;
by hand: PYTHONPATH=build/python HORD_CLI=build/bin/hord python3 -m pytest -q python/tests
"""
import gzip
import json
import os
import struct
import subprocess
import threading
import time
import warnings

import numpy as np
import pytest

import hord

CLI = os.environ.get("HORD_CLI", "")


def balls(n=14):
    """Two labels (a ball 1 holding a ball 2), off-centre so that every axis differs."""
    i, j, k = np.meshgrid(np.arange(n), np.arange(n + 2), np.arange(n + 4), indexing="ij")
    c = np.array([n / 2 - 0.7, (n + 2) / 2 + 0.4, (n + 4) / 2 - 0.2])
    r = np.sqrt((i - c[0]) ** 2 + (j - c[1]) ** 2 + (k - c[2]) ** 2)
    a = np.zeros(i.shape, np.uint8)
    a[r < 0.4 * n] = 1
    a[r < 0.2 * n] = 2
    return a


def run_cli(*args):
    if not CLI:
        pytest.skip("HORD_CLI not set")
    return subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)


# ------------------------------------------------------------------ meshing --

def test_numpy_phantom_meshed_and_checked():
    a = balls()
    m = hord.mesh(a, spacing=(1, 1, 1), angle=15, hausdorff=1)
    assert m.dim == 3 and m.points.shape[1] == 3 and m.cells.shape[1] == 4
    assert m.points.dtype == np.float64 and m.cells.dtype == np.int64
    assert set(np.unique(m.labels)) == {1, 2}
    assert m.report["verification"]["passed"] is True
    assert m.report["output"]["tetrahedra"] == len(m.cells)
    r = hord.check(a, m, angle=15, hausdorff=1)
    assert r["passed"] is True and r["bounds_requested"] is True
    assert r["validity"]["valid"] and r["topology"]["match"]
    assert r["quality"]["min_angle"] >= 15
    assert r["fidelity"]["h_mesh_image"]["hi_voxels"] <= 1 + r["fidelity"]["tolerance_voxels"]
    # Checked against the wrong image (one label removed), the same mesh fails.
    b = a.copy()
    b[b == 2] = 1
    assert hord.check(b, m, hausdorff=1)["passed"] is False


def test_index_order_and_world_frame():
    """labels[i, j, k] is voxel (i, j, k): its centre is origin + D (spacing * (i, j, k))."""
    a = np.zeros((6, 5, 4), np.int32)
    a[3, 1, 2] = 7
    spacing, origin = (1.0, 2.0, 3.0), (10.0, 20.0, 30.0)
    m = hord.mesh(a, spacing, origin, angle=15, hausdorff=0, mm=False)
    lo, hi = m.points.min(axis=0), m.points.max(axis=0)
    centre = np.array(origin) + np.array(spacing) * np.array([3, 1, 2])
    assert np.allclose(lo, centre - np.array(spacing) / 2) and np.allclose(hi, centre + np.array(spacing) / 2)
    assert set(m.labels) == {7}
    # A direction matrix: column a is the world direction of index axis a.
    d = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    m = hord.mesh(a, spacing, origin, d, angle=15, hausdorff=0)
    centre = np.array(origin) + d @ (np.array(spacing) * np.array([3, 1, 2]))
    half = np.abs(d) @ np.array(spacing) / 2
    assert np.allclose(m.points.min(axis=0), centre - half) and np.allclose(m.points.max(axis=0), centre + half)
    # Any memory layout gives the same mesh.
    m_f = hord.mesh(np.asfortranarray(a), spacing, origin, d, angle=15, hausdorff=0)
    assert np.array_equal(m.points, m_f.points) and np.array_equal(m.cells, m_f.cells)


def test_2d_array():
    n = 24
    i, j = np.meshgrid(np.arange(n), np.arange(n + 3), indexing="ij")
    r = np.hypot(i - n / 2, j - (n + 3) / 2)
    a = ((r < 9) & (r > 4)).astype(np.int16) * 3
    m = hord.mesh(a, spacing=(0.5, 0.5), origin=(1, 2), angle=20, hausdorff=1)
    assert m.dim == 2 and m.points.shape[1] == 2 and m.cells.shape[1] == 3
    assert set(np.unique(m.labels)) == {3}
    r = hord.check(a, m, angle=20, hausdorff=1)
    assert r["passed"] and r["dimension"] == 2 and r["quality"]["kind"] == "planar"
    # The hole is kept (topology): the mesh has one hole, as the image.
    assert r["topology"]["match"]


def test_meshio_round_trip(tmp_path):
    meshio = pytest.importorskip("meshio")
    a = balls(12)
    m = hord.mesh(a, angle=15, hausdorff=1)
    mm = m.to_meshio()
    assert isinstance(mm, meshio.Mesh)
    path = tmp_path / "balls.vtu"
    mm.write(path)
    back = hord.Mesh.from_meshio(meshio.read(path))
    assert np.array_equal(back.points, m.points) and np.array_equal(back.cells, m.cells)
    assert np.array_equal(back.labels, m.labels)
    assert hord.check(a, back, angle=15, hausdorff=1)["passed"]
    # hord's own writer, read back by meshio and by hord.
    path2 = tmp_path / "balls.msh"
    m.write(path2)
    g = meshio.read(path2)
    assert len(g.points) == len(m.points)
    assert np.array_equal(hord.read_mesh(path2).labels, m.labels)
    # A 2D mesh through meshio stays 2D.
    d = hord.mesh(hord.phantom("disk_hole", 24), angle=20, hausdorff=1)
    d2 = hord.Mesh.from_meshio(d.to_meshio())
    assert d2.dim == 2 and np.array_equal(d2.points, d.points)


def nifti_header(path):
    with gzip.open(path) as f:
        h = f.read(352)
        data = f.read()
    dim = struct.unpack("<8h", h[40:56])
    datatype, bitpix = struct.unpack("<hh", h[70:74])
    offset = int(struct.unpack("<f", h[108:112])[0])
    return dim, bitpix, data[offset - 352:]


def test_cli_equals_module(tmp_path):
    """The same array, written as NIfTI and meshed by `hord mesh`, gives the module's mesh point for point."""
    a = np.ascontiguousarray(hord.phantom("voronoi", 16)[:, 2:, 1:])  # C-ordered, no two sizes equal
    spacing, origin = (1.0, 1.0, 1.5), (10.0, -5.0, 3.0)
    d = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    path = tmp_path / "voronoi.nii.gz"
    hord.write_image(path, a, spacing, origin, d)
    # The file itself, read without hord: x (i) fastest, sizes in i, j, k order.
    dim, bitpix, data = nifti_header(path)
    assert dim[:4] == (3,) + a.shape and bitpix == 8
    assert np.array_equal(np.frombuffer(data[: a.size], np.uint8).reshape(a.shape[::-1]).T, a)
    labels, sp, org, di = hord.read_image(path)
    assert np.array_equal(labels, a)
    assert np.allclose(sp, spacing) and np.allclose(org, origin) and np.allclose(di, d)

    out, rep = tmp_path / "cli.vtu", tmp_path / "cli.json"
    r = run_cli("mesh", path, "-o", out, "--angle", 15, "--hausdorff", 1, "--labels", "1-12", "--report", rep, "-q")
    assert r.returncode == 0, r.stderr
    cli = hord.read_mesh(out)
    m = hord.mesh(labels, sp, org, di, angle=15, hausdorff=1, labels_kept=range(1, 13))
    assert len(m.points) > 100
    assert np.array_equal(cli.points, m.points)
    assert np.array_equal(cli.cells, m.cells)
    assert np.array_equal(cli.labels, m.labels)
    cli_report = json.loads(rep.read_text())
    cli_report["output"].pop("file")
    for key in ("options", "octree", "filled", "output", "decimation", "tetrahedra_per_material"):
        assert cli_report[key] == m.report[key], key
    # The module's check gives the CLI's check.
    cj = tmp_path / "check.json"
    r = run_cli("check", path, out, "--angle", 15, "--hausdorff", 1, "--json", cj, "-q")
    assert r.returncode == 0, r.stdout + r.stderr
    mine = hord.check(labels, m, angle=15, hausdorff=1)
    theirs = json.loads(cj.read_text())
    for key in ("validity", "quality", "fidelity", "topology", "passed", "failures"):
        assert without_where(mine[key]) == without_where(theirs[key]), key


def without_where(d):
    """A check report without the positions realising the distances: when several
    points tie, which one is reported depends on thread timing."""
    if isinstance(d, dict):
        return {k: without_where(v) for k, v in d.items() if k != "where"}
    if isinstance(d, list):
        return [without_where(v) for v in d]
    return d


def test_label_selection():
    a = hord.phantom("voronoi", 16)
    m = hord.mesh(a, angle=15, hausdorff=1, labels_kept=[3, 5])
    assert set(np.unique(m.labels)) == {3, 5}
    assert m.report["options"]["labels"] == "3,5"
    assert m.report["verification"]["passed"]
    # The guarantees refer to the selected labels: checked as such, it passes ...
    assert hord.check(a, m, angle=15, hausdorff=1, labels_kept="3,5")["passed"]
    # ... and the other labels are missing from it.
    assert not hord.check(a, m, hausdorff=1)["passed"]
    with pytest.raises(ValueError, match="label 99 is not in the image"):
        hord.mesh(a, labels_kept=[3, 99])
    with pytest.raises(ValueError, match="is not a label"):
        hord.mesh(a, labels_kept="3,x")


def test_max_edge():
    """The element-size bound: every edge within it, in voxels and in mm; the check verifies it."""
    a = balls(16)
    free = hord.mesh(a, angle=15, hausdorff=1)
    assert hord.check(a, free)["edges"]["max_voxels"] > 3
    m = hord.mesh(a, angle=15, hausdorff=1, max_edge=3)
    r = hord.check(a, m, angle=15, hausdorff=1, max_edge=3)
    assert r["passed"] and r["edges"]["max_voxels"] <= 3 + 1e-9
    assert m.report["verification"]["passed"] and m.report["options"]["max_edge"] == 3
    assert len(m.cells) > len(free.cells)
    edges = m.points[m.cells[:, [0, 0, 0, 1, 1, 2]]] - m.points[m.cells[:, [1, 2, 3, 2, 3, 3]]]
    assert np.linalg.norm(edges, axis=2).max() <= 3 + 1e-9
    assert not hord.check(a, m, max_edge=2)["passed"]
    # In world units: spacing 0.5, so 2 mm is 4 voxels.
    mm = hord.mesh(a, spacing=(0.5, 0.5, 0.5), angle=15, hausdorff=1, max_edge=2, mm=True)
    assert hord.check(a, mm, max_edge=2, mm=True)["passed"]
    assert hord.check(a, mm)["edges"]["max_world"] <= 2 + 1e-9


def test_progress_and_threads():
    seen = []
    m = hord.mesh(balls(10), threads=1, progress=lambda stage, f: seen.append((stage, f)))
    assert len(m.cells) > 0
    stages = {s for s, _ in seen}
    assert {"fill", "decimate", "verify"} <= stages, stages
    assert all(0.0 <= f <= 1.0 for _, f in seen)

    class Stop(Exception):
        pass

    def stop(stage, f):
        if stage == "fill":
            raise Stop()

    with pytest.raises(Stop):
        hord.mesh(balls(10), progress=stop)


def test_one_slice_volume():
    a = hord.phantom("disk_hole", 24)[:, :, None]  # N x M x 1
    with pytest.warns(UserWarning, match="one voxel thick along z"):
        m = hord.mesh(a, spacing=(1, 1, 2), origin=(5, 6, 7), angle=20, hausdorff=1)
    assert m.dim == 2
    flat = hord.mesh(a[:, :, 0], spacing=(1, 1), origin=(5, 6), angle=20, hausdorff=1)
    assert np.array_equal(m.points, flat.points) and np.array_equal(m.cells, flat.cells)
    with pytest.warns(UserWarning, match="one voxel thick"):
        assert hord.check(a, m, spacing=(1, 1, 2), origin=(5, 6, 7), angle=20, hausdorff=1)["passed"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        slab = hord.mesh(a, spacing=(1, 1, 2), origin=(5, 6, 7), angle=15, hausdorff=0, force_3d=True)
    assert slab.dim == 3  # exact (H = 0): the slab's voxels span z = 7 -/+ 1
    assert np.allclose(slab.points[:, 2].min(), 6) and np.allclose(slab.points[:, 2].max(), 8)


def test_gil_released_while_meshing():
    """Another Python thread keeps running while a mesh is made."""
    done = threading.Event()
    result = {}

    def work():
        result["mesh"] = hord.mesh(balls(22), angle=15, hausdorff=1)
        done.set()

    t = threading.Thread(target=work)
    ticks = 0
    start = time.time()
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.time() - start
    assert len(result["mesh"].cells) > 0
    # With the GIL held this thread would be stuck for the whole call.
    assert ticks > 0.3 * elapsed / 0.002, (ticks, elapsed)


# ------------------------------------------------------------------- errors --

def test_errors_float_negative_empty():
    with pytest.raises(TypeError, match="float64"):
        hord.mesh(np.zeros((4, 4, 4)))
    a = np.zeros((4, 5, 3), np.int32)
    a[0, 1, 2] = -1
    with pytest.raises(ValueError, match=r"voxel \(0, 1, 2\) has value -1; labels must lie in 0..65535"):
        hord.mesh(a)
    a[0, 1, 2] = 70000
    with pytest.raises(ValueError, match=r"voxel \(0, 1, 2\) has value 70000"):
        hord.mesh(a)
    with pytest.raises(ValueError, match=r"size 0 along axis y \(7 x 0 x 4\)"):
        hord.mesh(np.zeros((7, 0, 4), np.uint8))
    with pytest.raises(ValueError, match="a 1D array"):
        hord.mesh(np.zeros(5, np.uint8))
    with pytest.raises(ValueError, match="a 4D array"):
        hord.mesh(np.zeros((2, 2, 2, 2), np.uint8))
    with pytest.raises(TypeError):
        hord.mesh(np.array([["a"]]))
    with pytest.raises(ValueError, match="spacing"):
        hord.mesh(balls(8), spacing=(1, 1))
    with pytest.raises(ValueError, match="angle 40 is above the guaranteed bound"):
        hord.mesh(balls(8), angle=40)
    with pytest.raises(ValueError, match="shorter than one voxel"):
        hord.mesh(balls(8), max_edge=0.5)
    with pytest.raises(ValueError, match="max_edge"):
        hord.mesh(balls(8), max_edge=-2)
    with pytest.raises(ValueError, match="no such file"):
        hord.read_image("/nonexistent/x.nii.gz")
    with pytest.raises(ValueError, match="unknown phantom"):
        hord.phantom("no_such_thing")


def test_read_image_nifti_frames(tmp_path):
    """A NIfTI file whose qform and sform disagree: a warning, and a choice."""
    path = tmp_path / "two.nii"
    a = np.zeros((4, 3, 2), np.uint8)
    a[1, 1, 1] = 1
    hord.write_image(path, a, origin=(1.0, 2.0, 3.0))
    raw = bytearray(path.read_bytes())
    struct.pack_into("<hh", raw, 252, 2, 2)  # qform_code, sform_code: aligned
    srow = list(struct.unpack_from("<12f", raw, 280))
    srow[7] += 126.0  # sform y offset: 126 mm further (RAS)
    struct.pack_into("<12f", raw, 280, *srow)
    path.write_bytes(bytes(raw))
    with pytest.warns(UserWarning, match=r"disagree.*126\.0 mm"):
        itk = hord.read_image(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q = hord.read_image(path, nifti_frame="qform")
        s = hord.read_image(path, nifti_frame="sform")
    assert np.array_equal(q[0], a) and np.array_equal(s[0], a)
    # LPS: the RAS y offset appears negated.
    assert np.allclose(np.array(q[2]) - np.array(s[2]), [0, 126, 0])
    assert np.allclose(itk[2], q[2]) or np.allclose(itk[2], s[2])


def test_phantoms_listed():
    names = [p["name"] for p in hord.phantoms()]
    assert "nested" in names and "disk_hole" in names
    assert hord.phantom("disk_hole", 16).shape == (16, 16)
