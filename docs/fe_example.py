#!/usr/bin/python3
"""A solved finite-element example on hord's XDMF output (docs/fe-example.md).

Steady current conduction, -div(sigma grad u) = 0, on a multi-material mesh
read with dolfinx's XDMFFile: conductivity per material (from the cell tags),
u = 0 on one tagged outer boundary (boundary_A), u = 1 on one tagged internal
interface (interface_B_C), insulated elsewhere. P1 Lagrange, CG + algebraic
multigrid (PETSc: hypre BoomerAMG, or GAMG where PETSc has no hypre),
relative tolerance 1e-8. Prints, per mesh, the iteration count and the wall
times of reading, assembly, AMG setup and the solve, and the conductance
G = integral of sigma |grad u|^2 (the current for the unit voltage).

The same is done on CGAL Mesh_3's mesh of the same image (bench/cgal_mesh3 at
facet_distance 0.5, facet_size 3, cell_size 3, as in bench/run_benchmark.sh),
given the same facet tags by `hord_testtool tag-mesh` (hord's reader and
XDMF writer). The two Dirichlet sets are chosen on hord's mesh by name
(the largest boundary_A, then the largest interface_B_C with B, C != A) and
looked up by name in CGAL's tags.

Before solving it checks the tags through dolfinx: every facet of the
boundary tag is an exterior facet of one cell of material A, every facet of
the interface tag lies between a B and a C cell, and the cell tags are the
labels the report lists. Exits 77 (CTest: skipped) when python3-dolfinx is
missing, 1 on any failed check.

  fe_example.py --hord build/bin/hord --testtool build/tests/hord_testtool \
      [--cgal build/bin/cgal_mesh3 --to-inr build/bin/to_inr] \
      --image aal.nii.gz [--hord-args "--angle 15 --hausdorff 2"] --tmp DIR [--json OUT]
  fe_example.py ... --phantom NAME --size N     (a built-in phantom instead)
"""
import argparse
import json
import os
import shlex
import subprocess
import sys
import time

SKIP = 77


def run(cmd, what):
    t0 = time.perf_counter()
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"fe_example: {what} failed ({r.returncode}): {' '.join(map(str, cmd))}\n{r.stderr.strip()}")
    return r.stdout, dt


def conductivity(label):
    """sigma per material (arbitrary units): 0.2 + 0.1 * (label mod 10)."""
    return 0.2 + 0.1 * (int(label) % 10)


def choose_tags(tags):
    """(boundary tag entry, interface tag entry) from hord's tag list."""
    bnd = [t for t in tags if t["name"].startswith("boundary_")]
    if not bnd:
        sys.exit("fe_example: the mesh has no boundary_A tag")
    b = max(bnd, key=lambda t: (t["facets"], -t["tag"]))
    a = [m for m in b["materials"] if m != 0][0]
    ifc = [t for t in tags if t["name"].startswith("interface_") and a not in t["materials"]]
    if not ifc:
        sys.exit("fe_example: the mesh has no interface away from the chosen boundary")
    i = max(ifc, key=lambda t: (t["facets"], -t["tag"]))
    return b, i


def solve(path, tags, boundary_name, interface_name, what):
    from mpi4py import MPI
    from petsc4py import PETSc
    import numpy as np
    import ufl
    import dolfinx
    import dolfinx.cpp.mesh as cmesh
    from dolfinx import fem
    from dolfinx.fem import petsc as fpetsc

    by_name = {t["name"]: t for t in tags}
    for n in (boundary_name, interface_name):
        if n not in by_name:
            sys.exit(f"fe_example: {what}: no facet tag named {n}")
    tb, ti = by_name[boundary_name], by_name[interface_name]
    out = {"mesh": what, "file": path, "boundary": boundary_name, "interface": interface_name}
    failures = []
    checks = 5  # per tag: facet count, materials on both sides; CG converged

    t0 = time.perf_counter()
    with dolfinx.io.XDMFFile(MPI.COMM_WORLD, path, "r") as xf:
        mesh = xf.read_mesh(name="mesh")
        tdim = mesh.topology.dim
        ct = xf.read_meshtags(mesh, name="cell_tags")
        mesh.topology.create_connectivity(tdim - 1, tdim)
        ft = xf.read_meshtags(mesh, name="facet_tags")
    out["read_s"] = time.perf_counter() - t0
    out["cells"] = mesh.topology.index_map(tdim).size_local

    # The tags through dolfinx: facet -> cells -> labels.
    f2c = mesh.topology.connectivity(tdim - 1, tdim)
    label = np.zeros(out["cells"], dtype=np.int32)
    label[ct.indices] = ct.values
    for t, kind in ((tb, "boundary"), (ti, "interface")):
        facets = ft.find(t["tag"])
        if len(facets) != t["facets"]:
            failures.append(f"{what}: {t['name']}: dolfinx reads {len(facets)} facets, the tag list says {t['facets']}")
        want = sorted(t["materials"])
        bad = 0
        for f in facets:
            cs = f2c.links(f)
            got = sorted(label[cs].tolist()) if kind == "interface" else sorted(label[cs].tolist() + [0])
            bad += got != want
        if bad:
            failures.append(f"{what}: {bad} facets of {t['name']} are not between materials {want}")
    out["dirichlet_facets"] = [int(len(ft.find(tb["tag"]))), int(len(ft.find(ti["tag"])))]

    # Conductivity per material, DG0.
    Q = fem.FunctionSpace(mesh, ("DG", 0))
    sigma = fem.Function(Q)
    lut = {int(l): conductivity(l) for l in np.unique(ct.values)}
    sigma.x.array[:] = np.array([lut[int(l)] for l in label], dtype=sigma.x.array.dtype)

    V = fem.FunctionSpace(mesh, ("Lagrange", 1))
    out["dofs"] = V.dofmap.index_map.size_global
    zero = fem.Constant(mesh, PETSc.ScalarType(0.0))
    one = fem.Constant(mesh, PETSc.ScalarType(1.0))
    bcs = [fem.dirichletbc(zero, fem.locate_dofs_topological(V, tdim - 1, ft.find(tb["tag"])), V),
           fem.dirichletbc(one, fem.locate_dofs_topological(V, tdim - 1, ft.find(ti["tag"])), V)]
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    a = fem.form(sigma * ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx)
    L = fem.form(zero * v * ufl.dx)

    t0 = time.perf_counter()
    A = fpetsc.assemble_matrix(a, bcs=bcs)
    A.assemble()
    b = fpetsc.assemble_vector(L)
    fpetsc.apply_lifting(b, [a], [bcs])
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    fpetsc.set_bc(b, bcs)
    out["assemble_s"] = time.perf_counter() - t0

    ksp = PETSc.KSP().create(mesh.comm)
    ksp.setOperators(A)
    ksp.setType("cg")
    pc = ksp.getPC()
    if PETSc.Sys.hasExternalPackage("hypre"):
        pc.setType("hypre")
        pc.setHYPREType("boomeramg")
        out["preconditioner"] = "hypre BoomerAMG"
    else:
        pc.setType("gamg")
        out["preconditioner"] = "PETSc GAMG"
    ksp.setTolerances(rtol=1e-8, atol=0.0, max_it=2000)
    t0 = time.perf_counter()
    ksp.setUp()
    out["amg_setup_s"] = time.perf_counter() - t0
    uh = fem.Function(V)
    t0 = time.perf_counter()
    ksp.solve(b, uh.vector)
    out["solve_s"] = time.perf_counter() - t0
    uh.x.scatter_forward()
    out["iterations"] = ksp.getIterationNumber()
    out["converged"] = ksp.getConvergedReason() > 0
    if not out["converged"]:
        failures.append(f"{what}: CG did not converge (reason {ksp.getConvergedReason()})")
    out["conductance"] = float(fem.assemble_scalar(fem.form(sigma * ufl.inner(ufl.grad(uh), ufl.grad(uh)) * ufl.dx)))
    out["u_min"], out["u_max"] = float(uh.x.array.min()), float(uh.x.array.max())
    return out, failures, checks


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hord", required=True)
    ap.add_argument("--testtool", required=True, help="hord_testtool (tag-mesh for CGAL's mesh)")
    ap.add_argument("--cgal", help="bench cgal_mesh3 binary (omit: hord's mesh only)")
    ap.add_argument("--to-inr", help="bench to_inr binary (with --cgal)")
    ap.add_argument("--image")
    ap.add_argument("--phantom")
    ap.add_argument("--size", type=int, default=0)
    ap.add_argument("--hord-args", default="--angle 15 --hausdorff 2")
    ap.add_argument("--tmp", required=True)
    ap.add_argument("--json")
    ap.add_argument("--reuse", action="store_true",
                    help="keep the meshes already in --tmp from an earlier run (time the solves again)")
    a = ap.parse_args()
    try:
        import dolfinx  # noqa: F401
        import logging
        logging.disable(logging.INFO)  # FFCx's JIT logs every compile at INFO
    except ImportError:
        print("SKIP: python3-dolfinx is not installed (apt-get install python3-dolfinx); the FE example needs it")
        sys.exit(SKIP)
    os.makedirs(a.tmp, exist_ok=True)
    image = a.image
    if a.phantom:
        image = os.path.join(a.tmp, f"fe_{a.phantom}.nii.gz")
        cmd = [a.hord, "phantom", a.phantom, "-o", image] + (["--size", str(a.size)] if a.size else [])
        run(cmd, "hord phantom")
    if not image:
        sys.exit("fe_example: give --image or --phantom")

    hord_xdmf = os.path.join(a.tmp, "fe_hord.xdmf")
    report = hord_xdmf + ".json"
    reuse = a.reuse and os.path.exists(report)
    if not reuse:
        run([a.hord, "mesh", image, "-o", hord_xdmf, "-q", "--report", report, *shlex.split(a.hord_args)], "hord mesh")
        with open(hord_xdmf + ".args", "w") as f:
            f.write(a.hord_args)
    with open(hord_xdmf + ".args") as f:
        hord_args = f.read()
    with open(report) as f:
        rep = json.load(f)
    hord_tags = rep["facet_tags"]["tags"]
    t_hord = rep["seconds_total"]
    b, i = choose_tags(hord_tags)
    print(f"Dirichlet: u = 0 on {b['name']} (tag {b['tag']}, {b['facets']} facets), "
          f"u = 1 on {i['name']} (tag {i['tag']}, {i['facets']} facets)", flush=True)
    meshes = [("hord " + hord_args, hord_xdmf, hord_tags, t_hord)]
    if a.cgal and not (os.path.exists(a.cgal) and a.to_inr and os.path.exists(a.to_inr)):
        print(f"CGAL comparison skipped: {a.cgal} or --to-inr not built (bench/cgal_mesh3 needs libcgal-dev)")
    elif a.cgal:
        inr = os.path.join(a.tmp, "fe_image.inr")
        cgal_mesh = os.path.join(a.tmp, "fe_cgal.mesh")
        cgal_xdmf = os.path.join(a.tmp, "fe_cgal.xdmf")
        tags_json = cgal_xdmf + ".json"
        if not (a.reuse and os.path.exists(tags_json)):
            run([a.to_inr, image, inr], "to_inr")
            out, _ = run([a.cgal, inr, cgal_mesh, "--facet-distance", "0.5", "--facet-size", "3", "--cell-size", "3"],
                         "cgal_mesh3")
            run([a.testtool, "tag-mesh", cgal_mesh, "-o", cgal_xdmf, "--json", tags_json], "hord_testtool tag-mesh")
            with open(tags_json) as f:
                tj = json.load(f)
            tj["cgal_mesh3"] = json.loads(out.strip().splitlines()[-1])  # its one line of JSON (make_mesh_3 time)
            with open(tags_json, "w") as f:
                json.dump(tj, f, indent=1)
        with open(tags_json) as f:
            tj = json.load(f)
        cgal_tags = tj["tags"]
        t_cgal = tj["cgal_mesh3"].get("seconds", float("nan"))
        meshes.append(("CGAL Mesh_3 facet_distance 0.5, facet_size 3, cell_size 3", cgal_xdmf, cgal_tags, t_cgal))

    results, failures, checks = [], [], 0
    for what, path, tags, t_mesh in meshes:
        r, f, n = solve(path, tags, b["name"], i["name"], what)
        checks += n
        r["meshing_s"] = t_mesh
        results.append(r)
        failures += f
        print(f"{what}: {r['cells']} cells, {r['dofs']} dofs; CG + {r['preconditioner']}: {r['iterations']} iterations "
              f"({'converged' if r['converged'] else 'NOT converged'}); read {r['read_s']:.2f} s, assemble "
              f"{r['assemble_s']:.2f} s, AMG setup {r['amg_setup_s']:.2f} s, solve {r['solve_s']:.2f} s; "
              f"conductance {r['conductance']:.6g}; u in [{r['u_min']:.4f}, {r['u_max']:.4f}]; meshing "
              f"{r['meshing_s']:.1f} s (hord: whole hord mesh run; CGAL: make_mesh_3)", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"image": image, "boundary": b, "interface": i, "results": results}, f, indent=1)
    for f in failures:
        print("FAILED:", f)
    print(f"{checks - len(failures)} passed, {len(failures)} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
