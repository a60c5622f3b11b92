"""Write tests/data/reference_fk.json: flange poses of the reference URDFs in
../shared/robot-reference computed with Pinocchio, so the FK tests run without ../shared.

Run from the repository root with ../shared present: python tests/make_reference_fk.py
"""

from __future__ import annotations

import json
import sys

import numpy as np

from conftest import REPO, SHARED

#: model -> (reference URDF, its frame, transform from our flange to that frame)
REFERENCES = {
    "rv-7frl": ("melfa_rv7frl/rv7frl.urdf", "rv7frl_hand_flange", np.eye(4)),
    "rv-4fr": ("melfa_rv4fr/rv4fr.urdf", "rv4fr_hand_flange", np.eye(4)),
    "kr6-r900-sixx": ("kuka_kr6r900sixx/kr6r900sixx.expanded.urdf", "flange", np.eye(4)),
    # the kr16_2.urdf has no 'flange' link: its tool0 is the flange turned +90° about y
    "kr16-2": ("kuka_kr16_2/kr16_2.urdf", "tool0",
               np.array([[0, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1]], float)),
    "irb120": ("abb_irb120/irb120_3_58.expanded.urdf", "tool0", np.eye(4)),
}


def reference_fk(model: str, q: np.ndarray) -> np.ndarray:
    """Poses of OUR flange computed from the reference URDF (N, 4, 4)."""
    import pinocchio as pin

    path, frame, flange_to_ref = REFERENCES[model]
    pm = pin.buildModelFromUrdf(str(SHARED / "robot-reference" / path))
    data = pm.createData()
    fid = pm.getFrameId(frame)
    out = np.empty((len(q), 4, 4))
    for i, qi in enumerate(q):
        pin.framesForwardKinematics(pm, data, qi)
        out[i] = data.oMf[fid].homogeneous @ np.linalg.inv(flange_to_ref)
    return out


def main() -> int:
    from postproc.robot.arm import load_robot

    table = {}
    for model in REFERENCES:
        robot = load_robot(model)
        rng = np.random.default_rng(12345)
        q = rng.uniform(robot.limits.lower, robot.limits.upper, (25, 6))
        table[model] = {"q": q.tolist(), "flange": reference_fk(model, q).tolist()}
    out = REPO / "tests" / "data" / "reference_fk.json"
    out.write_text(json.dumps({"source": "Pinocchio FK of ../shared/robot-reference URDFs",
                               "robots": table}, indent=0) + "\n")
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
