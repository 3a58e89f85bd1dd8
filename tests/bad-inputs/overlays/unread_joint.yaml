base: pedestal
# The elasticity overlay of oddities.urdf: three motors, an elastic DOF added
# to the pitch joint, the cable reel locked.
joints:
  yaw:
    actuated: {stiffness: 2.0e4, damping: 10.0, motor: {inertia: 0.5}}
  pitch:
    actuated: {stiffness: {k1: 1.5e4, k3: 1.0e6}, damping: 8.0, motor: {inertia: 0.4, torque_limit: 250.0}}
    elastic:
      - {axis: rx, stiffness: 8.0e4, damping: 5.0}
  extend:
    actuated: {stiffness: 3.0e5, damping: 40.0, motor: {inertia: 2.0}}
  cable_reel: {locked: 0.7}
  mount: {elastic: [{axis: rx, stiffness: 1.0e5, damping: 1.0}]}
tool:
  link: flange
  offset: [0.0, 0.0, 0.05]
  outputs: [x, y, z]
