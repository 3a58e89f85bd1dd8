# The planar 5-DOF elastic robot of the paper, Table I: three rigid bodies in the
# xz-plane, two actuated elastic joints and an unactuated elastic DOF at body 3.
# N = 3 arm DOFs, M = 2 motors; gravity is zero as in the paper.
name: planar5dof
gravity: [0.0, 0.0, 0.0]
bodies:
  - name: rb1
    mass: 100.0
    com: [0.5, 0.0, 0.0]
    inertia: {yy: 5.0}
    length: [1.0, 0.0, 0.0]
    joint:
      - {axis: ry, kind: actuated, stiffness: 1.0e5, damping: 50.0, motor: {inertia: 100.0}}
  - name: rb2
    mass: 100.0
    com: [0.5, 0.0, 0.0]
    inertia: {yy: 5.0}
    length: [1.0, 0.0, 0.0]
    joint:
      - {axis: ry, kind: actuated, stiffness: 1.0e5, damping: 50.0, motor: {inertia: 100.0}}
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
extra: &a [x, x, x, x, x, x, x, x, x, x]
x0: &a0 [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]
x1: &a1 [*a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0]
x2: &a2 [*a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1]
x3: &a3 [*a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2]
x4: &a4 [*a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3]
x5: &a5 [*a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4]
x6: &a6 [*a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5]
x7: &a7 [*a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6]
