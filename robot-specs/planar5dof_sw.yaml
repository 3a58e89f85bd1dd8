# The paper's planar 5-DOF robot (planar5dof.yaml) with gearboxes as
# strain-wave gears have them: soft near zero torque, stiffer beyond,
# tau = high d - (high - low) w tanh(d / w). The slope is 4.0e4 N m/rad at zero
# deflection and 1.2e5 well beyond w = 5 mrad (about 400 N m), the ratio of
# about 1 : 3 between the low-torque and the rated stiffness that strain-wave
# gear catalogues give (their K1 and K3); at the demo's 5 kN m the deflection
# is about the linear 1.0e5 gearbox's. Everything else as in the paper.
name: planar5dof_sw
gravity: [0.0, 0.0, 0.0]
bodies:
  - name: rb1
    mass: 100.0
    com: [0.5, 0.0, 0.0]
    inertia: {yy: 5.0}
    length: [1.0, 0.0, 0.0]
    joint:
      - {axis: ry, kind: actuated, stiffness: {low: 4.0e4, high: 1.2e5, transition: 0.005}, damping: 50.0, motor: {inertia: 100.0}}
  - name: rb2
    mass: 100.0
    com: [0.5, 0.0, 0.0]
    inertia: {yy: 5.0}
    length: [1.0, 0.0, 0.0]
    joint:
      - {axis: ry, kind: actuated, stiffness: {low: 4.0e4, high: 1.2e5, transition: 0.005}, damping: 50.0, motor: {inertia: 100.0}}
  - name: rb3
    mass: 200.0
    com: [0.1, 0.0, 0.0]
    inertia: {yy: 50.0}
    length: [0.2, 0.0, 0.0]
    joint:
      - {axis: ry, kind: elastic, stiffness: 1.0e5, damping: 50.0}
tool:
  body: rb3
  offset: [0.2, 0.0, 0.0]
  outputs: [x, z]
