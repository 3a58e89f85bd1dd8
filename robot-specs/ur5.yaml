# Imported by `flexdae import-urdf` from ur5_robot.urdf (robot 'ur5')
# with the elasticity overlay ur5.yaml. Regenerate rather than edit.
# Each body is a URDF link in its URDF frame (turned where its joint axis is
# not +x, +y or +z); `orientation` is the joint origin's rpy.
name: ur5
gravity: [0.0, 0.0, -9.81]
bodies:
  - name: world  # URDF link world, the base (fixed to the ground)
    mass: 0.0
    com: [0.0, 0.0, 0.0]
    inertia: {}
    length: [0.0, 0.0, 0.0]
    joint: []
  - name: base_link  # URDF link base_link, joint world_joint (fixed)
    mass: 4.0
    com: [0.0, 0.0, 0.0]
    inertia: {xx: 0.00443333156, yy: 0.00443333156, zz: 0.0072}
    length: [0.0, 0.0, 0.089159]
    joint: []
  - name: shoulder_link  # URDF link shoulder_link, joint shoulder_pan_joint (revolute)
    mass: 3.7
    com: [0.0, 0.0, 0.0]
    inertia: {xx: 0.010267495893, yy: 0.010267495893, zz: 0.00666}
    length: [0.0, 0.13585, 0.0]
    joint:
      - {axis: rz, kind: actuated, stiffness: {low: 54000.0, high: 120000.0, transition: 0.00054}, damping: 40.0, motor: {inertia: 0.71, torque_limit: 150.0, speed_limit: 3.15}}
  - name: upper_arm_link  # URDF link upper_arm_link, joint shoulder_lift_joint (revolute)
    mass: 8.393
    com: [0.0, 0.0, 0.28]
    inertia: {xx: 0.22689067591, yy: 0.22689067591, zz: 0.0151074}
    orientation: [0.0, 1.57079632679, 0.0]
    length: [0.0, -0.1197, 0.425]
    joint:
      - {axis: ry, kind: actuated, stiffness: {low: 54000.0, high: 120000.0, transition: 0.00054}, damping: 40.0, motor: {inertia: 0.71, torque_limit: 150.0, speed_limit: 3.15}}
  - name: forearm_link  # URDF link forearm_link, joint elbow_joint (revolute)
    mass: 2.275
    com: [0.0, 0.0, 0.25]
    inertia: {xx: 0.049443313556, yy: 0.049443313556, zz: 0.004095}
    length: [0.0, 0.0, 0.39225]
    joint:
      - {axis: ry, kind: actuated, stiffness: {low: 54000.0, high: 120000.0, transition: 0.00054}, damping: 30.0, motor: {inertia: 0.71, torque_limit: 150.0, speed_limit: 3.15}}
  - name: wrist_1_link  # URDF link wrist_1_link, joint wrist_1_joint (revolute)
    mass: 1.219
    com: [0.0, 0.0, 0.0]
    inertia: {xx: 0.111172755531, yy: 0.111172755531, zz: 0.21942}
    orientation: [0.0, 1.57079632679, 0.0]
    length: [0.0, 0.093, 0.0]
    joint:
      - {axis: ry, kind: actuated, stiffness: {low: 6700.0, high: 11000.0, transition: 0.00058}, damping: 5.0, motor: {inertia: 0.13, torque_limit: 28.0, speed_limit: 3.2}}
  - name: wrist_2_link  # URDF link wrist_2_link, joint wrist_2_joint (revolute)
    mass: 1.219
    com: [0.0, 0.0, 0.0]
    inertia: {xx: 0.111172755531, yy: 0.111172755531, zz: 0.21942}
    length: [0.0, 0.0, 0.09465]
    joint:
      - {axis: rz, kind: actuated, stiffness: {low: 6700.0, high: 11000.0, transition: 0.00058}, damping: 5.0, motor: {inertia: 0.13, torque_limit: 28.0, speed_limit: 3.2}}
  - name: wrist_3_link  # URDF link wrist_3_link, joint wrist_3_joint (revolute)
    mass: 0.1879
    com: [0.0, 0.0, 0.0]
    inertia: {xx: 0.0171364731454, yy: 0.0171364731454, zz: 0.033822}
    length: [0.0, 0.0823, 0.0]
    joint:
      - {axis: ry, kind: actuated, stiffness: {low: 6700.0, high: 11000.0, transition: 0.00058}, damping: 5.0, motor: {inertia: 0.13, torque_limit: 28.0, speed_limit: 3.2}}
  - name: tool0  # URDF link tool0, joint wrist_3_link-tool0_fixed_joint (fixed)
    mass: 0.0
    com: [0.0, 0.0, 0.0]
    inertia: {}
    orientation: [-1.57079632679, 0.0, 0.0]
    length: [0.0, 0.0, 0.1]
    joint: []
  - name: tool_frame  # the outputs' frame: link tool0's URDF frame, turned by tool.orientation if given
    mass: 0.0
    com: [0.0, 0.0, 0.0]
    inertia: {}
    orientation: [3.141592653589793, 0.0, 0.0]
    length: [0.0, 0.0, 0.0]
    joint: []
tool:
  body: tool_frame
  offset: [0.0, 0.0, 0.0]
  outputs: [x, y, z, rx, ry, rz]
