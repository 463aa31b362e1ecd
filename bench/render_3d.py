#!/usr/bin/python3
"""The 3D figure of the README (docs/aal-3d.png): the aal atlas meshed by hord
(decimated, and the filled octree mesh before decimation) and by CGAL Mesh_3,
each cut open and coloured by label, at the same view, with each mesh's
minimum dihedral angle (measured by `hord check --json`) in the caption.

    bench/render_3d.py [--out docs/aal-3d.png] [--work DIR] [--reuse]

One command, end to end; the steps run one at a time:

    hord mesh AAL -o WORK/decimated.vtu --angle 15 --hausdorff 1 --no-verify -q
    hord mesh AAL -o WORK/filled.vtu --angle 15 --hausdorff 1 --no-decimate --no-verify -q
    to_inr AAL WORK/aal.inr.gz
    cgal_mesh3 WORK/aal.inr.gz WORK/cgal.mesh --facet-distance 0.5 --facet-size 3 --cell-size 3
    hord check AAL WORK/NAME.(vtu|mesh) --json WORK/NAME.check.json -q        (each mesh)

(CGAL as in bench/run_benchmark.sh: sizes in voxels, aal converted to INR by
bench/to_inr.) The three are then rendered offscreen with VTK (Debian
python3-vtk9); without a display the script runs itself under xvfb-run
(Debian xvfb). The caption, with the numbers, is printed and written next to
the PNG (OUT.txt).

Options: --build DIR (default build; missing binaries are built with cmake),
--image FILE (default /usr/share/mricron/templates/aal.nii.gz), --work DIR
(default: a temporary directory, removed), --reuse (keep meshes and reports
already in --work), --angle / --hausdorff (hord's bounds), --size WxH.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=os.path.join(ROOT, "docs", "aal-3d.png"))
    p.add_argument("--build", default=os.path.join(ROOT, "build"))
    p.add_argument("--image", default="/usr/share/mricron/templates/aal.nii.gz")
    p.add_argument("--work", default=None)
    p.add_argument("--reuse", action="store_true", help="reuse meshes and reports found in --work")
    p.add_argument("--angle", default="15")
    p.add_argument("--hausdorff", default="1")
    p.add_argument("--size", default="2400x900", help="PNG size, WxH")
    return p.parse_args()


def log(*a):
    print("render_3d:", *a, file=sys.stderr, flush=True)


def run(cmd, reuse_output=None):
    """Runs cmd (unless reuse_output exists), failing loudly; returns the seconds taken."""
    if reuse_output and os.path.exists(reuse_output):
        log("reusing", reuse_output)
        return None
    shown = " ".join(os.path.relpath(c, ROOT) if os.path.isabs(str(c)) and str(c).startswith(ROOT) else str(c) for c in cmd)
    log("+", shown)
    t = time.time()
    r = subprocess.run([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        sys.exit(f"render_3d: failed ({r.returncode}): {shown}\n{r.stdout[-4000:]}")
    return time.time() - t


def binaries(build):
    b = {n: os.path.join(build, "bin", n) for n in ("hord", "to_inr", "cgal_mesh3")}
    missing = [n for n, p in b.items() if not os.access(p, os.X_OK)]
    if missing:
        log("building", ", ".join(missing), "in", build)
        subprocess.check_call(["cmake", "-S", ROOT, "-B", build, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release"],
                              stdout=subprocess.DEVNULL)
        targets = ["hord_cli" if n == "hord" else n for n in missing]
        subprocess.check_call(["cmake", "--build", build, "-j", os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", "2"),
                               "--target", *targets])
    return b


def make_meshes(a, work):
    b = binaries(a.build)
    bounds = ["--angle", a.angle, "--hausdorff", a.hausdorff]
    meshes = [
        ("decimated", os.path.join(work, "decimated.vtu"), "hord, decimated"),
        ("filled", os.path.join(work, "filled.vtu"), "hord, filled octree mesh (--no-decimate)"),
        ("cgal", os.path.join(work, "cgal.mesh"), "CGAL Mesh_3"),
    ]
    reuse = (lambda p: p) if a.reuse else (lambda p: None)
    run([b["hord"], "mesh", a.image, "-o", meshes[0][1], *bounds, "--no-verify", "-q"], reuse(meshes[0][1]))
    run([b["hord"], "mesh", a.image, "-o", meshes[1][1], *bounds, "--no-decimate", "--no-verify", "-q"],
        reuse(meshes[1][1]))
    inr = os.path.join(work, "aal.inr.gz")
    run([b["to_inr"], a.image, inr], reuse(inr))
    run([b["cgal_mesh3"], inr, meshes[2][1], "--facet-distance", "0.5", "--facet-size", "3", "--cell-size", "3"],
        reuse(meshes[2][1]))
    reports = {}
    for key, path, _ in meshes:
        cj = os.path.join(work, key + ".check.json")
        run([b["hord"], "check", a.image, path, "--json", cj, "-q"], reuse(cj))
        with open(cj) as f:
            reports[key] = json.load(f)
    return meshes, reports


# ----------------------------------------------------------------- render --

def label_colours(labels):
    """A fixed colour per label: golden-ratio hues, varied lightness (neighbours differ)."""
    import colorsys
    out = {}
    for n, l in enumerate(sorted(labels)):
        h = (n * 0.618033988749895) % 1.0
        v = (0.95, 0.8, 0.65)[n % 3]
        out[l] = colorsys.hsv_to_rgb(h, 0.55 + 0.15 * (n % 2), v)
    return out


def cut_grid(path, centre):
    """The mesh minus the cells whose centroid lies left of and above `centre`
    (the upper left quarter, facing the camera; whole cells, so the cut shows
    the elements themselves), as a VTK grid."""
    import numpy as np
    import meshio
    import vtk
    from vtk.util import numpy_support as vnp

    m = meshio.read(path)
    tets = np.concatenate([c.data for c in m.cells if c.type == "tetra"]).astype(np.int64)
    names = [n for n in ("material", "medit:ref") if n in m.cell_data]
    blocks = [i for i, c in enumerate(m.cells) if c.type == "tetra"]
    labels = np.concatenate([np.asarray(m.cell_data[names[0]][i]).reshape(-1) for i in blocks]).astype(np.int32)
    pts = np.asarray(m.points, dtype=np.float64)
    cent = pts[tets].mean(axis=1)
    removed = (cent[:, 0] > centre[0]) & (cent[:, 2] > centre[2])
    tets, labels = tets[~removed], labels[~removed]
    grid = vtk.vtkUnstructuredGrid()
    p = vtk.vtkPoints()
    p.SetData(vnp.numpy_to_vtk(pts, deep=True))
    grid.SetPoints(p)
    conn = np.hstack([np.full((len(tets), 1), 4, np.int64), tets]).reshape(-1)
    cells = vtk.vtkCellArray()
    cells.SetCells(len(tets), vnp.numpy_to_vtkIdTypeArray(conn, deep=True))
    grid.SetCells(vtk.VTK_TETRA, cells)
    arr = vnp.numpy_to_vtk(labels, deep=True)
    arr.SetName("material")
    grid.GetCellData().SetScalars(arr)
    return grid, int((~removed).sum()), set(np.unique(labels).tolist())


def bounds_of(path):
    import numpy as np
    import meshio
    pts = meshio.read(path).points
    return np.asarray(pts).min(axis=0), np.asarray(pts).max(axis=0)


def render(meshes, reports, out, size):
    import numpy as np
    import vtk

    width, height = (int(x) for x in size.lower().split("x"))
    lo, hi = bounds_of(meshes[0][1])
    centre = (lo + hi) / 2
    grids = [cut_grid(path, centre) for _, path, _ in meshes]
    colours = label_colours(set().union(*(g[2] for g in grids)))
    lut = vtk.vtkLookupTable()
    top = max(colours) + 1
    lut.SetNumberOfTableValues(top)
    lut.SetTableRange(0, top - 1)
    for l in range(top):
        r, g, b = colours.get(l, (0.5, 0.5, 0.5))
        lut.SetTableValue(l, r, g, b, 1.0)
    lut.Build()

    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(width, height)
    win.SetMultiSamples(0)
    camera = vtk.vtkCamera()
    extent = float(np.max(hi - lo))
    # From the removed quarter's side (LPS: +x left, -y anterior, +z superior), from above.
    direction = np.array([0.55, -0.75, 1.1])
    direction /= np.linalg.norm(direction)
    camera.SetFocalPoint(*centre)
    camera.SetPosition(*(centre + 2.1 * extent * direction))
    camera.SetViewUp(0, 0, 1)
    camera.SetViewAngle(30)
    n = len(meshes)
    for k, ((key, _path, title), (grid, ncells, _)) in enumerate(zip(meshes, grids)):
        ren = vtk.vtkRenderer()
        ren.SetViewport(k / n, 0, (k + 1) / n, 1)
        ren.SetBackground(1, 1, 1)
        surf = vtk.vtkDataSetSurfaceFilter()
        surf.SetInputData(grid)
        mapper = vtk.vtkPolyDataMapper()
        mapper.SetInputConnection(surf.GetOutputPort())
        mapper.SetScalarModeToUseCellData()
        mapper.SetLookupTable(lut)
        mapper.SetScalarRange(0, top - 1)
        mapper.SetColorModeToMapScalars()
        actor = vtk.vtkActor()
        actor.SetMapper(mapper)
        prop = actor.GetProperty()
        prop.SetEdgeVisibility(1)
        prop.SetEdgeColor(0.2, 0.2, 0.2)
        prop.SetLineWidth(1.0)
        prop.SetAmbient(0.35)
        prop.SetDiffuse(0.75)
        ren.AddActor(actor)
        ren.SetActiveCamera(camera)
        q = reports[key]["quality"]
        text = vtk.vtkTextActor()
        text.SetInput(f"{title}\n{reports[key]['validity']['cells']:,} tetrahedra, "
                      f"min dihedral {q['min_angle']:.2f}°")
        tp = text.GetTextProperty()
        tp.SetFontSize(max(14, height // 36))
        tp.SetColor(0, 0, 0)
        tp.SetJustificationToCentered()
        tp.SetVerticalJustificationToTop()
        tp.SetBackgroundColor(1, 1, 1)
        tp.SetBackgroundOpacity(0.85)
        text.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
        text.GetPositionCoordinate().SetValue(0.5, 0.97)
        ren.AddActor2D(text)
        win.AddRenderer(ren)
    camera.SetClippingRange(0.1 * extent, 6 * extent)
    win.Render()
    shot = vtk.vtkWindowToImageFilter()
    shot.SetInput(win)
    shot.ReadFrontBufferOff()
    shot.Update()
    tmp = out + ".tmp.png"
    w = vtk.vtkPNGWriter()
    w.SetFileName(tmp)
    w.SetInputConnection(shot.GetOutputPort())
    w.Write()
    os.replace(tmp, out)


def describe_image(a, work):
    """'aal (181×217×181, 116 labels)', from hord info --json."""
    b = binaries(a.build)
    info = os.path.join(work, "image.info.json")
    run([b["hord"], "info", a.image, "--no-topology", "--json", info])
    with open(info) as f:
        j = json.load(f)
    labels = [l for l in j["labels"] if l["label"] != 0]
    name = os.path.basename(a.image).split(".")[0]
    return f"{name} ({'×'.join(str(d) for d in j['dims'])}, {len(labels)} labels)"


def caption(meshes, reports, a, work):
    parts = []
    for key, _path, title in meshes:
        r = reports[key]
        f = r.get("fidelity", {})
        hmi = f.get("h_mesh_image", {}).get("hi_voxels")
        him = f.get("h_image_mesh", {})
        him_text = "∞" if him.get("infinite") else f"{him.get('hi_voxels', float('nan')):.2f}"
        topo = r.get("topology", {})
        t = "topology matches" if topo.get("match") else f"{len(topo.get('mismatches', []))} topology mismatches"
        parts.append(f"{title}: {r['validity']['cells']:,} tetrahedra, min dihedral {r['quality']['min_angle']:.2f}°, "
                     f"h(M,I) ≤ {hmi:.2f}, h(I,M) ≤ {him_text} voxels, {t}")
    return (f"{describe_image(a, work)} cut open, coloured by label. hord at --angle {a.angle} --hausdorff "
            f"{a.hausdorff}; CGAL Mesh_3 at facet_distance 0.5, facet_size 3, cell_size 3 (bench/run_benchmark.sh's "
            "setting). Measured by hord check --json. " + "; ".join(parts) + f". Made by bench/render_3d.py on "
            f"{time.strftime('%Y-%m-%d', time.gmtime())} (hord {revision()}).")


def revision():
    r = subprocess.run(["git", "-C", ROOT, "describe", "--always", "--dirty"], capture_output=True, text=True)
    return r.stdout.strip() or "unknown"


def main():
    a = parse_args()
    if not os.environ.get("DISPLAY") and not os.environ.get("HORD_RENDER_UNDER_XVFB"):
        xvfb = shutil.which("xvfb-run")
        if not xvfb:
            sys.exit("render_3d: no display and no xvfb-run (apt-get install xvfb)")
        env = dict(os.environ, HORD_RENDER_UNDER_XVFB="1")
        w, h = a.size.lower().split("x")
        os.execvpe(xvfb, [xvfb, "-a", "-s", f"-screen 0 {int(w) + 64}x{int(h) + 64}x24", sys.executable,
                          os.path.abspath(__file__), *sys.argv[1:]], env)
    if not os.path.exists(a.image):
        sys.exit(f"render_3d: {a.image} is missing (scripts/setup.sh --tests installs mricron-data)")
    tmp = None
    if a.work:
        work = os.path.abspath(a.work)
        os.makedirs(work, exist_ok=True)
    else:
        tmp = tempfile.mkdtemp(prefix="hord-render3d.")
        work = tmp
    try:
        meshes, reports = make_meshes(a, work)
        log("rendering", a.out)
        render(meshes, reports, os.path.abspath(a.out), a.size)
        text = caption(meshes, reports, a, work)
        with open(os.path.splitext(a.out)[0] + ".txt", "w") as f:
            f.write(text + "\n")
        print(text)
        log("wrote", a.out)
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
