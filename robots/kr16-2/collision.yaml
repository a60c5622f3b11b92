# Collision capsules of the kr16-2, in the link frames of robots/kr16-2/robot.urdf (m).
# Fitted by robots/make_collision.py to the collision meshes of https://github.com/ros-industrial/kuka_experimental  branch melodic-devel
# (see ../shared/robot-reference/kuka_kr16_2/SOURCE.txt for the commit and licence): each link's
# mesh covered by one capsule, two where they are much smaller, or an oriented box (axes:
# its three unit axes, as columns) where that is smaller still; every vertex inside.
links:
  base:  # base_link.stl, 406 faces
    - {box: {center: [-0.0398, 0.0058, 0.1985], axes: [[-0.0000, -0.0000, -1.0000], [0.1757, -0.9844, -0.0000], [-0.9844, -0.1757, -0.0000]], size: [0.3969, 0.5377, 0.6545]}}
  link_1:  # link_1.stl, 604 faces
    - {box: {center: [0.0697, 0.0329, -0.0596], axes: [[0.0196, -0.0191, -0.9996], [0.7153, -0.6982, 0.0273], [-0.6985, -0.7156, -0.0000]], size: [0.4502, 0.6054, 0.6843]}}
  link_2:  # link_2.stl, 642 faces
    - {box: {center: [0.3404, -0.1776, -0.0151], axes: [[-0.0097, 1.0000, 0.0004], [0.0431, -0.0000, 0.9991], [0.9990, 0.0097, -0.0431]], size: [0.1976, 0.2193, 0.8630]}}
  link_3:  # link_3.stl, 440 faces
    - {box: {center: [0.0231, 0.0480, -0.0287], axes: [[-0.0000, 0.0000, 1.0000], [0.0000, 1.0000, -0.0000], [-1.0000, 0.0000, -0.0000]], size: [0.2875, 0.3300, 0.7589]}}
  link_4:  # link_4.stl, 628 faces
    - {a: [0.0255, 0.0165, -0.0088], b: [0.0244, 0.0030, 0.0275], radius: 0.0757}
    - {a: [-0.2373, -0.0014, 0.0010], b: [-0.2374, -0.0013, -0.0010], radius: 0.0873}
  link_5:  # link_5.stl, 304 faces
    - {box: {center: [0.0448, 0.0061, -0.0000], axes: [[0.0000, -0.0000, -1.0000], [-0.0000, -1.0000, 0.0000], [-1.0000, -0.0000, -0.0000]], size: [0.1200, 0.2002, 0.2070]}}
  link_6:  # link_6.stl, 308 faces
    - {box: {center: [0.1520, -0.0000, -0.0000], axes: [[-1.0000, -0.0000, -0.0000], [0.0000, 0.4257, -0.9048], [0.0000, -0.9048, -0.4257]], size: [0.0120, 0.0778, 0.0780]}}
