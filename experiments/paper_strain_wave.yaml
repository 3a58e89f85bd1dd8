# The paper's Section IX example with strain-wave gearboxes
# (robot-specs/planar5dof_sw.yaml: soft near zero torque, stiffer beyond). The
# DAE feedforward uses that model; the flexible-joint feedforward keeps the
# paper's linear gearboxes (planar5dof_fj.yaml), as a model that ignores the
# gearbox characteristic would. Run with
#   cargo run --release -p flexdae -- demo --experiment experiments/paper_strain_wave.yaml --out out/paper_strain_wave
# Everything below as in paper.yaml.
# The simulation example of the paper's Section IX: the planar 5-DOF robot of
# Table I tracks a circle of radius 25 mm at 0.5 m/s and 15 m/s^2, under a
# diagonal PID on the motor angles, with the DAE feedforward (BDF order 1 as in
# the paper, and a higher order), the flexible-joint feedforward and PID alone,
# for tool-mass errors of 0 and +-10 kg and sample times of 0.5 and 1 ms.
# Paths are relative to this file.
robot: ../robot-specs/planar5dof_sw.yaml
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
