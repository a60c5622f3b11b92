# ABB IRB 120-3/0.58: limits beyond the URDF, and controller facts.
# Kinematics source: ros-industrial/abb_experimental, commit 20b9cf86ad274e4f98540b9c9efe59f94245d2d1, abb_irb120_support/urdf/irb120_3_58_macro.xacro (Apache-2.0; spec: ABB data sheet ROB0149EN_D, May 2012)
model: irb120
title: ABB IRB 120-3/0.58
vendor: ABB
dialect: rapid
euler: "RAPID: orientation as a unit quaternion [q1 scalar, q2, q3, q4]"
home_deg: [0, 0, 0, 0, 90, 0]
# rad/s^2, joints 1..6. Source: abb_irb120_moveit_config joint_limits.yaml of the same repository (MoveIt defaults: far below the controller's real accelerations)
acceleration: [0.87266, 0.87266, 0.87266, 1.11701, 1.11701, 1.46608]
# rad/s^3, joints 1..6. ASSUMPTION: no vendor publishes jerk limits; 10 x the acceleration limit
# per second (full acceleration built up in 0.1 s).
jerk: [8.7266, 8.7266, 8.7266, 11.1701, 11.1701, 14.6608]
