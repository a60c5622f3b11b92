"""The robot: models and kinematics (Pinocchio, OPW), the cell, branch choice and placement."""
