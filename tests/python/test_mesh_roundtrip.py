#!/usr/bin/python3
"""Mesh files written by hord, opened with the real readers, and the reverse.

hord -> readers: `hord_testtool write-sample` writes a small known mesh in each
format plus a JSON description; the file is then read with meshio, with gmsh's
Python API (.msh) and with VTK (.vtu, .stl, .obj, .ply), and counts, labels and
coordinates are compared to the JSON (1e-12 relative for double formats, 1e-6
for float32 ones).

readers -> hord: meshio, VTK and gmsh write files (VTK's default appended
base64 + zlib, ASCII, inline binary, raw; meshio's default zlib VTU, ASCII VTU,
MSH 4.1 / 2.2 ASCII and binary, Medit), which `hord_testtool read-mesh` reads;
its JSON dump is compared to what was written.

Run with Debian's /usr/bin/python3 (python3-meshio, python3-gmsh, python3-vtk9):
  test_mesh_roundtrip.py --hord CLI --testtool TESTTOOL --tmp DIR
Exits non-zero, listing every mismatch, if anything differs.
"""
import argparse
import json
import os
import shutil
import struct
import subprocess
import sys
import warnings

import numpy as np

warnings.filterwarnings("ignore")
import meshio  # noqa: E402
import gmsh  # noqa: E402
import vtk  # noqa: E402
from vtk.util import numpy_support as vnp  # noqa: E402

TETRA, TRIANGLE, LINE = 10, 5, 3
checked = []
failures = []


def check(cond, what):
    if cond:
        checked.append(what)
        print("ok  ", what, flush=True)
    else:
        failures.append(what)
        print("MISMATCH:", what, flush=True)
    return cond


def close(got, want, rel, what):
    got = np.asarray(got, dtype=float)
    want = np.asarray(want, dtype=float)
    if got.shape != want.shape:
        return check(False, f"{what}: shape {got.shape} != {want.shape}")
    scale = max(1.0, float(np.abs(want).max()) if want.size else 1.0)
    err = float(np.abs(got - want).max()) if want.size else 0.0
    return check(err <= rel * scale, f"{what}: max error {err:.3g} (tolerance {rel * scale:.3g})")


def pad3(p):
    p = np.asarray(p, dtype=float)
    if p.ndim == 2 and p.shape[1] == 2:
        p = np.column_stack([p, np.zeros(len(p))])
    return p


class Tools:
    def __init__(self, testtool, tmp):
        self.testtool = testtool
        self.tmp = tmp

    def run(self, *args):
        r = subprocess.run([self.testtool, *args], capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"{self.testtool} {' '.join(args)} failed: {r.stderr.strip()}")
        return r.stdout

    def sample(self, name, dim, fmt, *extra):
        path = os.path.join(self.tmp, f"{name}.{fmt}")
        expect = path + ".json"
        self.run("write-sample", "--dim", str(dim), "--format", fmt, "-o", path, "--expect", expect, *extra)
        with open(expect) as f:
            return path, json.load(f)

    def read(self, path, *extra):
        out = path + ".read.json"
        self.run("read-mesh", path, "--json", out, *extra)
        with open(out) as f:
            return json.load(f)


# ---- hord -> real readers: volume meshes ----------------------------------


def meshio_volume(path, exp, what, file_format=None, grouped=False):
    """meshio's view. For .msh the cell data gmsh:physical holds physical tags
    (labels <= 0 are mapped, see mesh_io.hpp) and field_data the names. MSH 4.1
    nodes come per entity and meshio keeps the file order, so with grouped=True
    cells are compared by their vertex coordinates (a multiset)."""
    m = meshio.read(path, file_format=file_format) if file_format else meshio.read(path)
    dim = exp["dim"]
    ctype = "tetra" if dim == 3 else "triangle"
    cells, labels = [], []
    label_key = None
    for key in ("material", "gmsh:physical", "medit:ref"):
        if key in m.cell_data:
            label_key = key
            break
    for b, block in enumerate(m.cells):
        if block.type != ctype:
            continue
        cells.extend(block.data.tolist())
        if label_key:
            labels.extend(np.asarray(m.cell_data[label_key][b]).astype(int).tolist())
    want_labels = list(exp["labels"])
    if label_key == "gmsh:physical":
        tags = {int(k): v for k, v in exp["physical_tags"].items()}
        want_labels = [tags[l] for l in exp["labels"]]
        names = {n: (int(v[0]), int(v[1])) for n, v in m.field_data.items()}
        want_names = {f"material_{l}": (t, dim) for l, t in tags.items()}
        check(names == want_names, f"{what} meshio $PhysicalNames {names}")
    if not label_key:  # Abaqus: element sets ELSET=MAT<label> (MATm<-label>)
        offsets, start = [], 0
        for block in m.cells:
            offsets.append(start)
            start += len(block.data)
        labels = [None] * start
        for name, sets in m.cell_sets.items():
            if name.startswith("MAT"):
                lab = int(name[3:].replace("m", "-"))
                for b, idx in enumerate(sets):
                    for i in np.asarray(idx).tolist():
                        labels[offsets[b] + i] = lab
        label_key = "ELSET cell_sets"
    check(len(cells) == len(exp["cells"]), f"{what} meshio cell count {len(cells)} == {len(exp['cells'])}")
    check(len(m.points) == len(exp["points"]), f"{what} meshio point count {len(m.points)}")
    if grouped:
        def key(points, cs, ls):
            p = pad3(points)
            return sorted((tuple(p[np.asarray(c)].ravel().tolist()), int(l)) for c, l in zip(cs, ls))
        check(key(m.points, cells, labels) == key(exp["points"], exp["cells"], want_labels),
              f"{what} meshio cells (by exact vertex coordinates) and labels ({label_key})")
        close(np.sort(pad3(m.points), axis=0), np.sort(pad3(exp["points"]), axis=0), 1e-12,
              f"{what} meshio point set")
    else:
        close(pad3(m.points), exp["points"], 1e-12, f"{what} meshio points")
        check(cells == exp["cells"], f"{what} meshio cells in order")
        check(labels == want_labels, f"{what} meshio labels ({label_key})")


def gmsh_volume(path, exp, what):
    dim = exp["dim"]
    etype = 4 if dim == 3 else 2
    gmsh.clear()
    gmsh.open(path)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    order = np.argsort(tags)
    check(np.array_equal(tags[order], np.arange(1, len(exp["points"]) + 1)), f"{what} gmsh node tags 1..N")
    close(coords.reshape(-1, 3)[order], exp["points"], 1e-12, f"{what} gmsh node coordinates")
    want_tags = {int(k): v for k, v in exp["physical_tags"].items()}
    groups = gmsh.model.getPhysicalGroups(dim)
    check(sorted(t for _, t in groups) == sorted(want_tags.values()),
          f"{what} gmsh physical groups {sorted(t for _, t in groups)} == tags of labels {want_tags}")
    cells = [None] * len(exp["cells"])
    labels = [None] * len(exp["cells"])
    tag_label = {t: l for l, t in want_tags.items()}
    for d, ptag in groups:
        name = gmsh.model.getPhysicalName(d, ptag)
        label = tag_label.get(ptag)
        check(name == f"material_{label}", f"{what} gmsh physical {ptag} named {name!r}")
        count = 0
        for ent in gmsh.model.getEntitiesForPhysicalGroup(d, ptag):
            types, etags, enodes = gmsh.model.mesh.getElements(d, ent)
            for t, et, en in zip(types, etags, enodes):
                if t != etype:
                    continue
                en = en.reshape(len(et), -1)
                for e, nodes in zip(et.tolist(), en.tolist()):
                    cells[e - 1] = [n - 1 for n in nodes]
                    labels[e - 1] = label
                count += len(et)
        want = sum(1 for l in exp["labels"] if l == label)
        check(count == want, f"{what} gmsh elements in physical group {ptag} (label {label}): {count} == {want}")
    check(cells == exp["cells"], f"{what} gmsh element connectivity by element tag")
    check(labels == exp["labels"], f"{what} gmsh element labels")


def vtk_ugrid(path):
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    if r.GetErrorCode() != 0:
        raise RuntimeError(f"VTK could not read {path}")
    return r.GetOutput()


def vtk_cells(g):
    conn = vnp.vtk_to_numpy(g.GetCells().GetConnectivityArray()).tolist()
    offs = vnp.vtk_to_numpy(g.GetCells().GetOffsetsArray()).tolist()
    return [conn[offs[i]:offs[i + 1]] for i in range(len(offs) - 1)]


def vtk_volume(path, exp, what):
    g = vtk_ugrid(path)
    dim = exp["dim"]
    close(vnp.vtk_to_numpy(g.GetPoints().GetData()), exp["points"], 1e-12, f"{what} VTK points")
    check(g.GetPoints().GetDataType() == vtk.VTK_DOUBLE, f"{what} VTK points are Float64")
    types = vnp.vtk_to_numpy(g.GetCellTypesArray()).tolist()
    want_type = TETRA if dim == 3 else TRIANGLE
    check(types == [want_type] * len(exp["cells"]), f"{what} VTK cell types all {want_type}")
    check(vtk_cells(g) == exp["cells"], f"{what} VTK connectivity")
    mat = g.GetCellData().GetArray("material")
    check(mat is not None and mat.GetDataType() == vtk.VTK_INT, f"{what} VTK Int32 cell array 'material'")
    if mat is not None:
        check(vnp.vtk_to_numpy(mat).tolist() == exp["labels"], f"{what} VTK material values")


# ---- hord -> real readers: surfaces ----------------------------------------


def facet_coords(points, cells):
    points = pad3(points)
    return np.asarray([[points[v] for v in c] for c in cells], dtype=float).reshape(len(cells), -1, 3)


def expected_facets(exp):
    s = exp["surface"]
    return np.asarray(s["facets"], dtype=float).reshape(len(s["facets"]), -1, 3), s


def group_index(s):
    groups = [tuple(g) for g in s["groups"]]
    return [groups.index(tuple(k)) for k in s["keys"]]


def stl_attributes(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack_from("<I", data, 80)
    return n, [struct.unpack_from("<H", data, 84 + 50 * i + 48)[0] for i in range(n)], data[:5]


def check_stl(path, exp, what):
    want, s = expected_facets(exp)
    m = meshio.read(path)
    tri = [b.data for b in m.cells if b.type == "triangle"]
    got = facet_coords(m.points, np.concatenate(tri)) if tri else np.zeros((0, 3, 3))
    close(got, want, 1e-6, f"{what} meshio STL triangles (float32)")
    r = vtk.vtkSTLReader()
    r.SetFileName(path)
    r.Update()
    o = r.GetOutput()
    cells = [[o.GetCell(i).GetPointId(k) for k in range(3)] for i in range(o.GetNumberOfCells())]
    close(facet_coords(vnp.vtk_to_numpy(o.GetPoints().GetData()), cells), want, 1e-6, f"{what} VTK STL triangles")
    n, attrs, head = stl_attributes(path)
    check(n == len(want) and head != b"solid", f"{what} STL binary header and count {n}")
    check(attrs == group_index(s), f"{what} STL attribute word = index of the sorted label pair")


def obj_groups(path):
    names = []
    with open(path) as f:
        for line in f:
            if line.startswith("g "):
                names.append(line.split()[1])
    return names


def check_obj(path, exp, what):
    want, s = expected_facets(exp)
    k = s["vertices_per_facet"]
    kind = "material" if s["kind"] == "materials" else "interface"
    want_names = [f"{kind}_{g[0]}" if kind == "material" else f"{kind}_{g[0]}_{g[1]}" for g in s["groups"]]
    check(obj_groups(path) == want_names, f"{what} OBJ groups {want_names}")
    if k == 3:
        m = meshio.read(path)
        check(len(m.points) == s["num_points"], f"{what} meshio OBJ holds only used points ({len(m.points)})")
        blocks = [b.data for b in m.cells]
        got = facet_coords(m.points, np.concatenate(blocks))
        close(got, want, 1e-12, f"{what} meshio OBJ faces (double precision)")
        check([len(b) for b in blocks] == [group_index(s).count(i) for i in range(len(s["groups"]))],
              f"{what} meshio OBJ faces per group")
    r = vtk.vtkOBJReader()
    r.SetFileName(path)
    r.Update()
    o = r.GetOutput()
    cells = [[o.GetCell(i).GetPointId(j) for j in range(k)] for i in range(o.GetNumberOfCells())]
    close(facet_coords(vnp.vtk_to_numpy(o.GetPoints().GetData()), cells), want, 1e-6,
          f"{what} VTK OBJ {'faces' if k == 3 else 'lines'} (VTK reads float32)")
    gid = o.GetCellData().GetArray("GroupIds")
    if gid is not None and gid.GetNumberOfTuples() == len(cells):  # VTK gives none for lines
        check(vnp.vtk_to_numpy(gid).astype(int).tolist() == group_index(s), f"{what} VTK OBJ GroupIds")


def parse_ply(path):
    """Direct parse of hord's binary PLY (header, double vertices, faces or edges)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    elements = []
    for line in header:
        w = line.split()
        if w[0] == "element":
            elements.append([w[1], int(w[2]), []])
        elif w[0] == "property":
            elements[-1][2].append(w[1:])
    check(header[1] == "format binary_little_endian 1.0", f"{path}: PLY binary little endian")
    pos = end
    out = {}
    for name, n, props in elements:
        rows = []
        for _ in range(n):
            row = {}
            for p in props:
                if p[0] == "list":
                    (cnt,) = struct.unpack_from("<B", data, pos)
                    pos += 1
                    row[p[3]] = list(struct.unpack_from(f"<{cnt}i", data, pos))
                    pos += 4 * cnt
                else:
                    code = {"double": "d", "int": "i"}[p[0]]
                    (row[p[1]],) = struct.unpack_from("<" + code, data, pos)
                    pos += struct.calcsize(code)
            rows.append(row)
        out[name] = rows
    check(pos == len(data), f"{path}: PLY data size matches its header")
    return out


def check_ply(path, exp, what):
    want, s = expected_facets(exp)
    k = s["vertices_per_facet"]
    ply = parse_ply(path)
    pts = [[v["x"], v["y"], v["z"]] for v in ply["vertex"]]
    check(len(pts) == s["num_points"], f"{what} PLY holds only used points ({len(pts)})")
    if k == 3:
        faces = [f["vertex_indices"] for f in ply["face"]]
        if s["kind"] == "materials":
            props = [[f["material"], f["material"]] for f in ply["face"]]
        else:
            props = [[f["label_a"], f["label_b"]] for f in ply["face"]]
    else:
        faces = [[e["vertex1"], e["vertex2"]] for e in ply["edge"]]
        props = [[e["label_a"], e["label_b"]] for e in ply["edge"]]
    close(facet_coords(pts, faces), want, 1e-12, f"{what} PLY (direct parse) facets")
    check(props == s["keys"], f"{what} PLY per-facet label properties")
    if k == 3:
        r = vtk.vtkPLYReader()
        r.SetFileName(path)
        r.Update()
        o = r.GetOutput()
        cells = [[o.GetCell(i).GetPointId(j) for j in range(3)] for i in range(o.GetNumberOfCells())]
        close(facet_coords(vnp.vtk_to_numpy(o.GetPoints().GetData()), cells), want, 1e-6,
              f"{what} VTK PLY faces (VTK reads float32)")
        # meshio 5.0's binary PLY reader assumes a face holds only its vertex
        # list, so it cannot read faces with extra properties (any such file).
        try:
            m = meshio.read(path)
            got = facet_coords(m.points, np.concatenate([b.data for b in m.cells]))
            close(got, want, 1e-12, f"{what} meshio PLY faces")
        except Exception as e:  # noqa: BLE001
            check(meshio.__version__.startswith("5.0"),
                  f"{what} meshio {meshio.__version__} cannot read PLY faces with properties ({type(e).__name__}); "
                  "known limitation of meshio 5.0")


def check_vtu_interfaces(path, exp, what):
    s = exp["surface"]
    want = np.asarray(s["facets"], dtype=float)
    k = s["vertices_per_facet"]
    g = vtk_ugrid(path)
    cells = vtk_cells(g)
    pts = vnp.vtk_to_numpy(g.GetPoints().GetData())
    close(facet_coords(pts, cells), want.reshape(len(cells), k, 3), 1e-12, f"{what} VTK interface facets")
    check(len(pts) == s["num_points"], f"{what} VTK interface points are the used ones")
    types = vnp.vtk_to_numpy(g.GetCellTypesArray()).tolist()
    check(types == [TRIANGLE if k == 3 else LINE] * len(cells), f"{what} VTK cell types")
    a = vnp.vtk_to_numpy(g.GetCellData().GetArray("label_a")).tolist()
    b = vnp.vtk_to_numpy(g.GetCellData().GetArray("label_b")).tolist()
    check([[x, y] for x, y in zip(a, b)] == s["keys"], f"{what} VTK label_a/label_b")
    m = meshio.read(path)
    check(np.asarray(m.cell_data["label_a"][0]).tolist() == a, f"{what} meshio label_a")


# ---- real writers -> hord --------------------------------------------------


def compare_read(got, points, cells, labels, dim, what, rel=1e-15, source=None):
    check(got["dim"] == dim, f"{what}: hord reads a {got['dim']}D mesh (want {dim}D)")
    close(got["points"], pad3(points), rel, f"{what}: hord points")
    check(got["cells"] == [list(map(int, c)) for c in cells], f"{what}: hord cells")
    check(got["labels"] == [int(l) for l in labels], f"{what}: hord labels (from {got['label_source']})")
    if source:
        check(got["label_source"].startswith(source), f"{what}: labels from {source} ({got['label_source']})")
    check(got["ignored_cells"] == 0, f"{what}: no ignored cells")


def meshio_writers(tools, exp, tag):
    dim = exp["dim"]
    pts = np.asarray(exp["points"], dtype=float)
    if dim == 2:
        pts2 = pts[:, :2]
    cells = np.asarray(exp["cells"], dtype=np.int64)
    labels = np.asarray(exp["labels"], dtype=np.int32)
    ctype = "tetra" if dim == 3 else "triangle"
    one = meshio.Mesh(pts, [(ctype, cells)], cell_data={"material": [labels]})
    variants = [
        ("vtu_default", one, {}, "vtu binary (inline base64) zlib"),
        ("vtu_ascii", one, {"binary": False}, "vtu ascii"),
        ("vtu_raw", one, {"compression": None}, "vtu binary (inline base64),"),
    ]
    for name, mesh, kw, fmt in variants:
        path = os.path.join(tools.tmp, f"meshio_{tag}_{name}.vtu")
        mesh.write(path, **kw)
        got = tools.read(path)
        check(got["format"].startswith(fmt), f"meshio {name}: hord sees {got['format']!r}")
        compare_read(got, pts, cells, labels, dim, f"meshio {tag} {name}", 1e-10 if "ascii" in name else 1e-15,
                     "material")
    # Gmsh 2.2: one block in order; physical = label, geometrical = label.
    g22 = meshio.Mesh(pts, [(ctype, cells)],
                      cell_data={"gmsh:physical": [labels], "gmsh:geometrical": [labels]})
    for binary in (False, True):
        path = os.path.join(tools.tmp, f"meshio_{tag}_22{'b' if binary else ''}.msh")
        g22.write(path, file_format="gmsh22", binary=binary)
        got = tools.read(path)
        compare_read(got, pts, cells, labels, dim, f"meshio {tag} msh2.2 {'binary' if binary else 'ascii'}",
                     1e-15, "gmsh:physical")
    # Gmsh 4.1: needs one block (entity) per label and node entities.
    ulabels = sorted(set(labels.tolist()))
    order = np.concatenate([np.nonzero(labels == l)[0] for l in ulabels])
    blocks = [(ctype, cells[labels == l]) for l in ulabels]
    ent = {l: i + 1 for i, l in enumerate(ulabels)}
    owner = np.zeros(len(pts), dtype=int)
    seen = np.zeros(len(pts), dtype=bool)
    for l in ulabels:
        for c in cells[labels == l]:
            for v in c:
                if not seen[v]:
                    seen[v] = True
                    owner[v] = ent[l]
    dim_tags = np.column_stack([np.full(len(pts), dim), owner])
    g41 = meshio.Mesh(pts, blocks, point_data={"gmsh:dim_tags": dim_tags},
                      cell_data={"gmsh:physical": [np.full(len(b[1]), l, dtype=np.int32) for l, b in zip(ulabels, blocks)],
                                 "gmsh:geometrical": [np.full(len(b[1]), ent[l], dtype=np.int32) for l, b in
                                                      zip(ulabels, blocks)]})
    for binary in (False, True):
        path = os.path.join(tools.tmp, f"meshio_{tag}_41{'b' if binary else ''}.msh")
        g41.write(path, file_format="gmsh", binary=binary)
        got = tools.read(path)
        compare_read(got, pts, cells[order], labels[order], dim,
                     f"meshio {tag} msh4.1 {'binary' if binary else 'ascii'}", 1e-15, "gmsh:physical")
    # Medit.
    path = os.path.join(tools.tmp, f"meshio_{tag}.mesh")
    med = meshio.Mesh(pts2 if dim == 2 else pts, [(ctype, cells)], cell_data={"medit:ref": [labels]})
    med.write(path)
    compare_read(tools.read(path), pts, cells, labels, dim, f"meshio {tag} medit", 1e-15, "medit:ref")


def vtk_grid(exp):
    dim = exp["dim"]
    g = vtk.vtkUnstructuredGrid()
    pts = vtk.vtkPoints()
    pts.SetDataTypeToDouble()
    pts.SetData(vnp.numpy_to_vtk(np.asarray(exp["points"], dtype=float), deep=True))
    g.SetPoints(pts)
    ctype = TETRA if dim == 3 else TRIANGLE
    ids = vtk.vtkIdList()
    for c in exp["cells"]:
        ids.Reset()
        for v in c:
            ids.InsertNextId(v)
        g.InsertNextCell(ctype, ids)
    a = vnp.numpy_to_vtk(np.asarray(exp["labels"], dtype=np.int32), deep=True)
    a.SetName("MaterialIds")
    g.GetCellData().AddArray(a)
    return g


def vtk_writers(tools, exp, tag):
    g = vtk_grid(exp)
    variants = [
        ("default", lambda w: None, "vtu appended base64 zlib, UInt32 header"),
        ("ascii", lambda w: w.SetDataModeToAscii(), "vtu ascii"),
        ("binary", lambda w: w.SetDataModeToBinary(), "vtu binary (inline base64) zlib"),
        ("raw", lambda w: (w.EncodeAppendedDataOff(), w.SetCompressorTypeToNone(), w.SetHeaderTypeToUInt64()),
         "vtu appended raw, UInt64 header"),
        ("raw_zlib", lambda w: w.EncodeAppendedDataOff(), "vtu appended raw zlib"),
        ("binary_plain", lambda w: (w.SetDataModeToBinary(), w.SetCompressorTypeToNone()), "vtu binary (inline base64),"),
    ]
    for name, setup, fmt in variants:
        path = os.path.join(tools.tmp, f"vtk_{tag}_{name}.vtu")
        w = vtk.vtkXMLUnstructuredGridWriter()
        w.SetInputData(g)
        w.SetFileName(path)
        setup(w)
        check(w.Write() == 1, f"VTK wrote {path}")
        got = tools.read(path)
        check(got["format"] == fmt or got["format"].startswith(fmt), f"VTK {name}: hord sees {got['format']!r}")
        compare_read(got, exp["points"], exp["cells"], exp["labels"], exp["dim"], f"VTK {tag} {name}",
                     1e-15, "MaterialIds")


def gmsh_writers(tools):
    """A real Gmsh mesh (two boxes, physical groups 7 and 9) in all four encodings."""
    gmsh.clear()
    gmsh.model.add("boxes")
    gmsh.model.occ.addBox(0, 0, 0, 1, 1, 1)
    gmsh.model.occ.addBox(1, 0, 0, 1.5, 1, 1)
    gmsh.model.occ.fragment([(3, 1)], [(3, 2)])
    gmsh.model.occ.synchronize()
    gmsh.model.addPhysicalGroup(3, [1], 7)
    gmsh.model.addPhysicalGroup(3, [2], 9)
    gmsh.model.setPhysicalName(3, 9, "right")
    gmsh.model.addPhysicalGroup(2, [1], 100)  # a boundary surface: triangles to ignore
    gmsh.option.setNumber("Mesh.MeshSizeMax", 0.4)
    gmsh.model.mesh.generate(3)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    order = np.argsort(tags)
    points = coords.reshape(-1, 3)[order]
    index = {int(t): i for i, t in enumerate(tags[order])}
    cells = {}
    for ptag, label in ((7, 7), (9, 9)):
        for ent in gmsh.model.getEntitiesForPhysicalGroup(3, ptag):
            for t, et, en in zip(*gmsh.model.mesh.getElements(3, ent)):
                if t == 4:
                    for e, nodes in zip(et.tolist(), en.reshape(len(et), 4).tolist()):
                        cells[e] = ([index[n] for n in nodes], label)
    keys = sorted(cells)
    want_cells = [cells[k][0] for k in keys]
    want_labels = [cells[k][1] for k in keys]
    # Plain, and with every element (points, lines, triangles: ignored) and
    # parametric node coordinates.
    variants = [(v, b, 0) for v in (4.1, 2.2) for b in (0, 1)] + [(4.1, 0, 1), (4.1, 1, 1)]
    for version, binary, extras in variants:
        path = os.path.join(tools.tmp, f"gmsh_{version}_{binary}_{extras}.msh")
        gmsh.option.setNumber("Mesh.MshFileVersion", version)
        gmsh.option.setNumber("Mesh.Binary", binary)
        gmsh.option.setNumber("Mesh.SaveAll", extras)
        gmsh.option.setNumber("Mesh.SaveParametric", extras)
        gmsh.write(path)
        got = tools.read(path)
        what = (f"gmsh-written msh {version} {'binary' if binary else 'ascii'}"
                f"{' SaveAll+SaveParametric' if extras else ''}")
        check(got["dim"] == 3, f"{what}: 3D")
        close(got["points"], points, 1e-15, f"{what}: hord points")
        check(got["cells"] == want_cells, f"{what}: hord tetrahedra ({len(want_cells)})")
        check(got["labels"] == want_labels, f"{what}: hord labels = physical groups 7/9")
        check(got["ignored_cells"] > 0, f"{what}: boundary triangles ignored ({got['ignored_cells']})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hord", required=True)
    ap.add_argument("--testtool", required=True)
    ap.add_argument("--tmp", required=True)
    args = ap.parse_args()
    tmp = os.path.join(args.tmp, "py_mesh_roundtrip")
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    tools = Tools(args.testtool, tmp)
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    try:
        for dim in (3, 2):
            d = f"{dim}d"
            # Volume formats.
            path, exp = tools.sample(f"vol{d}", dim, "vtu")
            meshio_volume(path, exp, f"vtu {d}")
            vtk_volume(path, exp, f"vtu {d}")
            compare_read(tools.read(path), exp["points"], exp["cells"], exp["labels"], dim, f"hord vtu {d}")
            for version, binary in ((41, False), (41, True), (22, False), (22, True)):
                extra = ["--msh-version", str(version)] + (["--binary"] if binary else [])
                name = f"msh{version}{'b' if binary else ''}"
                for shift in (0, -2):  # -2: labels <= 0 use the mapped physical tags
                    e = extra + ["--label-shift", str(shift)]
                    path, exp = tools.sample(f"{name}{d}s{-shift}", dim, "msh", *e)
                    what = f"{name} {d} labels{'+' if shift >= 0 else ''}{shift}"
                    meshio_volume(path, exp, what, "gmsh", grouped=version == 41)
                    gmsh_volume(path, exp, what)
                    compare_read(tools.read(path), exp["points"], exp["cells"], exp["labels"], dim, f"hord {what}")
            path, exp = tools.sample(f"med{d}", dim, "mesh")
            meshio_volume(path, exp, f"medit {d}")
            compare_read(tools.read(path), exp["points"], exp["cells"], exp["labels"], dim, f"hord medit {d}")
            path, exp = tools.sample(f"inp{d}", dim, "inp")
            meshio_volume(path, exp, f"abaqus {d}", grouped=True)
            # Surface formats: 3D interfaces, or the 2D mesh's triangles per material.
            for fmt, fn in (("stl", check_stl), ("obj", check_obj), ("ply", check_ply)):
                path, exp = tools.sample(f"surf{d}", dim, fmt)
                fn(path, exp, f"{fmt} {d} {exp['surface']['kind']}")
            path, exp = tools.sample(f"ifc{d}", dim, "vtu", "--interfaces")
            check_vtu_interfaces(path, exp, f"interfaces vtu {d}")
            # Real writers -> hord.
            _, exp = tools.sample(f"ref{d}", dim, "vtu")
            meshio_writers(tools, exp, d)
            vtk_writers(tools, exp, d)
        # 2D interfaces (segments): OBJ lines, PLY edges.
        path, exp = tools.sample("seg2d", 2, "obj", "--interfaces")
        check_obj(path, exp, "obj 2d segments")
        path, exp = tools.sample("seg2d", 2, "ply", "--interfaces")
        check_ply(path, exp, "ply 2d segments")
        # Split interfaces: one STL per pair, named stem_A_B.stl.
        path, exp = tools.sample("split3d", 3, "stl", "--split")
        stem = path[:-4]
        total = 0
        for a, b in exp["surface"]["groups"]:
            f = f"{stem}_{a}_{b}.stl"
            n, attrs, _ = stl_attributes(f) if os.path.exists(f) else (0, [], b"")
            check(os.path.exists(f), f"split STL {os.path.basename(f)} exists")
            total += n
        check(total == len(exp["surface"]["facets"]) and not os.path.exists(path), "split STL: all facets, no base file")
        gmsh_writers(tools)
    finally:
        gmsh.finalize()
    print(f"{len(checked)} checks passed, {len(failures)} failed")
    if failures:
        for f in failures:
            print("FAILED:", f)
        sys.exit(1)
    print("checked: hord -> meshio/gmsh/VTK for vtu, msh 4.1/2.2 ascii/binary, medit, abaqus, stl, obj, ply "
          "(2D and 3D, labels <= 0, interfaces, split); meshio/VTK/gmsh -> hord read_mesh")


if __name__ == "__main__":
    main()
