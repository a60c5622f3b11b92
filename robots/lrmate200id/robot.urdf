<?xml version="1.0"?>
<!-- FANUC LR Mate 200iD: kinematics, joint position and velocity limits, no meshes.
     Numbers from ros-industrial/fanuc, commit 8fee5e30e535378758ace26dfdffb8ab0403e23c (2023-01-24), fanuc_lrmate200id_support/urdf/lrmate200id_macro.xacro (BSD).
     The base frame is the controller's World frame (ROS-Industrial's "base": on the J1 axis at
     the height of J2, 330 mm above the mounting face). The frame "flange" is the faceplate
     (ROS-Industrial's tool0: z out of the flange), the frame the controller's tool frames refer to.
     Joint values are the description's: its J3 is measured from J2 (the controller shows J3
     from the horizontal, J3 + J2: check), so a program carries no joint values but home.
     Written for scanpost; acceleration and jerk limits are in limits.yaml beside this file. -->
<robot name="lrmate200id">
  <link name="base"/>
  <link name="link_1"/>
  <joint name="joint_1" type="revolute">
    <parent link="base"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="7.853982" effort="0"/>
  </joint>
  <link name="link_2"/>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.745329" upper="2.530727" velocity="6.632251" effort="0"/>
  </joint>
  <link name="link_3"/>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.33" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.221730" upper="3.577925" velocity="9.075712" effort="0"/>
  </joint>
  <link name="link_4"/>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.316126" upper="3.316126" velocity="9.599311" effort="0"/>
  </joint>
  <link name="link_5"/>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.335 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.181662" upper="2.181662" velocity="9.512044" effort="0"/>
  </joint>
  <link name="link_6"/>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.283185" upper="6.283185" velocity="17.453293" effort="0"/>
  </joint>
  <link name="flange"/>
  <joint name="link_6-flange" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="3.141592653589793 -1.5707963267948966 0"/>
  </joint>
</robot>
