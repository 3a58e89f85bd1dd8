# The Franka Emika Panda of example-robot-data (panda_description/urdf/panda.urdf)
# as six motors and a passive seventh joint, the fingers locked half open:
# the URDF import test's second robot (python/tests/test_urdf_import.py).
# Representative gearbox values (strain-wave gears of this arm's size).
joints:
  panda_joint1: {actuated: {stiffness: 2.0e4, damping: 20.0, motor: {inertia: 0.6}}}
  panda_joint2: {actuated: {stiffness: 2.0e4, damping: 20.0, motor: {inertia: 0.6}}}
  panda_joint3: {actuated: {stiffness: 2.0e4, damping: 20.0, motor: {inertia: 0.6}}}
  panda_joint4: {actuated: {stiffness: 2.0e4, damping: 20.0, motor: {inertia: 0.6}}}
  panda_joint5: {actuated: {stiffness: 5.0e3, damping: 5.0, motor: {inertia: 0.15}}}
  panda_joint6: {actuated: {stiffness: 5.0e3, damping: 5.0, motor: {inertia: 0.15}}}
  panda_joint7: {passive: {stiffness: 50.0, damping: 0.5}}
  panda_finger_joint1: {locked: 0.02}
  panda_finger_joint2: {locked: 0.02}
tool:
  link: panda_hand_tcp
  outputs: [x, y, z, rx, ry, rz]
