# The README's Python example (scripts/demo.sh runs it after `hord phantom nested -o out/nested.nii.gz`).
import hord
labels, spacing, origin, direction = hord.read_image("out/nested.nii.gz")
m = hord.mesh(labels, spacing, origin, direction, angle=15, hausdorff=1, labels_kept=[1, 2])
print(m, "min angle %.2f°, check passed: %s" % (m.report["verification"]["quality"]["min_angle"], hord.check(labels, m, hausdorff=1, labels_kept="1,2")["passed"]))
m.to_meshio().write("out/nested-py.vtu")
