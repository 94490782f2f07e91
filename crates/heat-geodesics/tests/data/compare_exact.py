"""Exact polyhedral geodesics of a mesh of yours, and potpourri3d's heat method on it: the peer's
side of the README's accuracy table (`cargo run --release -p heat-geodesics --example accuracy`
measures this crate on the same files).

The input mesh is decimated by quadric edge collapse (fast-simplification) to about N vertices,
written as OUT.off, and the exact distances (MMP, pygeodesic) from every vertex (or from S
sampled ones) to every vertex are written to OUT_exact.txt, one source per line. The mean
relative error |d − d_exact| / d_exact over the pairs with d_exact > 0 of potpourri3d's robust
heat method is printed for its default time step and for t = 0.5 h².

    pip install numpy trimesh fast-simplification pygeodesic potpourri3d
    python compare_exact.py INPUT_MESH N OUT [S]
"""
import sys
from importlib.metadata import version

import fast_simplification
import numpy as np
import potpourri3d as pp3d
import pygeodesic.geodesic as geodesic
import trimesh

source_mesh, target, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
mesh = trimesh.load(source_mesh, process=False)
reduction = 1.0 - target / len(mesh.vertices)
# The default aggressiveness (7) can leave a non-manifold result on thin parts; 5 does not.
points, faces = fast_simplification.simplify(
    np.asarray(mesh.vertices), np.asarray(mesh.faces), target_reduction=reduction, agg=5
)
mesh = trimesh.Trimesh(points, faces, process=True)
assert mesh.is_watertight and mesh.is_winding_consistent, "the decimated mesh is not closed"
points, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
print(f"{len(points)} vertices, largest angle {np.degrees(mesh.face_angles.max()):.1f}°")

with open(out + ".off", "w") as file:
    file.write(f"OFF\n{len(points)} {len(faces)} 0\n")
    for p in points:
        file.write(" ".join(repr(float(c)) for c in p) + "\n")
    for f in faces:
        file.write(f"3 {f[0]} {f[1]} {f[2]}\n")

count = int(sys.argv[4]) if len(sys.argv) > 4 else len(points)
if count >= len(points):
    sources = np.arange(len(points))
else:
    sources = np.sort(np.random.default_rng(0).choice(len(points), size=count, replace=False))
exact_solver = geodesic.PyGeodesicAlgorithmExact(points, faces)
exact = np.array([exact_solver.geodesicDistances(np.array([s]), None)[0] for s in sources])
with open(out + "_exact.txt", "w") as file:
    file.write("# source, then the exact (MMP) distance to every vertex\n")
    for s, row in zip(sources, exact):
        file.write(f"{s} " + " ".join(repr(float(x)) for x in row) + "\n")

positive = exact > 0
for t_coef in [1.0, 0.5]:
    solver = pp3d.MeshHeatMethodDistanceSolver(points, faces, t_coef=t_coef, use_robust=True)
    d = np.array([solver.compute_distance(s) for s in sources])
    error = np.mean(np.abs(d[positive] - exact[positive]) / exact[positive])
    print(f"potpourri3d {version('potpourri3d')} robust, t_coef = {t_coef}: "
          f"mean relative error {100 * error:.3f} %")
