"""Text of the plan's output files: scan path CSV/JSON, flattened-surface OBJ, report JSON.

Functions here return text and touch no file; :mod:`postproc.fileio` writes it. Lengths are
in millimetres, directions are unit vectors, passes and segments are numbered from 1.
"""

from __future__ import annotations

import io
import json

import numpy as np

from .model import Flattening, ScanPath, Surface

# matplotlib is imported where used: heavy to load, and `import postproc` stays fast

PATH_COLUMNS = ("pass", "segment", "x", "y", "z", "vlx", "vly", "vlz", "vcx", "vcy", "vcz",
                "on_part", "patch")


def _patch(path: ScanPath) -> np.ndarray:
    return np.zeros(len(path.position), dtype=np.int64) if path.patch_index is None else path.patch_index


def _on_part(path: ScanPath) -> np.ndarray:
    return np.ones(len(path.position), dtype=bool) if path.on_part is None else path.on_part


def path_csv(path: ScanPath) -> str:
    """CSV with the columns ``PATH_COLUMNS``: positions in mm in the part frame, unit VL, VC,
    1 where the point is on the part (0: across a bridged gap or past a pass's end), and the
    patch (from 1, as in the report)."""
    lines = [",".join(PATH_COLUMNS)]
    pos = _clean(path.position * 1e3, 6)
    vl, vc = _clean(path.laser_dir, 9), _clean(path.beam_axis, 9)
    on = _on_part(path)
    patch = _patch(path)
    for i in range(len(pos)):
        x, y, z = pos[i]
        a, b, c = vl[i]
        d, e, f = vc[i]
        lines.append(f"{path.pass_index[i] + 1},{path.segment_index[i] + 1},"
                     f"{x:.6f},{y:.6f},{z:.6f},{a:.9f},{b:.9f},{c:.9f},{d:.9f},{e:.9f},{f:.9f},"
                     f"{int(on[i])},{patch[i] + 1}")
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
            "patch": (_patch(path) + 1).tolist(),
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


def coverage_ply(mesh, surface, klass: np.ndarray, noise: np.ndarray | None = None) -> str:
    """ASCII PLY of the whole part (mm) with a colour per face: the scanned surface by its
    digitizing class (missed red, once green, overlap yellow), the other faces grey; with
    ``noise`` ((F,) per face of the surface, m, NaN where none) also the predicted noise in µm
    as each face's ``quality`` (−1 where nothing is digitized). Opens in CloudCompare and
    MeshLab (which colours by face quality)."""
    colours = np.tile(OTHER_COLOUR, (len(mesh.faces), 1))
    quality = np.full(len(mesh.faces), -1.0)
    if surface.face_ids is not None:
        colours[surface.face_ids] = [CLASS_COLOURS[int(k)] for k in klass]
        if noise is not None:
            quality[surface.face_ids] = np.where(np.isfinite(noise), np.round(np.nan_to_num(noise) * 1e6, 3), -1.0)
    head = ["ply", "format ascii 1.0", "comment scanpost coverage: red missed, green once, "
            "yellow overlap, grey not scanned", f"element vertex {len(mesh.vertices)}",
            "property float x", "property float y", "property float z",
            f"element face {len(mesh.faces)}", "property list uchar int vertex_indices",
            "property uchar red", "property uchar green", "property uchar blue"]
    if noise is not None:
        head.insert(3, "comment quality: predicted noise, um (-1: not digitized)")
        head.append("property float quality")
    head.append("end_header")
    verts = [f"{x:.6f} {y:.6f} {z:.6f}" for x, y, z in _clean(mesh.vertices * 1e3, 6)]
    if noise is None:
        faces = [f"3 {a} {b} {c} {r} {g} {bl}" for (a, b, c), (r, g, bl) in zip(mesh.faces, colours)]
    else:
        faces = [f"3 {a} {b} {c} {r} {g} {bl} {q:g}" for (a, b, c), (r, g, bl), q in
                 zip(mesh.faces, colours, quality + 0.0)]
    return "\n".join(head + verts + faces) + "\n"


def _noise_panel(fig, ax, tri: np.ndarray, noise: np.ndarray, area: np.ndarray, threshold: float | None) -> None:
    """The predicted-noise map of the figure: faces coloured by noise (µm), grey where not
    digitized, hatched above ``threshold`` (m)."""
    from matplotlib.collections import PolyCollection

    um = noise * 1e6
    got = np.isfinite(um)
    top = 2e6 * threshold if threshold else (float(np.nanmax(um)) if got.any() else 1.0)
    ax.add_collection(PolyCollection(tri[~got], facecolors=(0.85, 0.85, 0.85), edgecolors="none"))
    faces = PolyCollection(tri[got], array=um[got], cmap="viridis", edgecolors="face", linewidths=0.2)
    faces.set_clim(0.0, top)
    ax.add_collection(faces)
    fig.colorbar(faces, ax=ax, label="predicted noise, µm", shrink=0.8)
    if threshold:
        above = got & (um > 1e6 * threshold * (1 + 1e-9))
        if above.any():
            ax.add_collection(PolyCollection(tri[above], facecolors="none", edgecolors="red", hatch="////",
                                             linewidths=0.0))
        share = 100 * area[got & ~above].sum() / area.sum()
        ax.set_title(f"noise ≤ {1e6 * threshold:g} µm on {share:.1f} % (grey: missed)")
    else:
        ax.set_title("predicted noise (grey: missed)")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("mm")


def coverage_figure(surface, path, klass: np.ndarray, title: str = "", view: np.ndarray | None = None,
                    patch_of_face: np.ndarray | None = None, fill: np.ndarray | None = None,
                    noise: np.ndarray | None = None, noise_threshold: float | None = None) -> bytes:
    """PNG: the passes over the part (left; faces coloured by patch when ``patch_of_face``
    (F,) is given, −1 for none; the runs of passes listed in ``fill`` (pass numbers, 0-based)
    dashed), the coverage map (middle) and, where ``noise`` (F,) is given (each face's
    predicted noise, m, NaN where not digitized), the noise map (right: µm, the scale up to
    twice ``noise_threshold`` (m), faces above the threshold hatched) — all seen from above,
    along ``view`` (the direction from the scanner to the part; default the reversed mean
    normal), the faces drawn lowest first so that what is seen from above covers what lies
    under it. matplotlib, headless."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    view = -surface.mean_normal if view is None else np.asarray(view, float) / np.linalg.norm(view)
    up = -view  # seen from above: the part's x to the right where it can be, y up
    e1 = np.array([1.0, 0, 0]) if abs(up[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = e1 - (e1 @ up) * up
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(up, e1)
    basis = np.stack([e1, e2]).T * 1e3
    tri = (surface.vertices @ basis)[surface.faces]
    order = np.argsort(-(surface.vertices[surface.faces].mean(axis=1) @ view), kind="stable")  # farthest first
    panels = 2 if noise is None else 3
    fig, axes = plt.subplots(1, panels, figsize=(6 * panels, 5.2), dpi=110)
    colours = np.array([CLASS_COLOURS[int(k)] for k in klass]) / 255.0
    if patch_of_face is None:
        left = np.tile((0.85, 0.85, 0.85), (len(tri), 1))
    else:
        cmap = plt.get_cmap("Pastel1")
        left = np.array([cmap(int(k) % 9)[:3] if k >= 0 else (0.9, 0.9, 0.9) for k in patch_of_face])
    for ax, face_colours in ((axes[0], left), (axes[1], colours)):
        ax.add_collection(PolyCollection(tri[order], facecolors=face_colours[order], edgecolors="none"))
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xlabel("mm")
    fills = set() if fill is None else {int(p) for p in fill}
    for r in path.runs():
        xy = path.position[r] @ basis
        dashed = int(path.pass_index[r[0]]) in fills
        axes[0].plot(xy[:, 0], xy[:, 1], "--" if dashed else "-", lw=1.2)
        axes[0].plot(xy[0, 0], xy[0, 1], "k.", ms=4)
    axes[0].set_title("passes (dot: start" + (", dashed: fill passes)" if fills else ")"))
    area = surface.areas
    shares = [100 * area[klass == k].sum() / area.sum() for k in (1, 2, 0)]
    axes[1].set_title(f"once {shares[0]:.1f} %, overlap {shares[1]:.1f} %, missed {shares[2]:.1f} %")
    if noise is not None:
        _noise_panel(fig, axes[2], tri[order], np.asarray(noise, float)[order], area[order], noise_threshold)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
