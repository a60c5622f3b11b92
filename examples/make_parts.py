"""Generate the example part meshes of scanpost (binary STL, millimetres, z up).

Run from the repository root::

    python examples/make_parts.py            # writes examples/parts/*.stl
    python examples/make_parts.py OUT_DIR    # writes OUT_DIR/*.stl

The output is deterministic (no randomness): rerunning gives byte-identical files. Every
part is a regular triangulated grid with alternating diagonals; the scanned side's face
normals point +z (outwards).

Parts
-----
``test_surface.stl``
    Open freeform sheet, 300 × 200 mm, a gently curved base with three mild Gaussian
    bumps and a dip (height variation about 20 mm), like the test part of the
    ISOvScan paper (Phan et al. 2018, §4, Fig. 12).
``ski_mask.stl``
    Open doubly curved dome, 200 × 120 mm footprint and 110 mm high, like the ski-mask
    mould of the paper (§3.5, Fig. 9): the sum of two circular-arc profiles (x: radius
    108 mm, ±67.8°; y: radius 63.5 mm, ±70.9°), so that the flanks fall steeply (slopes of
    68° to 71° at the sides, 75° at the corners). The radii were tuned so that the
    area-weighted mean angle between the face normals and the mean normal is about 48°,
    the value the paper quotes.
``low_curvature.stl``, ``high_curvature.stl``
    Open wavy sheets, 200 × 200 mm, z = A sin(2πx/λ) sin(2πy/λ) (paper §4.4, Fig. 18/19):
    low curvature with λ = 200 mm and A = 10.75 mm, high curvature with λ = 100 mm and
    A = 8.55 mm. The amplitudes were tuned by bisection so that the LSCM error e_LSCM measured with
    ``postproc.geometry.flatten.flatten(select_surface(load_mesh(path)))`` is close to the paper's
    values: target 1.04 % (low) and 3.14 % (high).
``corrugated_sheet.stl``
    Open corrugated sheet, 240 × 200 mm, z = A sin(2πx/40) with 40 mm waves and 62° flanks
    (A = 40·tan 62°/2π ≈ 11.97 mm): shorter than the 77 mm laser line, the case where the
    paper's orientation (the beam along the normal at the driven point) misses the flanks
    (§4.4). README: "The whole laser line".
``closed_part.stl``
    Closed watertight solid, 200 × 150 × 50 mm: a block with a flat bottom at z = 0 and a
    curved freeform top (about 41 mm to 50 mm high), consistent outward normals. Being closed,
    its top must be selected with ``--view 0,0,1``.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable

import numpy as np
import trimesh

Height = Callable[[np.ndarray, np.ndarray], np.ndarray]

PARTS_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "parts")

#: Wave amplitudes (mm), tuned so that postproc.geometry.flatten gives e_LSCM ≈ 1.04 % and ≈ 3.14 %.
LOW_AMPLITUDE = 10.75
HIGH_AMPLITUDE = 8.55


def grid_faces(nx: int, ny: int, reverse: bool = False) -> np.ndarray:
    """Triangles of an nx × ny vertex grid (vertex id = iy * nx + ix), alternating
    diagonals, counter-clockwise seen from +z (clockwise if ``reverse``)."""
    ix, iy = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1))
    ix, iy = ix.ravel(), iy.ravel()
    a = iy * nx + ix
    b, c, d = a + 1, a + nx + 1, a + nx
    even = (ix + iy) % 2 == 0
    t1 = np.where(even[:, None], np.stack([a, b, c], 1), np.stack([a, b, d], 1))
    t2 = np.where(even[:, None], np.stack([a, c, d], 1), np.stack([b, c, d], 1))
    faces = np.concatenate([t1, t2]).astype(np.int64)
    return faces[:, ::-1].copy() if reverse else faces


def height_field(size_x: float, size_y: float, nx: int, ny: int,
                 height: Height) -> tuple[np.ndarray, np.ndarray]:
    """Open sheet z = height(x, y) over [-size_x/2, size_x/2] × [-size_y/2, size_y/2]."""
    x, y = np.meshgrid(np.linspace(-size_x / 2, size_x / 2, nx),
                       np.linspace(-size_y / 2, size_y / 2, ny))
    vertices = np.stack([x.ravel(), y.ravel(), height(x, y).ravel()], axis=1)
    return vertices, grid_faces(nx, ny)


def bump(x: np.ndarray, y: np.ndarray, x0: float, y0: float, sigma: float) -> np.ndarray:
    """Unit Gaussian bump centred on (x0, y0)."""
    return np.exp(-((x - x0) ** 2 + (y - y0) ** 2) / (2.0 * sigma**2))


def test_surface() -> tuple[np.ndarray, np.ndarray]:
    """Gently curved freeform sheet, 300 × 200 mm (paper Fig. 12)."""
    def height(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        base = 12.0 * np.cos(math.pi * x / 400.0) * np.cos(math.pi * y / 300.0) + 0.02 * x
        return (base + 10.0 * bump(x, y, -70.0, 30.0, 35.0) + 7.0 * bump(x, y, 80.0, -40.0, 30.0)
                + 5.0 * bump(x, y, 30.0, 60.0, 25.0) - 6.0 * bump(x, y, -20.0, -55.0, 30.0))
    return height_field(300.0, 200.0, 121, 81, height)


def ski_mask(rx: float = 108.0, ry: float = 63.5) -> tuple[np.ndarray, np.ndarray]:
    """Doubly curved dome with steep flanks, 200 × 120 mm footprint (paper Fig. 9).

    The grid is regular in the arc angles of the two profiles, so the triangles keep a
    similar size on the flanks and on the top.
    """
    ax, ay = math.asin(100.0 / rx), math.asin(60.0 / ry)   # half-angles of the profiles
    nx, ny = 121, 97
    bx, by = np.meshgrid(np.linspace(-ax, ax, nx), np.linspace(-ay, ay, ny))
    x, y = rx * np.sin(bx), ry * np.sin(by)
    z = rx * (np.cos(bx) - math.cos(ax)) + ry * (np.cos(by) - math.cos(ay))
    vertices = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    return vertices, grid_faces(nx, ny)


def wavy_sheet(amplitude: float, wavelength: float) -> tuple[np.ndarray, np.ndarray]:
    """200 × 200 mm sheet z = amplitude · sin(2πx/λ) · sin(2πy/λ)."""
    k = 2.0 * math.pi / wavelength
    return height_field(200.0, 200.0, 101, 101,
                        lambda x, y: amplitude * np.sin(k * x) * np.sin(k * y))


def low_curvature() -> tuple[np.ndarray, np.ndarray]:
    """Wavy sheet with low curvature variation (paper Fig. 18), e_LSCM ≈ 1.04 %."""
    return wavy_sheet(amplitude=LOW_AMPLITUDE, wavelength=200.0)


def high_curvature() -> tuple[np.ndarray, np.ndarray]:
    """Wavy sheet with high curvature variation (paper Fig. 19), e_LSCM ≈ 3.14 %."""
    return wavy_sheet(amplitude=HIGH_AMPLITUDE, wavelength=100.0)


def corrugated_sheet() -> tuple[np.ndarray, np.ndarray]:
    """Corrugated sheet, 240 × 200 mm, 40 mm waves with 62° flanks."""
    amplitude = math.tan(math.radians(62.0)) * 40.0 / (2.0 * math.pi)
    return height_field(240.0, 200.0, 241, 101, lambda x, y: amplitude * np.sin(2.0 * math.pi * x / 40.0))


def half_tube(radius: float = 40.0, length: float = 200.0) -> tuple[np.ndarray, np.ndarray]:
    """The outside of a half tube, R 40 mm, 200 mm long along y, convex side up."""
    a, y = np.meshgrid(np.linspace(-0.5 * math.pi, 0.5 * math.pi, 81), np.linspace(-0.5 * length, 0.5 * length, 101))
    vertices = np.stack([(radius * np.sin(a)).ravel(), y.ravel(), (radius * np.cos(a)).ravel()], 1)
    return vertices, grid_faces(81, 101)


def closed_part() -> tuple[np.ndarray, np.ndarray]:
    """Watertight block 200 × 150 × 50 mm: flat bottom, freeform top, outward normals."""
    nx, ny, nz = 81, 61, 10
    sx, sy = 200.0, 150.0

    def height(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return (45.0 + 3.0 * np.cos(math.pi * x / sx) * np.cos(math.pi * y / sy)
                + 2.0 * bump(x, y, -40.0, 20.0, 30.0) - 2.0 * bump(x, y, 50.0, -30.0, 25.0))

    top, top_faces = height_field(sx, sy, nx, ny, height)
    bottom = top * np.array([1.0, 1.0, 0.0])
    n = nx * ny
    # boundary loop of grid ids, counter-clockwise seen from +z
    loop = np.concatenate([np.arange(nx - 1),                      # y = -sy/2, x rising
                           (np.arange(ny - 1) * nx) + nx - 1,      # x = +sx/2, y rising
                           n - 1 - np.arange(nx - 1),              # y = +sy/2, x falling
                           (ny - 1 - np.arange(ny - 1)) * nx])     # x = -sx/2, y falling
    m = len(loop)
    t = np.arange(1, nz)[:, None, None] / nz
    rings_xyz = (1.0 - t) * bottom[loop][None] + t * top[loop][None]   # (nz - 1, m, 3)
    vertices = np.concatenate([top, bottom, rings_xyz.reshape(-1, 3)])
    # ring k (0 = bottom, nz = top) vertex ids
    rings = [loop + n] + [2 * n + k * m + np.arange(m) for k in range(nz - 1)] + [loop]
    walls = []
    for lo, hi in zip(rings[:-1], rings[1:]):
        p_lo, q_lo, p_hi, q_hi = lo, np.roll(lo, -1), hi, np.roll(hi, -1)
        walls += [np.stack([p_lo, q_lo, q_hi], 1), np.stack([p_lo, q_hi, p_hi], 1)]
    faces = np.concatenate([top_faces, grid_faces(nx, ny, reverse=True) + n, *walls])
    return vertices, faces.astype(np.int64)


PARTS: dict[str, Callable[[], tuple[np.ndarray, np.ndarray]]] = {
    "test_surface": test_surface,
    "ski_mask": ski_mask,
    "low_curvature": low_curvature,
    "high_curvature": high_curvature,
    "closed_part": closed_part,
    "corrugated_sheet": corrugated_sheet,
    "half_tube": half_tube,
}


def write_part(name: str, vertices: np.ndarray, faces: np.ndarray, folder: str) -> str:
    """Check the mesh and write it as binary STL; return the path."""
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    if not (mesh.area_faces > 1e-9).all():
        raise RuntimeError(f"{name}: degenerate faces")
    if name == "closed_part" and not (mesh.is_watertight and mesh.is_winding_consistent
                                      and mesh.volume > 0):
        raise RuntimeError(f"{name}: not a watertight, outward-oriented solid")
    path = os.path.join(folder, name + ".stl")
    with open(path, "wb") as fh:
        fh.write(trimesh.exchange.stl.export_stl(mesh))
    return path


def main(argv: list[str] | None = None) -> int:
    """Write every part into the folder given as the only argument (default examples/parts)."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) > 1:
        print("usage: python examples/make_parts.py [OUT_DIR]", file=sys.stderr)
        return 2
    folder = args[0] if args else PARTS_DIR
    os.makedirs(folder, exist_ok=True)
    for name, build in PARTS.items():
        vertices, faces = build()
        write_part(name, vertices, faces, folder)
        ext = np.ptp(vertices, axis=0)
        print(f"{name + '.stl':20s} {len(faces):6d} faces  "
              f"{ext[0]:.1f} x {ext[1]:.1f} x {ext[2]:.1f} mm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
