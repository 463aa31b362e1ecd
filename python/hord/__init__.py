"""hord: guaranteed-quality, faithful and homeomorphic meshes of segmented images.

The same C++ core as the ``hord`` command line: the same input and options give
the same mesh as ``hord mesh``, point for point.

    import hord
    labels, spacing, origin, direction = hord.read_image("seg.nii.gz")
    m = hord.mesh(labels, spacing, origin, direction, angle=15, hausdorff=1)
    print(m.points.shape, m.cells.shape, m.report["verification"]["passed"])
    m.to_meshio().write("seg.vtu")

Arrays of labels are indexed ``labels[i, j, k]`` in the order of the image
file's axes (i along the first axis), any integer dtype, values 0..65535.
World coordinates follow ITK (as the CLI, 3D Slicer and ParaView): voxel
(i, j, k) has its centre at ``origin + direction @ (spacing * (i, j, k))``; for
NIfTI this is LPS (x and y negated from the file's RAS).

Bad input raises ValueError (bad values, sizes, options; the CLI's one-line
messages) or TypeError (wrong types). The GIL is released while meshing and
checking; Ctrl-C stops them.
"""
import json as _json
import numbers as _numbers
import os as _os
import warnings as _warnings

import numpy as _np

from . import _hord

__all__ = ["Mesh", "mesh", "check", "read_image", "write_image", "read_mesh", "phantom", "phantoms"]
__version__ = "0.1.0"

# Names the material array goes by in other tools' files (as hord's reader).
_LABEL_ARRAYS = ("material", "MaterialIds", "medit:ref", "gmsh:physical", "CellEntityIds", "Label", "label")


class Mesh:
    """A tetrahedral (3D) or triangle (2D) mesh with one material label per cell.

    points  (N, 3) or (N, 2) float64, world coordinates
    cells   (M, 4) or (M, 3) int64, indices into points, positively oriented
    labels  (M,) int32, the image's label of each cell
    report  the ``hord mesh --report`` dict (None for meshes read from files)
    frame   (spacing, origin, direction) of the image it was made from, or None;
            hord.check uses it when given no frame
    """

    def __init__(self, points, cells, labels, report=None, frame=None):
        self.points = _np.asarray(points, dtype=_np.float64)
        self.cells = _np.asarray(cells, dtype=_np.int64)
        self.labels = _np.asarray(labels, dtype=_np.int32)
        self.report = report
        self.frame = frame
        if self.points.ndim != 2 or self.points.shape[1] not in (2, 3):
            raise ValueError("mesh: points must be an N x 2 or N x 3 array")
        if self.cells.ndim != 2 or self.cells.shape[1] != self.points.shape[1] + 1:
            raise ValueError(f"mesh: cells must be an M x {self.points.shape[1] + 1} array for {self.dim}D points")
        if self.labels.shape != (self.cells.shape[0],):
            raise ValueError("mesh: labels must hold one value per cell")

    @property
    def dim(self):
        return int(self.points.shape[1])

    def __repr__(self):
        kind = "tetrahedra" if self.dim == 3 else "triangles"
        return f"<hord.Mesh {self.dim}D: {len(self.points)} points, {len(self.cells)} {kind}, {len(_np.unique(self.labels))} materials>"

    def to_meshio(self):
        """The mesh as a meshio.Mesh (cell data "material"); 2D points get z = 0."""
        try:
            import meshio
        except ImportError as e:  # pragma: no cover - depends on the machine
            raise ImportError("Mesh.to_meshio needs meshio (Debian: apt-get install python3-meshio)") from e
        points = self.points if self.dim == 3 else _np.column_stack([self.points, _np.zeros(len(self.points))])
        kind = "tetra" if self.dim == 3 else "triangle"
        return meshio.Mesh(points, [(kind, self.cells)], cell_data={"material": [self.labels]})

    @classmethod
    def from_meshio(cls, m, label_array=None):
        """A hord.Mesh from a meshio.Mesh: its tetrahedra, or its triangles when it
        has none (then 2D, which needs every z = 0, as ``hord check`` reads files).
        Labels from the cell data `label_array`, else the first of "material",
        "MaterialIds", "medit:ref", "gmsh:physical", "CellEntityIds", "Label",
        "label", else 1."""
        kinds = [b.type for b in m.cells]
        kind = "tetra" if "tetra" in kinds else "triangle" if "triangle" in kinds else None
        if kind is None:
            raise ValueError("mesh: the meshio mesh has neither tetrahedra nor triangles")
        blocks = [i for i, b in enumerate(m.cells) if b.type == kind]
        cells = _np.concatenate([m.cells[i].data for i in blocks]).astype(_np.int64)
        names = [label_array] if label_array else [n for n in _LABEL_ARRAYS if n in m.cell_data]
        if label_array and label_array not in m.cell_data:
            raise ValueError(f"mesh: no cell data named '{label_array}'")
        if names:
            labels = _np.concatenate([_np.asarray(m.cell_data[names[0]][i]).reshape(-1) for i in blocks])
        else:
            labels = _np.ones(len(cells), dtype=_np.int32)
        points = _np.asarray(m.points, dtype=_np.float64)
        if kind == "triangle" and points.shape[1] == 3:
            if _np.any(points[:, 2] != 0):
                raise ValueError("mesh: a surface mesh (triangles with z != 0), not a volume mesh")
            points = points[:, :2]
        return cls(points, cells, labels)

    def write(self, path, msh_version=41, msh_binary=False, outside_label=0):
        """Writes the mesh with hord's writers, by extension: .vtu .msh .mesh .inp
        (volume) or .stl .obj .ply (material interfaces), atomically."""
        _hord.write_mesh(self.points, self.cells, self.labels, _os.fspath(path), int(msh_version), bool(msh_binary),
                         int(outside_label))


# ------------------------------------------------------------------ helpers --

def _labels_array(labels):
    a = _np.asarray(labels)
    if a.dtype.kind == "f":
        raise TypeError(f"labels: a {a.dtype} array; labels must be integers in 0..65535 (hord does not round: "
                        "use labels.astype(numpy.uint16) when every value is a whole number)")
    if a.dtype.kind not in "biu":
        raise TypeError(f"labels: a {a.dtype} array; labels must be an integer array")
    if a.ndim not in (2, 3):
        raise ValueError(f"labels: a {a.ndim}D array; a 2D or 3D label image is required")
    if not a.dtype.isnative:
        a = a.astype(a.dtype.newbyteorder("="))
    return a


def _vector(name, value, dim, default):
    if value is None:
        return [float(default)] * dim
    v = _np.asarray(value, dtype=_np.float64).reshape(-1)
    if v.shape != (dim,):
        raise ValueError(f"{name}: {v.size} values for a {dim}D image")
    if not _np.all(_np.isfinite(v)):
        raise ValueError(f"{name}: values must be finite")
    return [float(x) for x in v]


def _frame(dim, spacing, origin, direction):
    spacing = _vector("spacing", spacing, dim, 1.0)
    if min(spacing) <= 0:
        raise ValueError("spacing: values must be > 0")
    origin = _vector("origin", origin, dim, 0.0)
    if direction is None:
        d = _np.eye(dim)
    else:
        d = _np.asarray(direction, dtype=_np.float64)
        if d.size != dim * dim:
            raise ValueError(f"direction: {d.size} values for a {dim}D image (a {dim} x {dim} matrix)")
        d = d.reshape(dim, dim)
        if not _np.all(_np.isfinite(d)):
            raise ValueError("direction: values must be finite")
        if not _np.allclose(d.T @ d, _np.eye(dim), atol=1e-5):
            raise ValueError("direction: must be orthonormal (its columns are the world directions of the index axes)")
    return spacing, origin, [float(x) for x in d.reshape(-1)]


def _label_list(labels_kept):
    """None, "3,7,12" / "1-40", an int, a range (step 1) or an iterable of ints
    -> the --labels text (parsed, with its errors, by the C++ core)."""
    if labels_kept is None:
        return None
    if isinstance(labels_kept, str):
        return labels_kept
    if isinstance(labels_kept, _numbers.Integral):
        return str(int(labels_kept))
    if isinstance(labels_kept, range) and labels_kept.step == 1 and len(labels_kept) > 0:
        return f"{labels_kept.start}-{labels_kept.stop - 1}"
    items = []
    for x in labels_kept:
        if isinstance(x, range) and x.step == 1 and len(x) > 0:
            items.append(f"{x.start}-{x.stop - 1}")
        elif isinstance(x, _numbers.Integral) and not isinstance(x, bool):
            items.append(str(int(x)))
        else:
            raise TypeError(f"labels_kept: {x!r} is not a label (an integer) or a range")
    if not items:
        raise ValueError("labels_kept: no label selected")
    return ",".join(items)


def _number(name, value, optional=False):
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, _numbers.Real):
        raise TypeError(f"{name}: expected a number, got {value!r}")
    return float(value)


def _max_edge(max_edge):
    v = _number("max_edge", max_edge, optional=True)
    if v is not None and not v > 0:
        raise ValueError(f"max_edge: must be a positive length, not {max_edge!r}")
    return v


def _progress(progress):
    if progress is not None and not callable(progress):
        raise TypeError("progress: expected a callable progress(stage, fraction) or None")
    return progress


# ---------------------------------------------------------------- meshing --

def mesh(labels, spacing=None, origin=None, direction=None, angle=15, hausdorff=1, h_im=None, h_mi=None, mm=False,
         decimate=True, max_edge=None, labels_kept=None, threads=0, progress=None, *, background=0,
         keep_background=False, verify=True, force_3d=False):
    """Meshes a label image; returns a hord.Mesh. As ``hord mesh``:

    labels        2D or 3D integer array, indexed [i, j, k] like the image file
    spacing, origin, direction
                  the image's frame (default: unit spacing, origin 0, identity)
    angle         minimum dihedral (3D) or planar (2D) angle, degrees (<= 35.26, 2D <= 45)
    hausdorff     two-sided Hausdorff bound (voxels of the smallest spacing, or
                  world units with mm=True); h_im / h_mi set each direction
    decimate      False keeps the filled octree mesh (--no-decimate)
    max_edge      no edge longer than this (--max-edge; voxels of the smallest
                  spacing, or world units with mm=True; at least one voxel)
    labels_kept   mesh only these labels (--labels): "3,7,12", "1-40", a list of
                  ints, a range; the others count as background
    threads       worker threads, 0 = all cores
    progress      optional progress(stage, fraction); an exception raised there stops meshing
    background, keep_background, verify   as --background, --keep-background, --no-verify
    force_3d      mesh a one-voxel-thick 3D array as a 3D slab (--3d); by default
                  it is meshed in 2D as its slice (with a warning), as the CLI does
    """
    a = _labels_array(labels)
    dim = a.ndim
    frame = _frame(dim, spacing, origin, direction)
    args = _hord.MeshArgs()
    args.angle = _number("angle", angle)
    h = _number("hausdorff", hausdorff)
    args.h_im = h if h_im is None else _number("h_im", h_im)
    args.h_mi = h if h_mi is None else _number("h_mi", h_mi)
    args.mm = bool(mm)
    args.decimate = bool(decimate)
    args.max_edge = _max_edge(max_edge)
    args.labels_kept = _label_list(labels_kept)
    args.background = int(background)
    args.keep_background = bool(keep_background)
    args.verify = bool(verify)
    args.force_3d = bool(force_3d)
    if not isinstance(threads, _numbers.Integral) or threads < 0:
        raise ValueError("threads: expected an integer >= 0")
    r = _hord.mesh(a, *frame, args, int(threads), _progress(progress))
    if "note" in r:
        _warnings.warn(r["note"], stacklevel=2)
    d = _np.asarray(frame[2]).reshape(dim, dim)
    return Mesh(r["points"], r["cells"], r["labels"], _json.loads(r["report"]), (tuple(frame[0]), tuple(frame[1]), d))


def check(labels, mesh, spacing=None, origin=None, direction=None, *, angle=None, hausdorff=None, h_im=None, h_mi=None,
          mm=False, resampled=False, tolerance=0.01, background=0, labels_kept=None, force_3d=False, fidelity=True,
          topology=True, max_edge=None, progress=None):
    """Measures a mesh against its label image, as ``hord check``; returns the
    report as a dict (the JSON of ``hord check --json``; "passed" says whether
    every requested bound and invariant holds).

    mesh          a hord.Mesh, a meshio.Mesh, or a file name (.vtu .msh .mesh)
    spacing, origin, direction
                  the image's frame; default: the frame the hord.Mesh was made
                  from (unit spacing, origin 0, identity for other meshes)
    angle, hausdorff, h_im, h_mi
                  required bounds (none: only measure)
    resampled     measure against the isotropic resampling the octree is built
                  on (--resampled) instead of the native voxels (the default)
    max_edge      required bound on every edge's length (--max-edge)
    labels_kept   check only these labels (--labels): the others count as
                  background in the image and in the mesh
    force_3d      do not see a one-voxel-thick 3D array as its slice (--3d); by
                  default a 2D mesh is checked against that slice
    """
    a = _labels_array(labels)
    dim = a.ndim
    m = mesh
    if isinstance(m, (str, bytes, _os.PathLike)):
        m = read_mesh(m)
    elif not isinstance(m, Mesh):
        if hasattr(m, "cells") and hasattr(m, "points") and hasattr(m, "cell_data"):
            m = Mesh.from_meshio(m)
        else:
            raise TypeError("mesh: expected a hord.Mesh, a meshio.Mesh or a file name")
    if spacing is None and origin is None and direction is None and m.frame is not None and len(m.frame[0]) == dim:
        spacing, origin, direction = m.frame
    frame = _frame(dim, spacing, origin, direction)
    args = _hord.CheckArgs()
    h = _number("hausdorff", hausdorff, optional=True)
    args.angle = _number("angle", angle, optional=True)
    args.h_im = h if h_im is None else _number("h_im", h_im)
    args.h_mi = h if h_mi is None else _number("h_mi", h_mi)
    args.max_edge = _max_edge(max_edge)
    args.mm = bool(mm)
    args.native = not bool(resampled)
    args.tolerance = _number("tolerance", tolerance)
    args.background = int(background)
    args.labels_kept = _label_list(labels_kept)
    args.fidelity = bool(fidelity)
    args.topology = bool(topology)
    args.force_3d = bool(force_3d)
    r = _hord.check(a, *frame, m.points, m.cells, m.labels, args, _progress(progress))
    if "note" in r:
        _warnings.warn(r["note"], stacklevel=2)
    return _json.loads(r["report"])


# ------------------------------------------------------------------ files --

def read_image(path, nifti_frame=None):
    """Reads a label image (NIfTI, NRRD, MetaImage, PNG, TIFF, INR) as the CLI
    does; returns (labels, spacing, origin, direction): labels a uint16 array
    indexed [i, j, k] (Fortran-ordered), spacing and origin tuples, direction a
    D x D array (columns: world directions of the index axes, ITK's LPS).

    nifti_frame   None (ITK's choice), "qform" or "sform" (--nifti-frame); when a
                  NIfTI file's two disagree and none is chosen, a warning says by how much
    """
    if nifti_frame not in (None, "qform", "sform"):
        raise ValueError("nifti_frame: expected 'qform', 'sform' or None")
    image, warning, _source = _hord.read_image(_os.fspath(path), nifti_frame or "itk")
    if warning:
        _warnings.warn(warning + "; choose with nifti_frame='qform' or 'sform'", stacklevel=2)
    return image


def write_image(path, labels, spacing=None, origin=None, direction=None):
    """Writes a label image as NIfTI (.nii, .nii.gz) or INR (.inr, .inr.gz), as
    hord phantom does (uint8 when the labels fit, else uint16), atomically."""
    a = _labels_array(labels)
    _hord.write_image(a, *_frame(a.ndim, spacing, origin, direction), _os.fspath(path))


def read_mesh(path, label_array=None):
    """Reads a .vtu, .msh or .mesh file as ``hord check`` does; returns a hord.Mesh."""
    r = _hord.read_mesh(_os.fspath(path), label_array or "")
    return Mesh(r["points"], r["cells"], r["labels"])


def phantom(name, size=0):
    """A built-in synthetic label image (``hord phantom``) as a uint16 array
    indexed [i, j, k]: `size` voxels along its longest axis (0: the default);
    unit spacing, origin 0, identity direction. See hord.phantoms()."""
    return _hord.phantom(str(name), int(size))


def phantoms():
    """The built-in phantoms: a list of dicts with name, dim, default_size, description."""
    return _hord.phantoms()
