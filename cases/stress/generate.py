#!/usr/bin/env python3
"""Writes the generated stress inputs (deterministic; run from any directory):
- random-200-fractures.toml: 200 random segments (fixed-seed LCG) in the unit square, flow only;
- slivers.msh: a Gmsh MSH 4.1 mesh of the unit square with a row of flat, obtuse sliver triangles
  (a band 1e-3 m thick whose nodes are shifted by a third of a cell: angles down to ~0.1 degrees,
  up to ~179.7 degrees).
"""
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def lcg(seed):
    while True:
        seed = (seed * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        yield (seed >> 11) / float(1 << 53)


def random_network():
    rnd = lcg(2024)
    lines = [
        'title = "Stress: 200 random intersecting fractures"',
        'description = """Flow only, incompressible, pressure drop left to right; 200 segments of length',
        '0.04 .. 0.24 m at random positions and angles (fixed seed, cases/stress/generate.py), many',
        'intersections at small angles."""',
        "",
        "[physics]\nmechanics = false\nflow = true\n",
        "[domain]\nvertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]\n",
        "[domain.parts]\nbottom = [0]\nright = [1]\ntop = [2]\nleft = [3]\n",
        "[mesh]\nsize = 0.1\nmin_angle = 20.0\n",
        "[material]\nporosity = 0.2\npermeability = 1.0e-14\n",
        "[fluid]\nviscosity = 1.0e-3\ncompressibility = 0.0\n",
    ]
    for i in range(200):
        cx, cy = 0.15 + 0.7 * next(rnd), 0.15 + 0.7 * next(rnd)
        ang, half = math.pi * next(rnd), 0.02 + 0.1 * next(rnd)
        dx, dy = half * math.cos(ang), half * math.sin(ang)
        lines.append(
            f'[[fracture]]\nname = "f{i}"\npoints = [[{cx - dx:.6f}, {cy - dy:.6f}], [{cx + dx:.6f}, {cy + dy:.6f}]]\naperture = 1.0e-4\npermeability = 1.0e-9\n'
        )
    lines.append('[[boundary]]\npart = "left"\npressure = 1.0e6\n')
    lines.append('[[boundary]]\npart = "right"\npressure = 0.0\n')
    lines.append("[time]\nend = 1.0\nsteps = 1\n")
    with open(os.path.join(HERE, "random-200-fractures.toml"), "w") as f:
        f.write("\n".join(lines))


def slivers():
    n = 10
    ys = [j / n for j in range(n + 1)]
    # A thin band: row 5 moved to 1e-3 above row 4.
    ys.insert(5, ys[4] + 1e-3)
    rows = []
    for j, y in enumerate(ys):
        shift = 1.0 / (3 * n) if j == 5 else 0.0
        xs = [0.0] + [min(max(i / n + shift, 0.0), 1.0) for i in range(1, n)] + [1.0]
        rows.append([(x, y) for x in xs])
    nodes, index = [], {}
    for j, row in enumerate(rows):
        for i, p in enumerate(row):
            nodes.append(p)
            index[(i, j)] = len(nodes)
    tris = []
    for j in range(len(rows) - 1):
        for i in range(n):
            a, b = index[(i, j)], index[(i + 1, j)]
            c, d = index[(i + 1, j + 1)], index[(i, j + 1)]
            tris.append((a, b, c))
            tris.append((a, c, d))
    nx, ny = n, len(rows) - 1
    curves = {
        1: [(index[(i, 0)], index[(i + 1, 0)]) for i in range(nx)],  # bottom
        2: [(index[(nx, j)], index[(nx, j + 1)]) for j in range(ny)],  # right
        3: [(index[(i + 1, ny)], index[(i, ny)]) for i in range(nx)],  # top
        4: [(index[(0, j + 1)], index[(0, j)]) for j in range(ny)],  # left
    }
    out = ["$MeshFormat", "4.1 0 8", "$EndMeshFormat", "$PhysicalNames", "5"]
    out += ['1 1 "bottom"', '1 2 "right"', '1 3 "top"', '1 4 "left"', '2 5 "domain"']
    out += ["$EndPhysicalNames", "$Entities", "0 4 1 0"]
    out += [
        "1 0 0 0 1 0 0 1 1 0",
        "2 1 0 0 1 1 0 1 2 0",
        "3 0 1 0 1 1 0 1 3 0",
        "4 0 0 0 0 1 0 1 4 0",
        "1 0 0 0 1 1 0 1 5 4 1 2 3 4",
        "$EndEntities",
    ]
    out += ["$Nodes", f"1 {len(nodes)} 1 {len(nodes)}", f"2 1 0 {len(nodes)}"]
    out += [str(k + 1) for k in range(len(nodes))]
    out += [f"{x!r} {y!r} 0" for (x, y) in nodes]
    out += ["$EndNodes"]
    nel = sum(len(c) for c in curves.values()) + len(tris)
    out += ["$Elements", f"5 {nel} 1 {nel}"]
    tag = 1
    for c, edges in curves.items():
        out.append(f"1 {c} 1 {len(edges)}")
        for a, b in edges:
            out.append(f"{tag} {a} {b}")
            tag += 1
    out.append(f"2 1 2 {len(tris)}")
    for a, b, c in tris:
        out.append(f"{tag} {a} {b} {c}")
        tag += 1
    out += ["$EndElements", ""]
    with open(os.path.join(HERE, "slivers.msh"), "w") as f:
        f.write("\n".join(out))


if __name__ == "__main__":
    random_network()
    slivers()
