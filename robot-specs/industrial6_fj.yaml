# The flexible-joint twin of industrial6.yaml: the same bodies, gearboxes and
# motors, the bearing and bending rotations of axes 1-3 held rigid. Its
# feedforward (the flexible-joint feedforward of the comparison in
# experiments/industrial.yaml) is causal: a flexible-joint robot is flat.
# N = 6, M = 6.
#
# (from industrial6.yaml; its sources apply)
name: industrial6_fj
gravity: [0.0, 0.0, -9.81]
bodies:
  - name: base
    mass: 400.0
    com: [0.05, 0.0, 0.45]
    inertia: {xx: 60.0, yy: 60.0, zz: 40.0}
    length: [0.32, 0.0, 0.78]
    joint:
      - {axis: rz, kind: actuated, stiffness: 5.0e6, damping: 2.0e3, motor: {inertia: 400.0}}
  - name: lower_arm
    mass: 220.0
    com: [0.0, 0.0, 0.5]
    inertia: {xx: 25.0, yy: 25.0, zz: 3.0}
    length: [0.0, 0.0, 1.075]
    joint:
      - {axis: ry, kind: actuated, stiffness: 6.0e6, damping: 2.0e3, motor: {inertia: 450.0}}
  - name: upper_arm
    mass: 160.0
    com: [0.35, 0.0, 0.15]
    inertia: {xx: 3.0, yy: 20.0, zz: 20.0}
    length: [1.142, 0.0, 0.2]
    joint:
      - {axis: ry, kind: actuated, stiffness: 2.0e6, damping: 1.0e3, motor: {inertia: 150.0}}
  - name: wrist
    mass: 30.0
    com: [0.0, 0.0, 0.0]
    inertia: {xx: 0.4, yy: 0.5, zz: 0.5}
    length: [0.0, 0.0, 0.0]
    joint:
      - {axis: rx, kind: actuated, stiffness: 5.0e5, damping: 300.0, motor: {inertia: 40.0}}
  - name: wrist_pitch
    mass: 20.0
    com: [0.1, 0.0, 0.0]
    inertia: {xx: 0.2, yy: 0.3, zz: 0.3}
    length: [0.2, 0.0, 0.0]
    joint:
      - {axis: ry, kind: actuated, stiffness: 4.0e5, damping: 250.0, motor: {inertia: 35.0}}
  - name: flange
    mass: 200.0
    com: [0.25, 0.0, 0.0]
    inertia: {xx: 8.0, yy: 10.0, zz: 10.0}
    length: [0.35, 0.0, 0.0]
    joint:
      - {axis: rx, kind: actuated, stiffness: 2.0e5, damping: 150.0, motor: {inertia: 20.0}}
tool:
  body: flange
  outputs: [x, y, z, rx, ry, rz]
