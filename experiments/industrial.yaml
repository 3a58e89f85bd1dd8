# A non-minimum-phase industrial robot end to end: the 6-axis robot of the
# IRB 6600 class tracks a circle of radius 50 mm in a plane tilted 30 degrees
# about x, tool orientation held, at up to 0.5 m/s (a C^6 turn: path
# acceleration up to 2.3 m/s^2, as in dispensing), under a diagonal PID on the
# motor angles. Compared: the noncausal (offline) and the preview (controller)
# stable-inversion feedforward, the causal DAE feedforward, the flexible-joint
# feedforward (the twin without the bearing and bending rotations), and PID
# alone (with each reference point's static torques and motor positions), with
# the tool mass nominal and +-10 %. Paths are relative to this file.
robot: ../robot-specs/industrial6.yaml
flexible_joint_robot: ../robot-specs/industrial6_fj.yaml
tool_mass_parameter: flange.mass
# actuated axes at 0.3 rad, elastic DOFs at rest (their static deflection is solved)
initial_configuration: [0.3, 0.0, 0.0, 0.3, 0.0, 0.0, 0.3, 0.0, 0.0, 0.3, 0.3, 0.3]
# The turn is a polynomial step with six vanishing end derivatives, peaking at
# path.speed. The S-curve profile (jumps in snap, the paper's Fig. 6) would
# make the exact inverse ring at the 360 Hz unstable zeros at every jump, with
# +-10 kN m on axis 1: a torque no motor takes (leave `smoothness` out to see it).
smoothness: 6
path:
  radius: 0.05
  speed: 0.5
  acceleration: 5.0      # (the S-curve profile's, unused with smoothness)
  ramp_time: 0.1
  turns: 1.0
  toward_centre: [-1.0, 0.0, 0.0]
  heading: [0.0, 0.8660254037844386, 0.5]
h: 0.0005
order: 4
settle_time: 0.1
tool_mass_factors: [1.0, 0.9, 1.1]
pid:
  bandwidth: 20.0
points_per_sample: 2
