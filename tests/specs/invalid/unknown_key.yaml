# expect: bodies[0].colour: unknown key (allowed: name, mass, com, inertia, length, joint, orientation)
name: planar5dof
gravity: [0.0, 0.0, 0.0]
bodies:
  - name: rb1
    mass: 100.0
    colour: red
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
