# The flexible-joint twin of planar5dof (paper Section IX, FJFFW): the same
# bodies, with body 3 welded rigidly to body 2 (its elastic DOF regarded as
# rigid). N = M = 2: a flexible-joint robot.
#
# Stiffnesses "include k3 in the best possible way" for this path: the loads
# that matter are the inertial forces on the tool body (200 kg; the circle
# hardly turns it, so its 50 kg m^2 see little), so k1' and k2' make the FJ
# model's compliance from a force at the tool body's centre of mass to the
# tool point equal to the full model's, at the start configuration
# q = (0, 0.3, 0). Joint 2, joint 3, that centre and the tool lie on one line
# there, so the match is exact (a least-squares fit of the 2x2 compliance gives
# the same values):
#   k1' = k1,  1/k2' = 1/k2 + (l3c l3t) / (l2c' l2t') / k3
#            = 1/1e5 + (0.1 * 0.2) / (1.1 * 1.2) / 1e5   ->   k2' = 98507.46
# (l3c, l3t: joint 3 to the centre of mass and to the tool; l2c', l2t': joint 2
# to the same points.) Dampers combine the same way: d2' = 49.2537.
# tests/fjffw_stiffness.rs recomputes these from planar5dof.
name: planar5dof_fj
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
      - {axis: ry, kind: actuated, stiffness: 98507.46268656716, damping: 49.25373134328358, motor: {inertia: 100.0}}
  - name: rb3
    mass: 200.0
    com: [0.1, 0.0, 0.0]
    inertia: {yy: 50.0}
    length: [0.2, 0.0, 0.0]
    joint: []
tool:
  body: rb3
  offset: [0.2, 0.0, 0.0]
  outputs: [x, z]
