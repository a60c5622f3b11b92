"""The collision check of a timed trajectory against the timing stage, and against checking
every sample exactly.

    python benchmarks/bench_collision.py [--robot melfa]

Plans and times ``examples/parts/test_surface.stl`` (one run), then checks its trajectory:
the conservative advancement of :func:`postproc.robot.collision.check_samples` with the
scene's construction (the main command's collision stage), and as the reference an exact
coal distance of every body to the part and the table at every sample (timed on every fifth
and scaled). Then the check again on the part's mesh subdivided into 4
and 16 times the faces (how the check grows with the mesh). The last line is
``ratio=<collision stage seconds / timing seconds> exact_ratio=<... / every-sample seconds>``.
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

PARTS = Path(__file__).resolve().parent.parent / "examples" / "parts"
EVERY = 5


def main(argv: list[str] | None = None) -> int:
    import dataclasses

    import numpy as np

    from postproc.model import Mesh
    from postproc.pipeline import PlanSettings, collision_scene, plan_file, plan_timed
    from postproc.robot.collision import check_samples

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="melfa")
    args = ap.parse_args(argv)
    logging.getLogger("scanpost").setLevel(logging.ERROR)

    plan = plan_file(PARTS / "test_surface.stl", PlanSettings())
    tp = plan_timed(plan, args.robot)
    timing = plan.timings["timing"]
    q = tp.trajectory.q
    clearance = tp.robot_plan.cell.motion.collision
    t0 = time.perf_counter()
    scene = collision_scene(tp.robot_plan)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    found = check_samples(scene, q, clearance)
    check = build + time.perf_counter() - t0
    print(f"trajectory: {len(q)} samples, {len(scene.bodies)} bodies, part {len(plan.mesh.faces)} faces")
    print(f"timing stage      {timing:8.3f} s")
    print(f"collision check   {check:8.3f} s  (the scene {build:.3f} s) {found.evaluated} samples evaluated, smallest "
          f"{found.smallest.distance * 1e3:.3f} mm ({found.smallest.first} and {found.smallest.second})")
    t0 = time.perf_counter()
    best = np.inf
    every = q[::EVERY]
    for qi in every:
        for b in scene.bodies:
            for other in ("part", "table"):
                best = min(best, scene.exact(qi, b.name, other))
    exact = (time.perf_counter() - t0) * EVERY  # as if at every sample
    print(f"every sample      {exact:8.3f} s  (timed on every {EVERY}th, scaled) smallest {best * 1e3:.3f} mm "
          f"(bodies against the part and the table; the check's smallest also covers the arm against itself)")
    for k in (1, 2):  # each subdivision: 4 times the faces
        import trimesh

        v, f = plan.mesh.vertices, plan.mesh.faces
        for _ in range(k):
            v, f = trimesh.remesh.subdivide(v, f)
        finer = dataclasses.replace(plan, mesh=Mesh(vertices=v, faces=f), solid=None)
        s = collision_scene(None, robot=tp.robot_plan.robot, tool=tp.robot_plan.tool, plan=finer,
                            part_pose=tp.robot_plan.joints.part_pose)
        t0 = time.perf_counter()
        got = check_samples(s, q, clearance)
        print(f"check, {len(f):7d} faces {time.perf_counter() - t0:8.3f} s  {got.evaluated} evaluated, smallest "
              f"{got.smallest.distance * 1e3:.3f} mm")
    print(f"ratio={check / timing:.3f} exact_ratio={check / exact:.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
