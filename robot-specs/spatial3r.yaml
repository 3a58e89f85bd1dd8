# A spatial three-axis elastic arm: the general model with elasticity in all
# directions. Base twist (actuated) on a foundation that tilts about x and y,
# a shoulder (actuated) whose link also bends out of plane and twists, an elbow
# (actuated) with a cubic gearbox spring and an axial translational compliance,
# and a tool flange welded rigidly to the forearm. N = 8 arm DOFs, M = 3 motors.
name: spatial3r
gravity: [0.0, 0.0, -9.81]
bodies:
  - name: column
    mass: 120.0
    com: [0.02, -0.01, 0.25]
    inertia: {xx: 8.0, yy: 7.5, zz: 3.0, xy: 0.2, xz: -0.1, yz: 0.05}
    length: [0.1, 0.0, 0.5]
    joint:
      - {axis: rz, kind: actuated, stiffness: 2.0e5, damping: 80.0, motor: {inertia: 60.0}}
      - {axis: rx, kind: elastic, stiffness: 5.0e5, damping: 120.0}
      - {axis: ry, kind: elastic, stiffness: 5.0e5, damping: 120.0}
  - name: upper_arm
    mass: 60.0
    com: [0.45, 0.02, 0.01]
    inertia: {xx: 0.6, yy: 5.0, zz: 5.1, xy: -0.05, xz: 0.02, yz: 0.01}
    length: [0.9, 0.0, 0.05]
    joint:
      - {axis: ry, kind: actuated, stiffness: 1.5e5, damping: 60.0, motor: {inertia: 50.0}}
      - {axis: rz, kind: elastic, stiffness: 3.0e5, damping: 40.0}
      - {axis: rx, kind: elastic, stiffness: 1.0e5, damping: 30.0}
  - name: forearm
    mass: 35.0
    com: [0.35, 0.0, -0.02]
    inertia: {xx: 0.3, yy: 2.0, zz: 2.1, xy: 0.01}
    length: [0.8, 0.0, 0.0]
    joint:
      - {axis: ry, kind: actuated, stiffness: {k1: 8.0e4, k3: 2.0e7}, damping: 40.0, motor: {inertia: 30.0}}
      - {axis: tz, kind: elastic, stiffness: 2.0e6, damping: 200.0}
  - name: flange
    mass: 15.0
    com: [0.08, 0.0, 0.0]
    inertia: {xx: 0.1, yy: 0.15, zz: 0.15}
    length: [0.15, 0.0, 0.0]
    joint: []
tool:
  body: flange
  outputs: [x, y, z]
