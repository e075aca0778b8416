"""Import a generated 1,000,000-triangle OBJ with terra, pywavefront and trimesh; print medians.

Usage: python bench/bench_obj.py [--triangles N] [--repeat R] [--smoke]
The mesh is a height-field grid written with `v`, `vt`, `vn` and `f v/vt/vn` lines.
A peer that is not installed (the bench extra) is skipped with a line saying so.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from common import parse_args, peer


def write_grid(path: Path, triangles: int) -> None:
    """Write a grid OBJ with about `triangles` triangles (positions, uvs, normals)."""
    n = int(np.sqrt(triangles / 2)) + 1
    x, z = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    y = 0.1 * np.sin(6 * x) * np.cos(5 * z)
    pos = np.stack([x, y, z], -1).reshape(-1, 3)
    uv = np.stack([x, z], -1).reshape(-1, 2)
    nrm = np.tile([0.0, 1.0, 0.0], (pos.shape[0], 1))
    i = np.arange(n * n).reshape(n, n)
    a, b, c, d = i[:-1, :-1], i[:-1, 1:], i[1:, :-1], i[1:, 1:]
    tris = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3),
                           np.stack([b, c, d], -1).reshape(-1, 3)]) + 1
    with open(path, "w") as f:
        f.write("# bench grid\nmtllib grid.mtl\no grid\nusemtl ground\n")
        np.savetxt(f, pos, fmt="v %.6f %.6f %.6f")
        np.savetxt(f, uv, fmt="vt %.6f %.6f")
        np.savetxt(f, nrm, fmt="vn %.4f %.4f %.4f")
        corners = np.repeat(tris, 3, axis=1).reshape(-1, 9)
        np.savetxt(f, corners, fmt="f %d/%d/%d %d/%d/%d %d/%d/%d")
    (path.parent / "grid.mtl").write_text("newmtl ground\nKd 0.5 0.6 0.3\n")


def _terra(path: Path) -> int:
    from engine.assets.obj import load_obj

    return load_obj(path).triangle_count


def _pywavefront(path: Path) -> int:
    import pywavefront

    scene = pywavefront.Wavefront(str(path), collect_faces=True, create_materials=True)
    return sum(len(m.faces) for m in scene.mesh_list)


def _trimesh(path: Path) -> int:
    import trimesh

    mesh = trimesh.load(str(path), force="mesh", process=False)
    return len(mesh.faces)


def main() -> None:
    """Run the benchmark and print one line per importer."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = parse_args(ap, smoke={"triangles": 2000, "repeat": 1})
    logging.getLogger("pywavefront").setLevel(logging.ERROR)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "grid.obj"
        write_grid(path, args.triangles)
        size = path.stat().st_size / 1e6
        print(f"file: {size:.1f} MB, target {args.triangles} triangles")
        for name, fn in (("terra", _terra), ("trimesh", _trimesh), ("pywavefront", _pywavefront)):
            if name != "terra" and peer(name) is None:
                continue
            times, tris = [], 0
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                tris = fn(path)
                times.append(time.perf_counter() - t0)
            med = statistics.median(times)
            print(f"{name:<12} median {med:7.3f} s over {args.repeat}  ({tris} triangles, "
                  f"{tris / med / 1e6:.2f} M tri/s)")


if __name__ == "__main__":
    main()
