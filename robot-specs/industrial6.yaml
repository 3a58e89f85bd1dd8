# A 6-axis industrial robot of the IRB 6600 class: about 2.55 m reach and a
# 200 kg payload. Motor axes z, y, y, x, y, x. Axes 1-3 each have their
# gearbox spring plus two elastic rotations across it (bearing tilt and arm
# bending, as in the "extended flexible joint" models); the wrist axes have
# their gearboxes only, and the payload sits rigidly on the flange.
# N = 12 arm DOFs, M = 6 motors, outputs: the tool pose.
#
# Sources of the data (representative values, not identified ones):
# - geometry, reach and payload: ABB IRB 6600-225/2.55 product specification
#   (axis 2 at 0.32 m out and 0.78 m up, lower arm 1.075 m, upper arm 1.142 m
#   with a 0.2 m offset, wrist to flange 0.2 m);
# - masses and inertias: of that size (base 400 kg, lower arm 220 kg, upper
#   arm with the wrist motors 160 kg, wrist 30 + 20 kg);
# - gearbox stiffness 2-6 MN m/rad on axes 1-3 and 0.2-0.5 MN m/rad on the
#   wrist, bearing and bending stiffness 1-10 times the gearbox's, motor
#   inertias arm side (rotor inertia times the gear ratio squared) and damping
#   ratios of a few per cent: the ranges identified for robots of this class in
#   S. Moberg, "Modeling and Control of Flexible Manipulators", PhD thesis,
#   Linkoping University, 2010, and M. Ostring, S. Gunnarsson, M. Norrlof,
#   "Closed-loop identification of an industrial robot containing
#   flexibilities", Control Engineering Practice 11 (2003).
name: industrial6
gravity: [0.0, 0.0, -9.81]
bodies:
  - name: base
    mass: 400.0
    com: [0.05, 0.0, 0.45]
    inertia: {xx: 60.0, yy: 60.0, zz: 40.0}
    length: [0.32, 0.0, 0.78]
    joint:
      - {axis: rz, kind: actuated, stiffness: 5.0e6, damping: 2.0e3, motor: {inertia: 400.0}}
      - {axis: rx, kind: elastic, stiffness: 3.0e7, damping: 6.0e3}
      - {axis: ry, kind: elastic, stiffness: 3.0e7, damping: 6.0e3}
  - name: lower_arm
    mass: 220.0
    com: [0.0, 0.0, 0.5]
    inertia: {xx: 25.0, yy: 25.0, zz: 3.0}
    length: [0.0, 0.0, 1.075]
    joint:
      - {axis: ry, kind: actuated, stiffness: 6.0e6, damping: 2.0e3, motor: {inertia: 450.0}}
      - {axis: rx, kind: elastic, stiffness: 2.0e7, damping: 4.0e3}
      - {axis: rz, kind: elastic, stiffness: 6.0e6, damping: 4.0e3}
  - name: upper_arm
    mass: 160.0
    com: [0.35, 0.0, 0.15]
    inertia: {xx: 3.0, yy: 20.0, zz: 20.0}
    length: [1.142, 0.0, 0.2]
    joint:
      - {axis: ry, kind: actuated, stiffness: 2.0e6, damping: 1.0e3, motor: {inertia: 150.0}}
      - {axis: rz, kind: elastic, stiffness: 4.0e6, damping: 3.0e3}
      - {axis: rx, kind: elastic, stiffness: 1.0e7, damping: 2.0e3}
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
