# FANUC LR Mate 200iD: limits beyond the URDF, and controller facts.
# Kinematics source: ros-industrial/fanuc, commit 8fee5e30e535378758ace26dfdffb8ab0403e23c (2023-01-24), fanuc_lrmate200id_support/urdf/lrmate200id_macro.xacro (BSD; FANUC's LR Mate 200iD data: reach 717 mm)
model: lrmate200id
title: FANUC LR Mate 200iD
vendor: FANUC
dialect: tp
euler: "FANUC (W, P, R): R = Rz(R) * Ry(P) * Rx(W), rotations about the fixed X, Y, Z"
home_deg: [0, 0, 0, 0, -90, 0]
# rad/s^2, joints 1..6. Source: moveit_cfgs/fanuc_lrmate200id_moveit_config/config/joint_limits.yaml of the same repository (MoveIt defaults, a fifth of the velocity limits: far below the controller's real accelerations)
acceleration: [1.57, 1.326, 1.816, 1.92, 1.902, 3.49]
# rad/s^3, joints 1..6. ASSUMPTION: no vendor publishes jerk limits; 10 x the acceleration limit
# per second (full acceleration built up in 0.1 s).
jerk: [15.7, 13.26, 18.16, 19.2, 19.02, 34.9]
