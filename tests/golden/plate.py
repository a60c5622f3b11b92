# scanpost 0.1.0
# part: plate.stl
# scanner: Kreon Zephyr II, laser width 77 mm, standoff 60 mm, pass interval 65.450 mm, isovscan
# robot: KUKA KR 6 R900 sixx (KR AGILUS) (kr6-r900-sixx)
# scan speed 30 mm/s, estimated cycle time 11.3 s
"""Builds the scan program in the open RoboDK station: run it from RoboDK (Program > Run
Python script) with the robot in the station. Poses are mm and degrees."""

from robodk.robolink import ITEM_TYPE_ROBOT, Robolink
from robodk.robomath import Mat

PROGRAM_NAME = 'plate'
PART_FILE = 'plate.stl'
TOOL = [[0.0, 0.0, 1.0, 160.0], [0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]  # flange -> scanner TCP, 4x4, mm
HOME = [0.0, -90.0, 90.0, 0.0, 90.0, 0.0]  # joints, deg: a joint target
# payload: Kreon Zephyr II, 0.500 kg, centre of gravity X 55.00, Y 0.00, Z 0.00 mm on the flange:
# set it in the robot controller's tool data (robolink has no payload instruction for programs)
# pose rows (4x4, mm, robot base frame) and joints (deg) of each target
TARGETS = [([[0.0, 1.0, 0.0, 448.0], [1.0, 0.0, 0.0, -52.725], [0.0, 0.0, -1.0, 250.0], [0.0, 0.0, 0.0, 1.0]], [6.712248, -68.370915, 125.322979, -0.0, 33.047935, -83.287752]), ([[0.0, 1.0, 0.0, 448.0], [1.0, 0.0, 0.0, -52.725], [0.0, 0.0, -1.0, 200.0], [0.0, 0.0, 0.0, 1.0]], [6.712248, -62.284823, 126.457368, -0.0, 25.827455, -83.287752]), ([[0.0, 1.0, 0.0, 450.0], [1.0, 0.0, 0.0, -52.725], [0.0, 0.0, -1.0, 200.0], [0.0, 0.0, 0.0, 1.0]], [6.682687, -62.135132, 126.159945, -0.0, 25.975187, -83.317313]), ([[0.0, 1.0, 0.0, 570.0], [1.0, 0.0, 0.0, -52.725], [0.0, 0.0, -1.0, 200.0], [0.0, 0.0, 0.0, 1.0]], [5.284821, -52.723541, 107.318243, -0.0, 35.405299, -84.715179]), ([[0.0, 1.0, 0.0, 572.0], [1.0, 0.0, 0.0, -52.725], [0.0, 0.0, -1.0, 200.0], [0.0, 0.0, 0.0, 1.0]], [5.266447, -52.557632, 106.984127, -0.0, 35.573505, -84.733553]), ([[0.0, 1.0, 0.0, 572.0], [1.0, 0.0, 0.0, -52.725], [0.0, 0.0, -1.0, 250.0], [0.0, 0.0, 0.0, 1.0]], [5.266447, -57.248173, 105.99237, -0.0, 41.255803, -84.733553]), ([[0.0, 1.0, 0.0, 572.0], [1.0, 0.0, 0.0, 12.725], [0.0, 0.0, -1.0, 250.0], [0.0, 0.0, 0.0, 1.0]], [-1.274421, -57.458947, 106.373979, -0.0, 41.084967, -91.274421]), ([[0.0, 1.0, 0.0, 572.0], [1.0, 0.0, 0.0, 12.725], [0.0, 0.0, -1.0, 200.0], [0.0, 0.0, 0.0, 1.0]], [-1.274421, -52.747821, 107.367134, -0.0, 35.380688, -91.274421]), ([[0.0, 1.0, 0.0, 570.0], [1.0, 0.0, 0.0, 12.725], [0.0, 0.0, -1.0, 200.0], [0.0, 0.0, 0.0, 1.0]], [-1.278891, -52.91398, 107.701687, -0.0, 35.212292, -91.278891]), ([[0.0, 1.0, 0.0, 450.0], [1.0, 0.0, 0.0, 12.725], [0.0, 0.0, -1.0, 200.0], [0.0, 0.0, 0.0, 1.0]], [-1.619766, -62.353496, 126.593785, -0.0, 25.759711, -91.619766]), ([[0.0, 1.0, 0.0, 448.0], [1.0, 0.0, 0.0, 12.725], [0.0, 0.0, -1.0, 200.0], [0.0, 0.0, 0.0, 1.0]], [-1.626993, -62.503902, 126.892494, -0.0, 25.611408, -91.626993]), ([[0.0, 1.0, 0.0, 448.0], [1.0, 0.0, 0.0, 12.725], [0.0, 0.0, -1.0, 250.0], [0.0, 0.0, 0.0, 1.0]], [-1.626993, -68.632, 125.752878, -0.0, 32.879122, -91.626993])]
# (instruction, argument): movej/movel target index, speed mm/s, rounding mm (-1: exact
# stop), output (port, value)
STEPS = [('rounding', -1), ('home', None), ('movej', 0), ('movej', 1), ('rounding', 0.5), ('speed', 30.0), ('movel', 2), ('output', (1, 1)), ('movel', 3), ('rounding', -1), ('output', (1, 0)), ('movel', 4), ('movej', 5), ('movej', 6), ('movej', 7), ('rounding', 0.5), ('movel', 8), ('output', (1, 1)), ('movel', 9), ('rounding', -1), ('output', (1, 0)), ('movel', 10), ('movej', 11), ('home', None)]


def main():
    rdk = Robolink()
    robot = rdk.Item("", ITEM_TYPE_ROBOT)
    if not robot.Valid():
        raise SystemExit("no robot in the RoboDK station")
    frame = robot.Parent()
    prog = rdk.AddProgram(PROGRAM_NAME, robot)
    prog.setPoseTool(Mat(TOOL))
    home = rdk.AddTarget(f"{PROGRAM_NAME}_home", frame, robot)
    home.setAsJointTarget()
    home.setJoints(HOME)
    targets = []
    for i, (rows, joints) in enumerate(TARGETS):
        target = rdk.AddTarget(f"{PROGRAM_NAME}_T{i + 1}", frame, robot)
        target.setPose(Mat(rows))
        target.setJoints(joints)
        targets.append(target)
    for op, arg in STEPS:
        if op == "home":
            prog.MoveJ(home)
        elif op == "movej":
            prog.MoveJ(targets[arg])
        elif op == "movel":
            prog.MoveL(targets[arg])
        elif op == "speed":
            prog.setSpeed(arg)
        elif op == "rounding":
            prog.setRounding(arg)
        elif op == "output":
            prog.setDO(arg[0], arg[1])
    return prog


if __name__ == "__main__":
    main()
