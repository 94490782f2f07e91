"""Interoperability references for limp-mesh (a one-off tool; the project never runs Python).

    python3 reference.py make            # writes the reference files next to this script
    python3 reference.py check FOLDER    # reads files limp-mesh wrote with other tools

`make` writes PLY files with plyfile (several encodings, scalar and list types, extra
properties and elements, a quad) and OBJ/OFF files with trimesh, each with a `.expected`
file listing the exact values (`v x y z` with Python's repr, `f a b c` after fan
triangulation, `c r g b` colors) that tests/interop.rs compares against.

`check` reads the files that `cargo test -p limp-mesh --test io` leaves in
`$CARGO_TARGET_TMPDIR` (pass that folder) with plyfile and trimesh, and checks that every
encoding gives bitwise the same positions and the same faces.
"""

import os
import sys

import numpy as np
import plyfile
import trimesh

HERE = os.path.dirname(os.path.abspath(__file__))

# A square pyramid with a quad base, and a loose vertex: 6 vertices, 4 triangles and 1 quad.
POSITIONS = np.array(
    [
        [0.1, 0.2, 0.3],
        [1.0 / 3.0, -2.5, 1e-7],
        [1.25, 1.5, -0.75],
        [-1.0, 1.0, 2.0 / 7.0],
        [0.0, 0.0, 1.0e3],
        [123.456, -654.321, 0.5],
    ]
)
POLYGONS = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4], [0, 3, 2, 1]]
COLORS = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [10, 20, 30], [200, 100, 50], [1, 2, 3]]


def fan(polygons):
    return [[p[0], p[i], p[i + 1]] for p in polygons for i in range(1, len(p) - 1)]


def write_expected(name, positions, polygons, colors=None):
    with open(os.path.join(HERE, name + ".expected"), "w") as out:
        for p in positions:
            out.write("v %r %r %r\n" % tuple(float(x) for x in p))
        for f in fan(polygons):
            out.write("f %d %d %d\n" % tuple(f))
        for c in colors or []:
            out.write("c %d %d %d\n" % tuple(c))


def write_ply(name, coordinate_type, count_type, index_type, list_name, text, byte_order, colors):
    fields = [("x", coordinate_type), ("y", coordinate_type), ("z", coordinate_type)]
    if colors:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    fields += [("confidence", "f4")]
    vertices = np.empty(len(POSITIONS), dtype=fields)
    for axis, key in enumerate("xyz"):
        vertices[key] = POSITIONS[:, axis]
    if colors:
        for channel, key in enumerate(["red", "green", "blue"]):
            vertices[key] = [c[channel] for c in COLORS]
    vertices["confidence"] = 0.5
    faces = np.empty(len(POLYGONS), dtype=[("flags", "u1"), (list_name, "O")])
    faces["flags"] = 7
    faces[list_name] = [np.array(p, dtype=index_type) for p in POLYGONS]
    camera = np.array([(1.0, 2.0, 3.0)], dtype=[("view_x", "f8"), ("view_y", "f8"), ("view_z", "f8")])
    data = plyfile.PlyData(
        [
            plyfile.PlyElement.describe(vertices, "vertex"),
            plyfile.PlyElement.describe(
                faces, "face", len_types={list_name: count_type}, val_types={list_name: index_type}
            ),
            plyfile.PlyElement.describe(camera, "camera"),
        ],
        text=text,
        byte_order=byte_order,
        comments=["made by reference.py with plyfile"],
    )
    data.write(os.path.join(HERE, name + ".ply"))
    # What the file holds: coordinates rounded to the stored type.
    stored = POSITIONS.astype(coordinate_type).astype(np.float64)
    write_expected(name + ".ply", stored, POLYGONS, COLORS if colors else None)


def parse_text(path, extension):
    """Positions and faces of a trimesh-written OBJ or OFF, parsed by hand (trimesh's own
    loader drops unreferenced vertices)."""
    lines = [line.split() for line in open(path) if line.strip() and not line.startswith("#")]
    if extension == "obj":
        positions = [[float(x) for x in w[1:4]] for w in lines if w[0] == "v"]
        faces = [[int(i.split("/")[0]) - 1 for i in w[1:]] for w in lines if w[0] == "f"]
    else:
        vertices, face_count = int(lines[1][0]), int(lines[1][1])
        positions = [[float(x) for x in w[:3]] for w in lines[2 : 2 + vertices]]
        faces = [[int(i) for i in w[1 : 1 + int(w[0])]] for w in lines[2 + vertices : 2 + vertices + face_count]]
    return positions, faces


def make():
    write_ply("plyfile_float_big_endian", "f4", "u1", "i4", "vertex_indices", False, ">", True)
    write_ply("plyfile_double_ascii", "f8", "u1", "u4", "vertex_index", True, "=", False)
    write_ply("plyfile_short_little_endian", "i2", "u2", "u2", "vertex_indices", False, "<", False)
    # trimesh keeps the loose vertex with process=False and writes triangles only.
    triangles = fan(POLYGONS)
    mesh = trimesh.Trimesh(vertices=POSITIONS, faces=triangles, process=False)
    for extension in ["obj", "off"]:
        path = os.path.join(HERE, "trimesh." + extension)
        mesh.export(path)
        # Expected: the numbers trimesh printed (its digits, not ours), parsed exactly.
        write_expected("trimesh." + extension, *parse_text(path, extension))


def check(folder):
    names = ["icosphere.ply", "icosphere-Ascii.ply", "icosphere-BinaryBigEndian.ply"]
    reference = None
    for name in names:
        data = plyfile.PlyData.read(os.path.join(folder, "limp-mesh-io-" + name))
        vertex = data["vertex"]
        positions = np.stack([vertex["x"], vertex["y"], vertex["z"]], axis=1)
        faces = np.stack(list(data["face"]["vertex_indices"]))
        print(name, data.elements[0].properties, positions.dtype, faces.shape)
        if reference is None:
            reference = (positions, faces)
        assert np.array_equal(positions.view(np.uint64), reference[0].view(np.uint64)), name
        assert np.array_equal(faces, reference[1]), name
    for name in ["icosphere.obj", "icosphere.off"]:
        mesh = trimesh.load(os.path.join(folder, "limp-mesh-io-" + name), process=False, force="mesh")
        assert np.array_equal(mesh.vertices.view(np.uint64), reference[0].view(np.uint64)), name
        assert np.array_equal(mesh.faces, reference[1]), name
        print(name, "identical")
    colored = plyfile.PlyData.read(os.path.join(folder, "limp-mesh-io-colored.ply"))
    print("colored.ply", [p.name for p in colored["vertex"].properties], colored["vertex"]["red"][:4])
    print("all files read by plyfile/trimesh agree bitwise")


if __name__ == "__main__":
    if sys.argv[1] == "make":
        make()
    else:
        check(sys.argv[2])
