"""Builds the exact-geodesic reference used by tests/exact_reference.rs.

A bumpy sphere (icosphere level 5 with smooth radial bumps) is decimated by quadric edge
collapse (fast-simplification) to about 1000 vertices, which leaves many obtuse triangles.
Exact polyhedral geodesic distances (MMP, pygeodesic) from a handful of sources are written
next to the mesh.

    pip install numpy trimesh fast-simplification pygeodesic
    python make_exact_reference.py      # writes bumpy_decimated.off, bumpy_exact.txt
"""
import os

import fast_simplification
import numpy as np
import pygeodesic.geodesic as geodesic
import trimesh

here = os.path.dirname(os.path.abspath(__file__))
sphere = trimesh.creation.icosphere(subdivisions=5)
p = sphere.vertices
radius = 1.0 + 0.15 * np.sin(3 * p[:, 0]) * np.cos(2 * p[:, 1]) + 0.1 * np.sin(4 * p[:, 2] + 1.0)
points = p * radius[:, None]
points, faces = fast_simplification.simplify(points, sphere.faces, target_reduction=1.0 - 1000 / len(points))
mesh = trimesh.Trimesh(points, faces, process=True)
assert mesh.is_watertight and mesh.is_winding_consistent
points, faces = mesh.vertices, mesh.faces

# Obtuse-angle share, for the record.
angles = mesh.face_angles
print(f"{len(points)} vertices, {len(faces)} faces, obtuse faces: {np.mean(angles.max(axis=1) > np.pi / 2):.1%}")

with open(os.path.join(here, "bumpy_decimated.off"), "w") as f:
    f.write(f"OFF\n{len(points)} {len(faces)} 0\n")
    for x in points:
        f.write(f"{float(x[0])!r} {float(x[1])!r} {float(x[2])!r}\n")
    for t in faces:
        f.write(f"3 {t[0]} {t[1]} {t[2]}\n")

algorithm = geodesic.PyGeodesicAlgorithmExact(points, faces)
sources = [0, len(points) // 7, len(points) // 3, len(points) // 2, (2 * len(points)) // 3, len(points) - 1]
with open(os.path.join(here, "bumpy_exact.txt"), "w") as f:
    f.write("# exact geodesic distances (pygeodesic MMP); line = source index, then one distance per vertex\n")
    for s in sources:
        distances, _ = algorithm.geodesicDistances(np.array([s]), None)
        f.write(" ".join([str(s)] + [f"{d:.12e}" for d in distances]) + "\n")
