"""Writes libigl_reference.txt: libigl's operators on one small irregular mesh.

Run once with `pip install libigl numpy scipy`; the Rust test `tests/libigl.rs` reads the output.
The mesh is a 6 x 8 torus (48 vertices, 96 faces), jittered with a fixed seed and stretched
along x so that it has obtuse triangles (and non-Delaunay edges).
"""
import math
import pathlib

import igl
import numpy as np

MAJOR, MINOR = 6, 8
rng = np.random.default_rng(20201023)
V = []
for i in range(MAJOR):
    u = 2 * math.pi * i / MAJOR
    for j in range(MINOR):
        v = 2 * math.pi * j / MINOR
        r = 1.0 + 0.4 * math.cos(v)
        V.append([r * math.cos(u), r * math.sin(u), 0.4 * math.sin(v)])
V = np.array(V) + 0.05 * rng.uniform(-1.0, 1.0, size=(MAJOR * MINOR, 3))
V[:, 0] *= 2.5
F = []
for i in range(MAJOR):
    for j in range(MINOR):
        idx = lambda a, b: (a % MAJOR) * MINOR + (b % MINOR)
        a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
        F += [[a, b, c], [a, c, d]]
F = np.array(F, dtype=np.int64)

L = igl.cotmatrix(V, F).tocoo()  # NEGATIVE semi-definite: libigl's L = -S
M_bary = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_BARYCENTRIC).diagonal()
M_voronoi = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
G = igl.grad(V, F).toarray()  # rows: x of every face, then y, then z
L_delaunay = igl.intrinsic_delaunay_cotmatrix(V, F)[0].tocoo()

def upper(coo):
    return sorted((int(r), int(c), float(x)) for r, c, x in zip(coo.row, coo.col, coo.data) if r <= c)

out = pathlib.Path(__file__).with_name("libigl_reference.txt")
with out.open("w") as f:
    f.write(f"# libigl {getattr(igl, '__version__', '2.6')} reference, written by make_libigl_reference.py\n")
    f.write(f"vertices {len(V)}\n")
    for p in V:
        f.write(" ".join(f"{x:.17g}" for x in p) + "\n")
    f.write(f"faces {len(F)}\n")
    for t in F:
        f.write(" ".join(str(x) for x in t) + "\n")
    for name, coo in [("cotmatrix", L), ("intrinsic_delaunay_cotmatrix", L_delaunay)]:
        entries = upper(coo)
        f.write(f"{name} {len(entries)}\n")  # upper triangle with diagonal: row col value
        for r, c, x in entries:
            f.write(f"{r} {c} {x:.17g}\n")
    for name, diagonal in [("massmatrix_barycentric", M_bary), ("massmatrix_voronoi", M_voronoi)]:
        f.write(f"{name} {len(diagonal)}\n")
        for x in diagonal:
            f.write(f"{x:.17g}\n")
    # Per face: the 3-D gradient of the hat function of corner 0, 1, 2 (x y z each).
    f.write(f"grad {len(F)}\n")
    nf = len(F)
    for fi, t in enumerate(F):
        row = [G[d * nf + fi, t[c]] for c in range(3) for d in range(3)]
        f.write(" ".join(f"{x:.17g}" for x in row) + "\n")
print(f"wrote {out} ({out.stat().st_size} bytes)")
