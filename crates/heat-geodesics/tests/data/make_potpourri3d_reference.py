"""Builds the potpourri3d reference used by tests/potpourri3d.rs: geometry-central's robust heat
method, through potpourri3d, on the decimated bumpy sphere of make_exact_reference.py.

Each line is `t_coef source d_0 d_1 …`: the distances from one source at one time coefficient,
printed to full double precision.

    pip install numpy potpourri3d
    python make_potpourri3d_reference.py      # writes bumpy_potpourri3d.txt
"""
import os
from importlib.metadata import version

import numpy as np
import potpourri3d as pp3d

here = os.path.dirname(os.path.abspath(__file__))
with open(os.path.join(here, "bumpy_decimated.off")) as f:
    lines = f.read().split("\n")
num_vertices, num_faces, _ = map(int, lines[1].split())
points = np.array([[float(x) for x in line.split()] for line in lines[2 : 2 + num_vertices]])
faces = np.array(
    [[int(x) for x in line.split()[1:]] for line in lines[2 + num_vertices : 2 + num_vertices + num_faces]]
)

rows = [(1.0, 0), (1.0, num_vertices // 2), (0.5, num_vertices // 3)]
with open(os.path.join(here, "bumpy_potpourri3d.txt"), "w") as f:
    f.write(
        f"# potpourri3d {version('potpourri3d')} MeshHeatMethodDistanceSolver(use_robust=True); "
        "line = t_coef, source, then one distance per vertex\n"
    )
    for t_coef, source in rows:
        solver = pp3d.MeshHeatMethodDistanceSolver(points, faces, t_coef=t_coef, use_robust=True)
        distances = solver.compute_distance(source)
        f.write(" ".join([repr(t_coef), str(source)] + [repr(float(d)) for d in distances]) + "\n")
