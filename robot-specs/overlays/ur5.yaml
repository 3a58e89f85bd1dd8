# Elasticity overlay of the UR5 (example-robot-data's ur_description/urdf/ur5_robot.urdf):
# `flexdae import-urdf ur5_robot.urdf --elasticity robot-specs/overlays/ur5.yaml --out robot-specs/ur5.yaml`
# (`make import-ur5`). The URDF gives the links and joint frames; this file the drives.
#
# Each joint is a strain-wave (Harmonic Drive) gearbox, whose stiffness is
# low near zero torque and rises beyond (the soft-then-stiff law). Values of
# the gearbox sizes such an arm carries, from the Harmonic Drive CSF/CSG
# catalogue: size 32 on the base, shoulder and elbow (K1 = 5.4e4 N m/rad below
# T1 = 29 N m, K3 = 1.2e5 beyond), size 17 on the wrists (K1 = 6.7e3 N m/rad
# below T1 = 3.9 N m, K3 = 1.1e4 beyond); transition w = T1 / K1. Motor
# inertias arm side, rotor inertia times the gear ratio 101 squared (7e-5 and
# 1.3e-5 kg m^2 rotors); damping of a few per cent of critical. Motor limits
# come from the URDF's <limit effort velocity>. Representative, not identified.
name: ur5
gravity: [0.0, 0.0, -9.81]
joints:
  shoulder_pan_joint:
    actuated: {stiffness: {low: 5.4e4, high: 1.2e5, transition: 5.4e-4}, damping: 40.0, motor: {inertia: 0.71}}
  shoulder_lift_joint:
    actuated: {stiffness: {low: 5.4e4, high: 1.2e5, transition: 5.4e-4}, damping: 40.0, motor: {inertia: 0.71}}
  elbow_joint:
    actuated: {stiffness: {low: 5.4e4, high: 1.2e5, transition: 5.4e-4}, damping: 30.0, motor: {inertia: 0.71}}
  wrist_1_joint:
    actuated: {stiffness: {low: 6.7e3, high: 1.1e4, transition: 5.8e-4}, damping: 5.0, motor: {inertia: 0.13}}
  wrist_2_joint:
    actuated: {stiffness: {low: 6.7e3, high: 1.1e4, transition: 5.8e-4}, damping: 5.0, motor: {inertia: 0.13}}
  wrist_3_joint:
    actuated: {stiffness: {low: 6.7e3, high: 1.1e4, transition: 5.8e-4}, damping: 5.0, motor: {inertia: 0.13}}
tool:
  link: tool0
  offset: [0.0, 0.0, 0.1]             # a 100 mm tool on the flange, along tool0's z
  # the outputs' frame: tool0 turned half about x, so that the tool pointing
  # down reads roll 0 rather than +-pi (where roll wraps)
  orientation: [3.141592653589793, 0.0, 0.0]
  outputs: [x, y, z, rx, ry, rz]
