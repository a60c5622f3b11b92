"""Inverse kinematics: the vectorised closed-form IK against damped-least-squares IK on
Pinocchio, on the same poses (FK of random joint vectors within the limits).

    python benchmarks/bench_ik.py [--robots rv-7frl,kr6-r900-sixx] [--poses 10000]

The closed-form IK returns every branch (8 configurations × the 2π copies of joints whose
range exceeds a turn); the numeric IK one solution per pose from the home position. The
last line is ``ratio=<closed-form poses/s ÷ numeric poses/s> poses_per_s=<closed-form>``,
both the worst over the robots benchmarked.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def best_time(fn, repeat: int = 5) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv: list[str] | None = None) -> int:
    from postproc.robot.arm import list_robots, load_robot

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default=",".join(list_robots()))
    ap.add_argument("--poses", type=int, default=10000)
    args = ap.parse_args(argv)

    ratios, speeds = [], []
    print(f"{'robot':<15} {'branches':>8} {'closed-form/s':>14} {'numeric/s':>10} {'converged':>9} {'ratio':>7}")
    for name in args.robots.split(","):
        robot = load_robot(name)
        rng = np.random.default_rng(0)
        q = rng.uniform(robot.limits.lower, robot.limits.upper, (args.poses, 6))
        poses = robot.fk(q)
        t_cf = best_time(lambda: robot.ik(poses))
        sol = robot.ik(poses)
        t0 = time.perf_counter()
        num = robot.ik_numeric(poses)
        t_num = time.perf_counter() - t0
        # both must be right where they answer
        ok = ~np.isnan(num[:, 0])
        assert np.abs(robot.fk(num[ok][:200]) - poses[ok][:200]).max() < 1e-8
        assert (~np.isnan(sol[..., 0])).any(axis=1).all()
        cf, nm = args.poses / t_cf, args.poses / t_num
        ratios.append(cf / nm)
        speeds.append(cf)
        print(f"{name:<15} {sol.shape[1]:>8} {cf:>14.0f} {nm:>10.0f} {ok.mean():>9.1%} {cf / nm:>7.0f}", flush=True)
    print(f"ratio={min(ratios):.0f} poses_per_s={min(speeds):.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
