"""The scan report page (``--html``): one self-contained HTML file to look at before running
the robot, drawn from :class:`PageData` (computed by :mod:`postproc.pipeline.page`).

It holds a 3D view of the part coloured by the simulated coverage (missed, once, twice or
more; the predicted noise and the patches as other layers), the passes with the laser line
drawn every ``LASER_STEP`` and the beam axis, and — for the main job — the robot replaying
its trajectory (links from forward kinematics, the scanner housing, a time slider and a play
button, the pose of the smallest clearance marked), the joints' positions, velocities and
accelerations against time as fractions of their limits, the TCP speed against the scan
speed, the scanner trigger, the cycle-time breakdown, and the report's figures as a table.

The figures are drawn by plotly.js, embedded in the page (from the ``plotly`` package), so
the page opens with no network. The library and the figures' JSON are gzip-compressed and
base64-encoded, and unpacked by the browser's ``DecompressionStream`` (plotly.js: 2.0 MB
instead of 4.8 MB). Lengths on the page are mm, in the robot's base
frame (the part's frame without a robot). :func:`render_page` returns the text and does no
I/O; the same inputs give the same bytes.
"""

from __future__ import annotations

import base64
import functools
import gzip
import html
import json
from dataclasses import dataclass

import numpy as np

from ..resources import data_dir

# plotly is imported where used: heavy to load, and `import postproc` stays fast

#: the laser line and the beam axis are drawn every LASER_STEP of each pass, m
LASER_STEP = 0.03
#: the robot replay's frames, and the most samples a time plot keeps (its peaks kept)
FRAMES, PLOT_POINTS = 150, 1500

_CLASS_NAMES = ("missed", "digitized once", "digitized twice or more", "not scannable")
_CLASS_COLOURS = ("#d62728", "#2ca02c", "#1f77b4", "#b0b0b0")
#: the missed area by reason: shades of red, orange and purple
_REASON_COLOURS = ("#d62728", "#ff7f0e", "#8c2d04", "#e377c2", "#9467bd", "#bcbd22", "#7f3b08", "#f4a582",
                   "#67001f", "#fdae61")
_JOINT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")


@dataclass(frozen=True)
class PartView:
    """The part as shown, in the page's frame: vertices (V, 3) m, faces (F, 3); per face its
    coverage class (F,) (an index into the classes: missed, once, twice or more, not
    scannable), predicted noise (F,) m or NaN, patch (F,) or −1, and where ``reasons`` is not
    empty the index (F,) of the reason of most of its missed area. faces_planned: the faces of
    the mesh planned on; faces_read: of the file as read; patches: the plan's patch count."""

    vertices: np.ndarray
    faces: np.ndarray
    klass: np.ndarray
    noise: np.ndarray
    patch: np.ndarray
    reasons: tuple[str, ...]
    reason: np.ndarray | None
    faces_planned: int
    faces_read: int
    patches: int


@dataclass(frozen=True)
class ClosestPose:
    """The robot where the collision check found its smallest clearance: t s, the arm's
    polyline (9, 3) m, the two bodies, their exact distance and the check's bound on it, m,
    and their nearest points (2, 3) m."""

    t: float
    arm: np.ndarray
    first: str
    second: str
    distance: float
    bound: float
    points: np.ndarray


@dataclass(frozen=True)
class RobotReplay:
    """The robot at the replay's N frames (base frame, m): t (N,) s; arm (N, 9, 3) the base,
    the six joints, the flange and the scanner's origin; housing (N, E, 2, 3) the scanner
    housing's edges; beam (N, 2, 3) scanner origin to TCP (one point where the laser is off);
    closest: the pose of the smallest clearance, or None."""

    t: np.ndarray
    arm: np.ndarray
    housing: np.ndarray
    beam: np.ndarray
    closest: ClosestPose | None = None


@dataclass(frozen=True)
class PageData:
    """What the page draws. part; path: the :class:`~postproc.model.Path` drawn, and
    scanning (P,) where its laser is on (None: throughout); to_world (4, 4) part frame → the
    page's. For the main job: the timed trajectory, the joint limits, the scan speed m/s, the
    cycle time by what the robot does (s) and the robot replay."""

    part: PartView
    path: object
    scanning: np.ndarray | None
    to_world: np.ndarray
    trajectory: object = None
    limits: object = None
    scan_speed: float = 0.0
    cycle: dict | None = None
    robot: RobotReplay | None = None


def _packed(text: str, level: int = 6) -> str:
    """Base64 of ``text`` gzip-compressed (no time stamp: the same text, the same bytes)."""
    return base64.b64encode(gzip.compress(text.encode(), compresslevel=level, mtime=0)).decode("ascii")


@functools.cache
def _packed_plotly() -> tuple[str, str]:
    """(version, :func:`_packed` plotly.js bundle), compressed once a process."""
    import plotly
    from plotly.offline import get_plotlyjs

    return plotly.__version__, _packed(get_plotlyjs(), 9)


def _mm(points: np.ndarray) -> list:
    """Points (…, 3) m as nested lists of mm to 0.01 mm."""
    return (np.round(np.asarray(points, float) * 1e3, 2) + 0.0).tolist()


def _placed(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Points (N, 3) moved by the pose (4, 4)."""
    return points @ pose[:3, :3].T + pose[:3, 3]


def _polylines(pieces: list[np.ndarray]) -> dict[str, list]:
    """x, y, z lists (mm) of line pieces (each (n, 3) m) separated by gaps (None)."""
    out: dict[str, list] = {"x": [], "y": [], "z": []}
    for piece in pieces:
        for axis, values in zip("xyz", np.asarray(piece, float).T):
            out[axis] += (np.round(values * 1e3, 2) + 0.0).tolist() + [None]
    return out


def _face_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """(F, 3) area-weighted normals of the faces f of v."""
    return np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])


def _mesh_trace(v: np.ndarray, f: np.ndarray, name: str, **style) -> dict:
    """A plotly mesh3d trace of the faces f (indices into v, m), with only the vertices they use."""
    used, inverse = np.unique(f, return_inverse=True)
    p = _mm(v[used])
    i, j, k = inverse.reshape(-1, 3).T.tolist() if len(f) else ([], [], [])
    return {"type": "mesh3d", "name": name, "x": [a[0] for a in p], "y": [a[1] for a in p],
            "z": [a[2] for a in p], "i": i, "j": j, "k": k, "flatshading": True, "showlegend": True,
            "hoverinfo": "name", "lighting": {"ambient": 0.75, "diffuse": 0.5, "specular": 0.05},
            **style}


def _part_traces(view: PartView) -> tuple[list[dict], str]:
    """The part's traces (by coverage class; the noise and the patches as hidden layers) and a
    note on its display."""
    v, f, klass, noise, patch = view.vertices, view.faces, view.klass, view.noise, view.patch
    reasons, reason, n = view.reasons, view.reason, view.faces_planned
    area = np.linalg.norm(_face_normals(v, f), axis=1)
    traces = []
    for c, (name, colour) in enumerate(zip(_CLASS_NAMES, _CLASS_COLOURS)):
        sel = klass == c
        if not sel.any():
            continue
        groups = [(name, sel, colour)]
        if c == 0 and reason is not None:  # the missed faces by their reason
            groups = [(f"missed: {why}", sel & (reason == k), _REASON_COLOURS[k % len(_REASON_COLOURS)])
                      for k, why in enumerate(reasons)]
        for label, part, col in groups:
            if part.any():
                share = 100.0 * area[part].sum() / area.sum()
                traces.append(_mesh_trace(v, f[part], f"{label} ({share:.1f} % of the area shown)",
                                          color=col, legendgroup="coverage"))
    finite = np.isfinite(noise)
    if finite.any():
        traces.append(_mesh_trace(v, f[finite], "predicted noise (mm)", intensity=np.round(
            noise[finite] * 1e3, 4).tolist(), intensitymode="cell", colorscale="Viridis",
            visible="legendonly", colorbar={"title": {"text": "noise mm"}, "len": 0.5, "x": 1.0},
            hoverinfo="skip"))
    if (patch >= 0).any() and view.patches > 1:
        sel = patch >= 0
        traces.append(_mesh_trace(v, f[sel], "patches", intensity=patch[sel].astype(float).tolist(),
                                  intensitymode="cell", colorscale="Rainbow", showscale=False,
                                  visible="legendonly", hoverinfo="skip"))
    shown, read = len(f), view.faces_read
    simplified = (f"shown simplified to {shown:,} (each shown face coloured as the nearest face round "
                  "its centre that faces its way)")
    if read > n:
        note = (f"The part has {read:,} faces; it was planned on its {n:,}-face copy, "
                + (f"{simplified}." if shown < n else "which is shown."))
    else:
        note = f"The part has {n:,} faces, {simplified}." if shown < n else f"The part: {n:,} faces, all shown."
    return traces, note


def _runs(path, mask: np.ndarray | None = None) -> list[np.ndarray]:
    """Index arrays of the path's runs (pass and segment), each cut where ``mask`` is False."""
    key = path.pass_index * 10_000 + path.segment_index
    keep = np.ones(len(key), dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    breaks = np.flatnonzero((np.diff(key) != 0) | (np.diff(keep.astype(np.int8)) != 0)) + 1
    return [r for r in np.split(np.arange(len(key)), breaks) if len(r) and keep[r[0]]]


def _path_traces(path, scanning: np.ndarray | None, to_world: np.ndarray) -> list[dict]:
    """The passes (laser on), the laser line every LASER_STEP and the beam axis there."""
    pos = _placed(path.position, to_world)
    laser, beam = path.laser_dir @ to_world[:3, :3].T, path.beam_axis @ to_world[:3, :3].T
    runs = _runs(path, scanning)
    lines, beams = [], []
    for r in runs:
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pos[r], axis=0), axis=1))]
        at = np.unique(np.searchsorted(s, np.arange(0.0, s[-1] + 1e-9, LASER_STEP)).clip(0, len(r) - 1))
        for i in r[at]:
            half = 0.5 * path.laser_width * laser[i]
            lines.append(np.stack([pos[i] - half, pos[i] + half]))
            beams.append(np.stack([pos[i] - path.standoff * beam[i], pos[i]]))
    passes = [pos[r] for r in runs]
    return [
        {"type": "scatter3d", "mode": "lines", "name": f"passes ({path.n_passes}, laser on)",
         **_polylines(passes), "line": {"color": "#111111", "width": 3}, "hoverinfo": "name"},
        {"type": "scatter3d", "mode": "lines", "name": f"laser line every {LASER_STEP * 1e3:g} mm",
         **_polylines(lines), "line": {"color": "#ff7f0e", "width": 4}, "hoverinfo": "name"},
        {"type": "scatter3d", "mode": "lines", "name": "beam axis (scanner → part)",
         **_polylines(beams), "line": {"color": "#7f7f7f", "width": 2}, "visible": "legendonly",
         "hoverinfo": "name"},
    ]


def _arm_trace(arm: np.ndarray) -> dict:
    """The arm's polyline (9, 3) m as a trace: the links from forward kinematics."""
    return {"type": "scatter3d", "mode": "lines+markers", "name": "robot (links from FK)",
            **_polylines([arm]), "line": {"color": "#e6a000", "width": 10},
            "marker": {"size": 4, "color": "#444444"}, "hoverinfo": "name"}


def _robot_traces(arm: np.ndarray, housing: np.ndarray, beam: np.ndarray) -> list[dict]:
    """The robot's traces at one frame: the links, the housing, the beam (:class:`RobotReplay`)."""
    return [
        _arm_trace(arm),
        {"type": "scatter3d", "mode": "lines", "name": "scanner housing", **_polylines(list(housing)),
         "line": {"color": "#5b2c83", "width": 5}, "hoverinfo": "name"},
        {"type": "scatter3d", "mode": "lines", "name": "laser on", **_polylines([beam]),
         "line": {"color": "#ff0000", "width": 6}, "hoverinfo": "name"},
    ]


def _scene_figure(data: PageData) -> tuple[dict, str]:
    """The 3D figure (part, passes, and for the main job the robot's replay) and the part's note."""
    robot = data.robot
    traces, note = _part_traces(data.part)
    traces += _path_traces(data.path, data.scanning, data.to_world)
    layout = {
        "scene": {"aspectmode": "data", "xaxis": {"title": {"text": "x mm"}},
                  "yaxis": {"title": {"text": "y mm"}}, "zaxis": {"title": {"text": "z mm"}}},
        "margin": {"l": 0, "r": 0, "t": 30, "b": 0}, "height": 720,
        "legend": {"x": 0.0, "y": 1.0, "bgcolor": "rgba(255,255,255,0.7)"},
        "title": {"text": "the part " + ("in the robot's base frame" if robot is not None else "in its own frame")
                  + ", coloured by the simulated coverage", "font": {"size": 14}},
    }
    fig = {"data": traces, "layout": layout, "config": {"displaylogo": False, "responsive": True}}
    if robot is None:
        return fig, note
    first = len(traces)
    robot_ids = [first, first + 1, first + 2]
    fig["data"] += _robot_traces(robot.arm[0], robot.housing[0], robot.beam[0])
    if robot.closest is not None:
        fig["data"] += _clearance_traces(robot.closest)
    frames, steps = [], []
    for n, t in enumerate(robot.t):
        name = f"frame {n}"  # unique, where the times would round alike (a cycle under 1.5 s)
        frames.append({"name": name, "data": _robot_traces(robot.arm[n], robot.housing[n], robot.beam[n]),
                       "traces": robot_ids})
        steps.append({"label": f"{t:.2f}", "method": "animate",
                      "args": [[name], {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                                        "transition": {"duration": 0}}]})
    fig["frames"] = frames
    _fix_view(layout, fig["data"] + [t for f in frames for t in f["data"]], fig["data"][:first])
    layout["sliders"] = [{"active": 0, "steps": steps, "x": 0.08, "len": 0.9, "y": 0.02,
                          "currentvalue": {"prefix": "t = ", "suffix": " s"}, "pad": {"t": 10}}]
    layout["updatemenus"] = [{"type": "buttons", "x": 0.0, "y": 0.02, "xanchor": "left", "yanchor": "top",
                              "showactive": False, "buttons": [
                                  {"label": "▶ play", "method": "animate",
                                   "args": [None, {"frame": {"duration": 60, "redraw": True},
                                                   "fromcurrent": True, "transition": {"duration": 0}}]},
                                  {"label": "❚❚", "method": "animate",
                                   "args": [[None], {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                                                     "transition": {"duration": 0}}]}]}]
    layout["updatemenus"].append(
        {"type": "buttons", "direction": "right", "x": 0.97, "y": 0.97, "xanchor": "right", "yanchor": "top",
         "showactive": False, "buttons": [
             {"label": "view the part", "method": "relayout", "args": [{"scene.camera": layout["scene"]["camera"]}]},
             {"label": "view the cell", "method": "relayout",
              "args": [{"scene.camera": {"eye": {"x": 1.25, "y": 1.25, "z": 1.25}, "center": {"x": 0, "y": 0, "z": 0},
                                         "up": {"x": 0, "y": 0, "z": 1}}}]}]})
    layout["margin"]["b"] = 60
    return fig, note


def _clearance_traces(c: ClosestPose) -> list[dict]:
    """The pose where the collision check found its smallest clearance (a hidden layer) and
    the two bodies' nearest points there, joined, with their exact distance."""
    ghost = _arm_trace(c.arm)
    ghost.update(name=f"pose of the smallest clearance (t = {c.t:.2f} s)",
                 line={"color": "#ff00aa", "width": 6, "dash": "dash"}, visible="legendonly")
    label = f"{c.distance * 1e3:.1f} mm"
    return [ghost, {"type": "scatter3d", "mode": "lines+markers+text", "name":
                    f"smallest clearance: {c.first} to {c.second}, {label} at t = {c.t:.2f} s "
                    f"(the check's bound {c.bound * 1e3:.1f} mm)",
                    **_polylines([c.points]), "text": [label, "", ""],
                    "marker": {"size": 5, "color": "#ff00aa"}, "line": {"color": "#ff00aa", "width": 6},
                    "textposition": "top center", "hoverinfo": "name"}]


def _points_of(traces: list[dict]) -> np.ndarray:
    """(N, 3) the points of traces' x, y, z lists (gaps dropped), mm."""
    cols = [np.array([v for v in np.concatenate([t[a] for t in traces]) if v is not None], float) for a in "xyz"]
    return np.stack(cols, axis=1)


def _fix_view(layout: dict, everything: list[dict], part: list[dict]) -> None:
    """Axes fixed round all the replay's frames (so that they do not jump as the robot moves)
    and the camera on the part (``part``: its traces), which the robot's size would dwarf."""
    pts = _points_of(everything)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.03 * float((hi - lo).max())
    lo, hi = lo - pad, hi + pad
    span = hi - lo
    ratio = span / span.max()
    scene = layout["scene"]
    scene["aspectmode"] = "manual"
    scene["aspectratio"] = dict(zip("xyz", np.round(ratio, 4).tolist()))
    for axis, a, b in zip("xyz", lo, hi):
        scene[f"{axis}axis"]["range"] = [round(float(a), 1), round(float(b), 1)]
    q = _points_of(part)
    p_lo, p_hi = q.min(axis=0), q.max(axis=0)
    centre = ((0.5 * (p_lo + p_hi) - lo) / span - 0.5) * ratio  # the scene's box spans ±ratio / 2
    size = float(np.linalg.norm((p_hi - p_lo) / span * ratio))
    eye = centre + np.array([1.1, -1.1, 0.9]) * size
    scene["camera"] = {"center": dict(zip("xyz", np.round(centre, 4).tolist())),
                       "eye": dict(zip("xyz", np.round(eye, 4).tolist())), "up": {"x": 0, "y": 0, "z": 1}}


def _peaks(t: np.ndarray, y: np.ndarray, most: int = PLOT_POINTS) -> tuple[list, list]:
    """(t, y) thinned to at most ``most`` samples: in each bin of equal length the one
    farthest from zero (the first of equals)."""
    if len(t) <= most:
        keep = np.arange(len(t))
    else:
        size = -(-len(t) // most)  # samples a bin
        padded = np.zeros(size * most)  # the padding, zeros, comes after the samples of its bin
        padded[:len(y)] = np.abs(y)
        keep = np.unique(np.minimum(np.arange(most) * size + padded.reshape(most, size).argmax(axis=1), len(t) - 1))
    return (np.round(t[keep], 4) + 0.0).tolist(), (np.round(y[keep], 4) + 0.0).tolist()


def _time_figure(page: PageData, report: dict) -> dict:
    """Joint positions, velocities and accelerations as fractions of their limits, the TCP
    speed against the scan speed and the trigger, against time."""
    traj, lim = page.trajectory, page.limits
    override = float(report.get("override", 1.0))
    rows = [
        ("position (−1, +1: the limits)", (traj.q - 0.5 * (lim.upper + lim.lower)) / (0.5 * (lim.upper - lim.lower))),
        ("velocity / limit", traj.qd / lim.velocity),
        ("acceleration / limit", traj.qdd / lim.acceleration),
    ]
    rows = [(title, np.nan_to_num(v, nan=0.0, posinf=0.0, neginf=0.0)) for title, v in rows]  # no limit: 0
    n_rows, gap = 5, 0.04
    height = (1.0 - gap * (n_rows - 1)) / n_rows
    layout: dict = {"height": 1000, "margin": {"l": 70, "r": 20, "t": 40, "b": 50}, "hovermode": "x",
                    "legend": {"orientation": "h", "y": 1.04, "x": 0.0}}
    data = []
    for r in range(n_rows):
        axis = "" if r == 0 else str(r + 1)
        top = 1.0 - r * (height + gap)
        layout[f"yaxis{axis}"] = {"domain": [top - height, top], "anchor": f"x{axis}", "zeroline": True}
        layout[f"xaxis{axis}"] = {"anchor": f"y{axis}", "showticklabels": r == n_rows - 1,
                                  **({"matches": "x"} if r else {})}
        if r == n_rows - 1:
            layout[f"xaxis{axis}"]["title"] = {"text": "t s"}
    for r, (title, values) in enumerate(rows):
        axis = "" if r == 0 else str(r + 1)
        layout[f"yaxis{axis}"]["title"] = {"text": title, "font": {"size": 11}}
        layout[f"yaxis{axis}"]["range"] = [-1.1, 1.1]
        for j in range(values.shape[1]):
            x, y = _peaks(traj.t, values[:, j])
            data.append({"type": "scatter", "mode": "lines", "x": x, "y": y, "name": f"J{j + 1}",
                         "legendgroup": f"J{j + 1}", "showlegend": r == 0, "xaxis": f"x{axis}",
                         "yaxis": f"y{axis}", "line": {"color": _JOINT_COLOURS[j], "width": 1.5}})
        if r and override < 1.0:
            for sign in (-1, 1):
                data.append({"type": "scatter", "mode": "lines", "x": [0.0, float(traj.t[-1])],
                             "y": [sign * override] * 2, "name": "override", "showlegend": False,
                             "xaxis": f"x{axis}", "yaxis": f"y{axis}", "hoverinfo": "skip",
                             "line": {"color": "#999999", "dash": "dot", "width": 1}})
    x, y = _peaks(traj.t, traj.tcp_speed * 1e3)
    data.append({"type": "scatter", "mode": "lines", "x": x, "y": y, "name": "TCP speed", "xaxis": "x4",
                 "yaxis": "y4", "line": {"color": "#333333", "width": 1.5}})
    v_scan = page.scan_speed * 1e3
    data.append({"type": "scatter", "mode": "lines", "x": [0.0, float(traj.t[-1])], "y": [v_scan, v_scan],
                 "name": f"scan speed {v_scan:g} mm/s", "xaxis": "x4", "yaxis": "y4",
                 "line": {"color": "#d62728", "dash": "dash", "width": 1.5}})
    layout["yaxis4"].update(title={"text": "TCP speed mm/s", "font": {"size": 11}}, range=[0.0, 2.0 * v_scan])
    on = traj.scan.astype(float)
    change = np.flatnonzero(np.diff(on) != 0)
    keep = np.unique(np.r_[0, change, change + 1, len(on) - 1])  # the trigger's steps, exactly
    data.append({"type": "scatter", "mode": "lines", "x": (np.round(traj.t[keep], 4) + 0.0).tolist(),
                 "y": on[keep].tolist(), "name": "scanner trigger", "line": {"shape": "hv", "color": "#ff0000"},
                 "xaxis": "x5", "yaxis": "y5", "fill": "tozeroy"})
    layout["yaxis5"].update(title={"text": "trigger", "font": {"size": 11}}, range=[-0.1, 1.1],
                            tickvals=[0, 1], ticktext=["off", "on"])
    return {"data": data, "layout": layout, "config": {"displaylogo": False, "responsive": True}}


def _cycle_figure(traj, parts: dict[str, float]) -> dict:
    """The cycle time by what the robot does (``parts``, s), as one stacked bar."""
    colours = ("#2ca02c", "#98df8a", "#1f77b4", "#aec7e8")
    data = [{"type": "bar", "orientation": "h", "y": ["cycle"], "x": [round(v, 3)], "name": f"{k} {v:.2f} s",
             "marker": {"color": c}, "hovertemplate": f"{k}: %{{x:.2f}} s<extra></extra>"}
            for (k, v), c in zip(parts.items(), colours)]
    layout = {"barmode": "stack", "height": 190, "margin": {"l": 60, "r": 20, "t": 40, "b": 40},
              "title": {"text": f"cycle time {traj.cycle_time:.2f} s", "font": {"size": 14}},
              "xaxis": {"title": {"text": "s"}},
              "legend": {"orientation": "h", "y": -0.5, "traceorder": "normal"}}
    return {"data": data, "layout": layout, "config": {"displaylogo": False, "responsive": True}}


def _pct(x) -> str:
    return "–" if x is None else f"{100.0 * x:.2f} %"


def figure_rows(report: dict) -> list[tuple[str, str]]:
    """The report's figures as (what, value) rows of the page's table."""
    r = report
    rows = [("part", str(r.get("part", ""))), ("strategy, scanner", f"{r.get('strategy')}, {r.get('scanner')}"),
            ("passes", f"{r.get('passes')} ({r.get('path_length_mm', 0):.0f} mm scanned)"),
            ("coverage (simulated)",
             _pct(r.get("coverage")) + (f" of {r['coverage_of']}" if r.get("coverage_of") else "")),
            ("within the noise threshold", _pct(r.get("quality_coverage"))),
            ("digitized twice or more", _pct(r.get("overlap_fraction")))]
    if r.get("sides_area_mm2") is not None:
        rows.append(("coverage of the areas", "; ".join(
            f"{_pct(r.get(f'coverage_{k}'))} of the {r[f'{k}_area_mm2']:.0f} mm² {name}" for k, name in
            (("up", "up-facing"), ("sides", "not facing the table"), ("accessible", "accessible")))))
    if r.get("setups"):
        rows.append(("set-ups", f"{_pct(r['coverage_whole'])} of the whole part ({r['whole_area_mm2']:.0f} mm²) "
                     "digitized in either; " + "; ".join(
                         f"set-up {e['setup']}: up ({', '.join(f'{x:.3g}' for x in e['up'])}), {e['passes']} passes, "
                         f"cycle {e['cycle_time_s']:.2f} s, {_pct(c)} alone" for e, c in
                         zip(r["setups"], r["coverage_whole_by_setup"]))))
    if r.get("overlap_obtained") is not None:
        rows.append(("overlap obtained (asked)", f"{_pct(r['overlap_obtained'])} ({_pct(r.get('overlap'))})"))
    missed = {k: v for k, v in (r.get("uncovered_area_mm2") or {}).items() if v}
    if missed:
        rows.append(("area not digitized, by reason", ", ".join(f"{k} {v:.0f} mm²" for k, v in missed.items())))
    if "cycle_time_s" in r:
        rows += [("robot", f"{r.get('robot_model')}; {r.get('placement', '')}"),
                 ("cycle time (lower bound)", f"{r['cycle_time_s']:.2f} s ({r['cycle_time_lower_bound_s']:.2f} s)"),
                 ("scan speed, override", f"{r['scan_speed_mm_s']:g} mm/s, {100 * r['override']:g} %")]
    if "min_clearance_mm" in r:
        at = r["min_clearance_at"]
        rows.append(("smallest clearance (held to)", f"{r['min_clearance_mm']:.1f} mm, {' and '.join(at['bodies'])} "
                     f"at t = {at['t_s']:.2f} s ({r['clearance_mm']:g} mm)"))
    if "joint_limit_margin_deg" in r:
        margins = r["joint_limit_margin_deg"]
        rows.append(("joint limit margins", ", ".join(f"J{i + 1} {m:.1f}°" for i, m in enumerate(margins))))
        rows.append(("wrist singularity margin", f"{r['wrist_singularity_margin_deg']:.1f}°"))
    for key, what in (("peak_velocity_fraction", "peak velocity"), ("peak_acceleration_fraction", "peak acceleration"),
                      ("peak_jerk_fraction", "peak jerk")):
        if key in r:
            rows.append((f"{what} / limit", ", ".join(f"J{i + 1} {100 * v:.0f} %" for i, v in enumerate(r[key]))))
    return rows


def warnings_of(report: dict) -> list[str]:
    """What an engineer should look at before running the program, from the report."""
    r, out = report, []
    if r.get("slow_scanning"):
        out.append(f"{len(r['slow_scanning'])} stretch(es) scanned slower than the scan speed (joint limits)")
    if r.get("unreachable_passes"):
        out.append(f"passes left out as unreachable: {r['unreachable_passes']}")
    for k, v in (r.get("uncovered_area_mm2") or {}).items():
        if k in ("unreachable", "collision") and v:
            out.append(f"{v:.0f} mm² not digitized: {k}")
    if r.get("coverage") is not None and r["coverage"] < 0.95:
        out.append(f"the simulated coverage is {_pct(r['coverage'])}")
    return out


def _asset(name: str) -> str:
    """The page's stylesheet or script, shipped in templates/ (``page.css``, ``page.js``)."""
    return (data_dir("templates") / name).read_text().rstrip("\n")


def render_page(data: PageData, report: dict) -> str:
    """The page's HTML text: ``data`` drawn, and the report's figures (``report``: the job's
    report dict) as a table and its warnings."""
    robot = data.robot is not None
    scene, note = _scene_figure(data)
    figures = {"scene": scene}
    if robot:
        figures["cycle"] = _cycle_figure(data.trajectory, data.cycle)
        figures["time"] = _time_figure(data, report)
    version, packed = _packed_plotly()
    packed_figures = _packed(json.dumps(figures, separators=(",", ":"), allow_nan=False))
    esc = html.escape
    rows = "".join(f"<tr><td>{esc(k)}</td><td>{esc(v)}</td></tr>" for k, v in figure_rows(report))
    warns = warnings_of(report)
    warn_html = ("<ul class='warn'>" + "".join(f"<li>{esc(w)}</li>" for w in warns) + "</ul>") if warns else \
        "<p>No warnings.</p>"
    robot_html = ("<h2>Cycle time</h2><div id='cycle' class='plot'></div><h2>Joints, TCP speed and trigger</h2>"
                  "<p class='note'>Positions as a fraction of the joint range (±1 at the limits), velocities and "
                  "accelerations as fractions of the limits; each curve thinned to its largest value in each of "
                  f"at most {PLOT_POINTS} bins.</p><div id='time' class='plot'></div>") if robot else \
        ("<p class='note'>No robot in this job (<code>scanpost simulate</code> plans and simulates the path): "
         "the main command's page adds the robot replay, the joint plots and the cycle time.</p>")
    title = f"scanpost: {report.get('part', '')}"
    replay = (" The slider and the play button replay the robot's trajectory "
              f"({FRAMES} frames).") if robot else ""
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><meta name="viewport" content="width=device-width">
<meta name="generator" content="scanpost (plotly.js from plotly {esc(version)})">
<title>{esc(title)}</title><style>{_asset("page.css")}</style></head>
<body>
<h1>{esc(title)}</h1>
<p id="error"></p>
<h2>Figures</h2><table>{rows}</table>
<h2>Warnings</h2>{warn_html}
<h2>Part, passes{' and robot' if robot else ''}</h2>
<p class="note">{esc(note)} Click a legend entry to show or hide a layer (the predicted noise, the
patches, the beam axis).{replay} Lengths in mm.</p>
<div id="scene" class="plot"></div>
{robot_html}
<script type="application/octet-stream" id="figures-gz">{packed_figures}</script>
<script type="application/octet-stream" id="plotly-gz">{packed}</script>
<script>{_asset("page.js")}</script>
</body></html>
"""
