# The simulation example of the paper's Section IX: the planar 5-DOF robot of
# Table I tracks a circle of radius 25 mm at 0.5 m/s and 15 m/s^2, under a
# diagonal PID on the motor angles, with the DAE feedforward (BDF order 1 as in
# the paper, and a higher order), the flexible-joint feedforward and PID alone,
# for tool-mass errors of 0 and +-10 kg and sample times of 0.5 and 1 ms.
# Paths are relative to this file.
robot: ../robot-specs/planar5dof.yaml
flexible_joint_robot: ../robot-specs/planar5dof_fj.yaml
tool_mass_parameter: rb3.mass
# q_a near the start (Section III-B: q_y1 = 0, q_y2 = 0.3, q_y3 = 0); the rest
# state at the path's start point is solved from it.
initial_configuration: [0.0, 0.3, 0.0]
path:
  radius: 0.025
  speed: 0.5
  acceleration: 15.0
  # Each S-curve of the path acceleration takes V/A = 1/30 s, the longest that
  # still reaches 15 m/s^2 at 0.5 m/s: the lowest snap the paper's limits allow.
  ramp_time: 0.0333333333333333
  turns: 1.0
  toward_centre: [-1.0, 0.0, 0.0]
  heading: [0.0, 0.0, 1.0]
settle_time: 0.1
sample_times: [0.0005, 0.001]
tool_mass_deltas: [0.0, -10.0, 10.0]
best_order: 4
holds:
  dae_bdf1: sample       # the paper's: each sample's torque held over its interval
  dae_best: corrected    # impulse averages with the h^2/12 correction (needs 3 samples of preview)
  fjffw: sample
pid:
  bandwidth: 20.0        # rad/s: three closed-loop poles at -20 rad/s on each motor inertia
points_per_sample: 4
paper:
  - {method: dae-bdf1, h: 0.0005, case: nominal, max_path_error_mm: 0.32}
  - {method: dae-bdf1, h: 0.0005, case: load, max_path_error_mm: 1.39}
  - {method: dae-bdf1, h: 0.001, case: nominal, max_path_error_mm: 0.64}
  - {method: fjffw, h: 0.0005, case: nominal, max_path_error_mm: 1.74}
  - {method: fjffw, h: 0.0005, case: load, max_path_error_mm: 2.82}
# Payload identification for the tool-mass error cases: before the
# feedforward, the motors swing the real robot (the plant, its tool 10 kg
# off) through 0.2 rad at 0.75 and 1.1 Hz for 4 s under the motor PID; the
# controller measures the torques (with white noise of 1 % of each motor's
# peak) and the motor positions (a 20-bit encoder behind a gear ratio of
# 100), identifies the tool mass and computes the feedforward with it
# (methods dae-bdf1-identified and dae-bdf4-identified).
identification:
  amplitude: 0.2
  frequencies: [0.75, 1.1]
  duration: 4.0
  torque_noise: 0.01
  encoder_resolution: 5.992e-8
  seed: 1
