"""Text of the plan's output files: scan path CSV/JSON, flattened-surface OBJ, report JSON.

Functions here return text and touch no file; :mod:`postproc.fileio` writes it. Lengths are
in millimetres, directions are unit vectors, passes and segments are numbered from 1.
"""

from __future__ import annotations

import json

import numpy as np

from .model import Flattening, ScanPath, Surface

PATH_COLUMNS = ("pass", "segment", "x", "y", "z", "vlx", "vly", "vlz", "vcx", "vcy", "vcz",
                "on_part")


def _on_part(path: ScanPath) -> np.ndarray:
    return np.ones(len(path.position), dtype=bool) if path.on_part is None else path.on_part


def path_csv(path: ScanPath) -> str:
    """CSV with the columns ``PATH_COLUMNS``: positions in mm in the part frame, unit VL, VC,
    and 1 where the point is on the part (0: across a bridged gap or past a pass's end)."""
    lines = [",".join(PATH_COLUMNS)]
    pos = _clean(path.position * 1e3, 6)
    vl, vc = _clean(path.laser_dir, 9), _clean(path.beam_axis, 9)
    on = _on_part(path)
    for i in range(len(pos)):
        x, y, z = pos[i]
        a, b, c = vl[i]
        d, e, f = vc[i]
        lines.append(f"{path.pass_index[i] + 1},{path.segment_index[i] + 1},"
                     f"{x:.6f},{y:.6f},{z:.6f},{a:.9f},{b:.9f},{c:.9f},{d:.9f},{e:.9f},{f:.9f},"
                     f"{int(on[i])}")
    return "\n".join(lines) + "\n"


def _clean(a: np.ndarray, digits: int) -> np.ndarray:
    """Round to the printed digits and turn -0 into 0, so text is stable."""
    return np.round(a, digits) + 0.0


def path_json(path: ScanPath, meta: dict | None = None) -> str:
    """JSON with the path's settings and, per point, pass, segment, position (mm), VL, VC and
    whether it is on the part."""
    doc = {
        "format": "scanpost-path",
        "version": 1,
        "frame": "part (mesh coordinates)",
        "length_unit": "mm",
        "strategy": path.strategy,
        "pass_interval_mm": _r(path.pass_interval * 1e3),
        "laser_width_mm": _r(path.laser_width * 1e3),
        "standoff_mm": _r(path.standoff * 1e3),
        **(meta or {}),
        "points": {
            "pass": (path.pass_index + 1).tolist(),
            "segment": (path.segment_index + 1).tolist(),
            "position": _clean(path.position * 1e3, 6).tolist(),
            "laser_dir": _clean(path.laser_dir, 9).tolist(),
            "beam_axis": _clean(path.beam_axis, 9).tolist(),
            "on_part": _on_part(path).tolist(),
        },
    }
    return json.dumps(doc, indent=1) + "\n"


def uv_obj(surface: Surface, flat: Flattening, title: str = "") -> str:
    """Wavefront OBJ of the surface (vertices in mm) with the flattening as texture coords.

    The texture coordinates are the LSCM uv shifted to start at 0 and divided by the larger
    extent, so they fill [0, 1] with the map's aspect ratio kept.
    """
    uv = flat.uv - flat.uv.min(axis=0)
    extent = float(uv.max())
    uv = uv / extent if extent > 0 else uv
    out = [f"# scanpost flattened surface {title}".rstrip(),
           f"# v: 3D position in mm; vt: LSCM uv / {extent * 1e3:.6f} mm; "
           f"k = {flat.k:.9f}, e_lscm = {flat.e_lscm:.9f}"]
    out += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in surface.vertices * 1e3]
    out += [f"vt {u:.9f} {v:.9f}" for u, v in uv]
    out += [f"f {a}/{a} {b}/{b} {c}/{c}" for a, b, c in surface.faces + 1]
    return "\n".join(out) + "\n"


def report_json(report: dict) -> str:
    """The report as indented JSON with stable key order."""
    return json.dumps(report, indent=2) + "\n"


def _r(x: float, digits: int = 9) -> float:
    return float(round(x, digits))


#: face colours of the coverage mesh: missed red, once green, overlap yellow; the rest grey
CLASS_COLOURS = {0: (220, 40, 40), 1: (40, 170, 60), 2: (240, 200, 30)}
OTHER_COLOUR = (170, 170, 170)


def coverage_ply(mesh, surface, klass: np.ndarray) -> str:
    """ASCII PLY of the whole part (mm) with a colour per face: the scanned surface by its
    digitizing class (missed red, once green, overlap yellow), the other faces grey. Opens in
    CloudCompare and MeshLab."""
    colours = np.tile(OTHER_COLOUR, (len(mesh.faces), 1))
    if surface.face_ids is not None:
        colours[surface.face_ids] = [CLASS_COLOURS[int(k)] for k in klass]
    head = ["ply", "format ascii 1.0", "comment scanpost coverage: red missed, green once, "
            "yellow overlap, grey not scanned", f"element vertex {len(mesh.vertices)}",
            "property float x", "property float y", "property float z",
            f"element face {len(mesh.faces)}", "property list uchar int vertex_indices",
            "property uchar red", "property uchar green", "property uchar blue", "end_header"]
    verts = [f"{x:.6f} {y:.6f} {z:.6f}" for x, y, z in _clean(mesh.vertices * 1e3, 6)]
    faces = [f"3 {a} {b} {c} {r} {g} {bl}" for (a, b, c), (r, g, bl) in zip(mesh.faces, colours)]
    return "\n".join(head + verts + faces) + "\n"


def coverage_figure(surface, path, klass: np.ndarray, title: str = "") -> bytes:
    """PNG: the passes over the part (left) and the coverage map (right), both seen along the
    mean beam axis. matplotlib, headless."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    view = -surface.mean_normal
    e1 = np.cross(view, [1.0, 0, 0] if abs(view[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(view, e1)
    basis = np.stack([e1, e2]).T * 1e3
    tri = (surface.vertices @ basis)[surface.faces]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), dpi=110)
    colours = np.array([CLASS_COLOURS[int(k)] for k in klass]) / 255.0
    for ax, face_colours in ((axes[0], (0.85, 0.85, 0.85)), (axes[1], colours)):
        ax.add_collection(PolyCollection(tri, facecolors=face_colours, edgecolors="none"))
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xlabel("mm")
    for r in path.runs():
        xy = path.position[r] @ basis
        axes[0].plot(xy[:, 0], xy[:, 1], lw=1.2)
        axes[0].plot(xy[0, 0], xy[0, 1], "k.", ms=4)
    axes[0].set_title("passes (dot: start)")
    area = surface.areas
    shares = [100 * area[klass == k].sum() / area.sum() for k in (1, 2, 0)]
    axes[1].set_title(f"once {shares[0]:.1f} %, overlap {shares[1]:.1f} %, missed {shares[2]:.1f} %")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
