#!/usr/bin/python3
"""Facet tags of `hord mesh` output, checked with the real readers.

For a 3D phantom, a 3D random image and a 2D phantom, `hord mesh` writes
.vtu (+ _facets.vtu), .msh 4.1 and 2.2, ASCII and binary,
.mesh and .xdmf (+ .h5), each with --report (the .vtu and .xdmf by hord mesh, the others from the
.vtu by hord_testtool tag-mesh, which calls the same writers). The expected facets are computed
here from the volume cells alone (numpy): every face of one cell (against the
outside = background 0) or of two cells with different labels, keyed by its
vertex coordinates, with its unordered label pair. Then:
  report   "facet_tags": tag t -> name boundary_A / interface_A_B, materials,
           facet count; tags numbered by the sorted pairs
  meshio   .msh (triangle/line blocks, gmsh:physical, field_data names),
           .mesh (medit:ref), _facets.vtu (facet_tag, material_a/b), and each
           grid of the .xdmf (meshio reads one grid per file)
  gmsh     physical groups of dimension D-1, their names, their entities and
           elements, and the volume entities' boundaries (getAdjacencies)
  VTK      _facets.vtu triangles / lines and arrays
  dolfinx  XDMFFile.read_mesh / read_meshtags("cell_tags") /
           read_meshtags("facet_tags"): every tagged facet and cell (by its
           vertex coordinates) has the expected tag; facet counts per tag
           (skipped with a message when python3-dolfinx is missing)
Run with Debian's /usr/bin/python3:
  test_facet_tags.py --hord CLI --testtool TESTTOOL --tmp DIR
"""
import argparse
import json
import os
import subprocess
import sys
import warnings
import xml.etree.ElementTree as ET

import numpy as np

warnings.filterwarnings("ignore")
import meshio  # noqa: E402
import gmsh  # noqa: E402
import vtk  # noqa: E402
from vtk.util import numpy_support as vnp  # noqa: E402

checked, failures = [], []


def check(cond, what):
    (checked if cond else failures).append(what)
    print(("ok   " if cond else "MISMATCH: ") + what, flush=True)
    return cond


def run(*cmd):
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed ({r.returncode}): {r.stderr.strip()}")
    return r.stdout


def pad3(p):
    p = np.asarray(p, dtype=float)
    return np.column_stack([p, np.zeros(len(p))]) if p.shape[1] == 2 else p


def keys_of(points, cells):
    """One key per cell: its sorted vertex coordinates (exact doubles)."""
    p = pad3(points)
    return [tuple(sorted(tuple(p[v]) for v in c)) for c in np.asarray(cells).tolist()]


def expected_facets(points, cells, labels, background=0):
    """{coordinate key: (a, b)} for every boundary facet, from the cells alone."""
    cells = np.asarray(cells)
    labels = np.asarray(labels)
    k = cells.shape[1]
    faces = np.concatenate([np.delete(cells, i, axis=1) for i in range(k)])
    lab = np.tile(labels, k)
    uniq, inv, cnt = np.unique(np.sort(faces, axis=1), axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    order = np.argsort(inv, kind="stable")
    ls = lab[order]
    start = np.searchsorted(inv[order], np.arange(len(uniq)))
    a = ls[start]
    b = np.where(cnt >= 2, ls[np.minimum(start + 1, len(ls) - 1)], background)
    assert cnt.max() <= 2, "non-manifold test mesh"
    keep = (cnt == 1) | (a != b)
    pairs = np.sort(np.column_stack([a, b]), axis=1)[keep]
    return dict(zip(keys_of(points, uniq[keep]), map(tuple, pairs.tolist())))


def compare(got_keys, got_tags, want, tag_pair, what):
    """got: facet keys with tags; want: key -> pair; tag_pair: tag -> pair."""
    check(len(got_keys) == len(want), f"{what}: {len(got_keys)} facets == {len(want)} expected")
    got = {}
    for k, t in zip(got_keys, got_tags):
        got[k] = tag_pair.get(int(t))
    check(len(got) == len(got_keys), f"{what}: no facet written twice")
    bad = sum(1 for k, p in want.items() if got.get(k) != p)
    check(bad == 0, f"{what}: every facet carries the tag of its material pair ({bad} wrong or missing)")


def single_grid_files(xdmf):
    """meshio reads one grid per XDMF: write one file per grid next to it."""
    tree = ET.parse(xdmf)
    root = tree.getroot()
    domain = root.find("Domain")
    out = {}
    for grid in domain.findall("Grid"):
        r = ET.Element("Xdmf", root.attrib)
        d = ET.SubElement(r, "Domain")
        d.append(grid)
        path = f"{xdmf[:-5]}.{grid.get('Name')}.xdmf"
        ET.ElementTree(r).write(path)
        out[grid.get("Name")] = path
    return out


def check_case(name, image, dim, tmp, hord, testtool, dolfinx_ok):
    base = os.path.join(tmp, f"ft_{name}")
    outs = {
        "vtu": (f"{base}.vtu", []),
        "msh41": (f"{base}.msh", []),
        "msh22": (f"{base}_22.msh", ["--msh-version", "22"]),
        "msh22b": (f"{base}_22b.msh", ["--msh-version", "22", "--msh-binary"]),
        "msh41b": (f"{base}_41b.msh", ["--msh-binary"]),
        "medit": (f"{base}.mesh", []),
        "xdmf": (f"{base}.xdmf", []),
    }
    reports = {}
    # hord mesh writes the .vtu and the .xdmf; the other formats are written
    # from the .vtu by `hord_testtool tag-mesh` (read_mesh, then write_mesh
    # with facet tags: the same writer code hord mesh calls), which saves
    # meshing the image six times.
    for key in ("vtu", "xdmf"):
        path, extra = outs[key]
        rep = f"{path}.json"
        run(hord, "mesh", image, "-o", path, "--angle", "15", "--hausdorff", "1", "-q", "--no-verify",
            "--report", rep, *extra)
        with open(rep) as f:
            reports[key] = json.load(f)["facet_tags"]
    for key in ("msh41", "msh22", "msh22b", "msh41b", "medit"):
        path, extra = outs[key]
        rep = f"{path}.json"
        run(testtool, "tag-mesh", outs["vtu"][0], "-o", path, "--json", rep, *extra)
        with open(rep) as f:
            reports[key] = json.load(f)
    # The volume, from the .vtu (exact, in order).
    m = meshio.read(outs["vtu"][0])
    ctype = "tetra" if dim == 3 else "triangle"
    ftype = "triangle" if dim == 3 else "line"
    cells = np.concatenate([b.data for b in m.cells if b.type == ctype])
    labels = np.concatenate([m.cell_data["material"][i] for i, b in enumerate(m.cells) if b.type == ctype])
    points = m.points
    want = expected_facets(points, cells, labels, 0)
    pairs = sorted(set(want.values()))
    what = f"{name} ({dim}D, {len(cells)} cells, {len(want)} facets, {len(pairs)} pairs)"
    print(f"--- {what}", flush=True)

    # Report: the numbering and the counts, identical for every format.
    rep = reports["xdmf"]
    check(rep["written"] and rep["background"] == 0 and rep["dimension"] == dim - 1, f"{name}: report header")
    check([tuple(t["materials"]) for t in rep["tags"]] == pairs, f"{name}: report tags = sorted pairs")
    check([t["tag"] for t in rep["tags"]] == list(range(1, len(pairs) + 1)), f"{name}: tags 1..{len(pairs)}")
    names = [f"boundary_{b if a == 0 else a}" if 0 in (a, b) else f"interface_{a}_{b}" for a, b in pairs]
    check([t["name"] for t in rep["tags"]] == names, f"{name}: report names")
    counts = {p: 0 for p in pairs}
    for p in want.values():
        counts[p] += 1
    check([t["facets"] for t in rep["tags"]] == [counts[p] for p in pairs], f"{name}: report facet counts")
    check(all(r["tags"] == rep["tags"] for r in reports.values()),
          f"{name}: same tags in the reports of hord mesh (.vtu, .xdmf) and tag-mesh (.msh, .mesh)")
    tag_pair = {t["tag"]: tuple(t["materials"]) for t in rep["tags"]}
    tag_name = {t["tag"]: t["name"] for t in rep["tags"]}

    # meshio: .msh (physical = tag, names in field_data), .mesh (medit:ref).
    for key in ("msh41", "msh22", "msh22b", "msh41b"):
        mm = meshio.read(outs[key][0])
        fk, ft = [], []
        for i, b in enumerate(mm.cells):
            if b.type == ftype:
                fk += keys_of(mm.points, b.data)
                ft += np.asarray(mm.cell_data["gmsh:physical"][i]).tolist()
        compare(fk, ft, want, tag_pair, f"{name} meshio {key}")
        fd = {n: (int(v[0]), int(v[1])) for n, v in mm.field_data.items() if not n.startswith("material_")}
        check(fd == {tag_name[t]: (t, dim - 1) for t in tag_name}, f"{name} meshio {key} facet group names")
        nvol = sum(len(b.data) for b in mm.cells if b.type == ctype)
        check(nvol == len(cells), f"{name} meshio {key} volume cells unchanged")
    mm = meshio.read(outs["medit"][0])
    fk, ft = [], []
    for i, b in enumerate(mm.cells):
        if b.type == ftype:
            fk += keys_of(mm.points, b.data)
            ft += np.asarray(mm.cell_data["medit:ref"][i]).tolist()
    compare(fk, ft, want, tag_pair, f"{name} meshio medit")

    # gmsh: physical groups of dimension D-1 with names, their elements, and
    # the boundaries of the volume entities.
    for key in ("msh41", "msh22", "msh22b", "msh41b"):
        gmsh.clear()
        gmsh.open(outs[key][0])
        ntags, ncoord, _ = gmsh.model.mesh.getNodes()
        coord = dict(zip(ntags.tolist(), map(tuple, ncoord.reshape(-1, 3).tolist())))
        groups = gmsh.model.getPhysicalGroups(dim - 1)
        check(sorted(t for _, t in groups) == sorted(tag_name), f"{name} gmsh {key} facet physical groups")
        fk, ft = [], []
        names_ok = True
        for d, t in groups:
            names_ok &= gmsh.model.getPhysicalName(d, t) == tag_name.get(t)
            for ent in gmsh.model.getEntitiesForPhysicalGroup(d, t):
                types, _, enodes = gmsh.model.mesh.getElements(d, ent)
                for ty, en in zip(types, enodes):
                    en = en.reshape(-1, dim)
                    fk += [tuple(sorted(coord[n] for n in row)) for row in en.tolist()]
                    ft += [t] * len(en)
        check(names_ok, f"{name} gmsh {key} physical names boundary_A / interface_A_B")
        compare(fk, ft, want, tag_pair, f"{name} gmsh {key}")
        if key.startswith("msh41"):
            ok = True
            for d, vol in gmsh.model.getEntities(dim):
                ptags = gmsh.model.getPhysicalGroupsForEntity(d, vol)
                label = int(gmsh.model.getPhysicalName(d, ptags[0]).split("_")[1])
                _, down = gmsh.model.getAdjacencies(d, vol)
                want_down = sorted(t for t, p in tag_pair.items() if label in p)
                ok &= sorted(abs(int(x)) for x in down) == want_down
            check(ok, f"{name} gmsh {key}: each volume entity is bounded by the facet entities of its pairs")

    # VTK and meshio: the _facets.vtu.
    fv = outs["vtu"][0][:-4] + "_facets.vtu"
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(fv)
    r.Update()
    g = r.GetOutput()
    conn = vnp.vtk_to_numpy(g.GetCells().GetConnectivityArray()).reshape(-1, dim)
    vpts = vnp.vtk_to_numpy(g.GetPoints().GetData())
    check(np.array_equal(vpts, pad3(points)), f"{name} VTK _facets.vtu has the points of the .vtu")
    tags = vnp.vtk_to_numpy(g.GetCellData().GetArray("facet_tag")).tolist()
    ma = vnp.vtk_to_numpy(g.GetCellData().GetArray("material_a")).tolist()
    mb = vnp.vtk_to_numpy(g.GetCellData().GetArray("material_b")).tolist()
    compare(keys_of(vpts, conn), tags, want, tag_pair, f"{name} VTK _facets.vtu")
    check(all(tuple(sorted((a, b))) == tag_pair[t] for a, b, t in zip(ma, mb, tags)),
          f"{name} VTK material_a/material_b = the tag's pair")
    check(all(b == 0 for a, b, t in zip(ma, mb, tags) if 0 in tag_pair[t]),
          f"{name} VTK boundary facets point into the background (material_b = 0)")
    mv = meshio.read(fv)
    check(np.asarray(mv.cell_data["facet_tag"][0]).tolist() == tags, f"{name} meshio _facets.vtu facet_tag")

    # XDMF through meshio, one grid at a time.
    grids = single_grid_files(outs["xdmf"][0])
    check(sorted(grids) == ["cell_tags", "facet_tags", "mesh"], f"{name} XDMF grids {sorted(grids)}")
    gm = meshio.read(grids["mesh"])
    check(np.array_equal(pad3(gm.points), pad3(points)) and np.array_equal(gm.cells[0].data, cells),
          f"{name} meshio XDMF grid mesh = the .vtu mesh")
    gc = meshio.read(grids["cell_tags"])
    check(np.array_equal(np.asarray(gc.cell_data["cell_tags"][0]).ravel(), labels),
          f"{name} meshio XDMF cell_tags = material labels")
    gf = meshio.read(grids["facet_tags"])
    check(gf.cells[0].type == ftype, f"{name} meshio XDMF facet_tags are {ftype}s")
    compare(keys_of(gf.points, gf.cells[0].data), np.asarray(gf.cell_data["facet_tags"][0]).ravel().tolist(),
            want, tag_pair, f"{name} meshio XDMF facet_tags")

    # dolfinx.
    if dolfinx_ok:
        check_dolfinx(outs["xdmf"][0], points, cells, labels, want, tag_pair, dim, name)


def check_dolfinx(path, points, cells, labels, want, tag_pair, dim, name):
    from mpi4py import MPI
    import dolfinx
    import dolfinx.io
    import dolfinx.cpp.mesh as cmesh

    with dolfinx.io.XDMFFile(MPI.COMM_WORLD, path, "r") as xf:
        mesh = xf.read_mesh(name="mesh")
        ct = xf.read_meshtags(mesh, name="cell_tags")
        mesh.topology.create_connectivity(dim - 1, dim)
        ft = xf.read_meshtags(mesh, name="facet_tags")
    x = mesh.geometry.x
    check(mesh.topology.index_map(dim).size_local == len(cells), f"{name} dolfinx: {len(cells)} cells")
    cell_keys = keys_of(x[:, :3], cmesh.entities_to_geometry(mesh._mesh, dim, ct.indices, False))
    want_cells = dict(zip(keys_of(points, cells), labels.tolist()))
    check(len(ct.indices) == len(cells) and all(want_cells.get(k) == v for k, v in zip(cell_keys, ct.values.tolist())),
          f"{name} dolfinx read_meshtags(cell_tags): every cell has its material label")
    fkeys = keys_of(x[:, :3], cmesh.entities_to_geometry(mesh._mesh, dim - 1, ft.indices, False))
    compare(fkeys, ft.values.tolist(), want, tag_pair, f"{name} dolfinx read_meshtags(facet_tags)")
    per_tag = {t: int(np.sum(ft.values == t)) for t in tag_pair}
    want_per = {t: sum(1 for p in want.values() if p == tag_pair[t]) for t in tag_pair}
    check(per_tag == want_per, f"{name} dolfinx: facets per tag")


def write_random_mha(path, seed, n, labels):
    """A random label image (Voronoi blobs + specks) as MetaImage."""
    rng = np.random.default_rng(seed)
    sites = rng.integers(0, n, size=(6, 3))
    lab = rng.integers(0, labels + 1, size=6)
    zz, yy, xx = np.mgrid[0:n, 0:n, 0:n]
    d = np.stack([(xx - s[0]) ** 2 + (yy - s[1]) ** 2 + (zz - s[2]) ** 2 for s in sites])
    img = lab[np.argmin(d, axis=0)].astype(np.uint8)
    for _ in range(4):
        img[tuple(rng.integers(0, n, size=3))] = rng.integers(1, labels + 1)
    header = (f"ObjectType = Image\nNDims = 3\nDimSize = {n} {n} {n}\nElementSpacing = 0.5 0.75 1.0\n"
              f"Offset = 1.5 -2 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n")
    with open(path, "wb") as f:
        f.write(header.encode() + img.tobytes(order="C"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hord", required=True)
    ap.add_argument("--testtool", required=True)
    ap.add_argument("--tmp", required=True)
    a = ap.parse_args()
    os.makedirs(a.tmp, exist_ok=True)
    try:
        import dolfinx  # noqa: F401
        dolfinx_ok = True
    except ImportError:
        dolfinx_ok = False
        print("SKIP dolfinx checks: python3-dolfinx is not installed (apt-get install python3-dolfinx)", flush=True)
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    try:
        img = os.path.join(a.tmp, "ft_sphere.nii.gz")
        run(a.hord, "phantom", "voronoi", "-o", img, "--size", "16")
        check_case("voronoi", img, 3, a.tmp, a.hord, a.testtool, dolfinx_ok)
        img = os.path.join(a.tmp, "ft_random.mha")
        write_random_mha(img, 11, 12, 3)
        check_case("random", img, 3, a.tmp, a.hord, a.testtool, dolfinx_ok)
        img = os.path.join(a.tmp, "ft_brain.nii.gz")
        run(a.hord, "phantom", "brain", "-o", img, "--size", "64")
        check_case("brain", img, 2, a.tmp, a.hord, a.testtool, dolfinx_ok)
    finally:
        gmsh.finalize()
    print(f"{len(checked)} passed, {len(failures)} failed")
    if failures:
        for f in failures:
            print("FAILED:", f)
        sys.exit(1)


if __name__ == "__main__":
    main()
