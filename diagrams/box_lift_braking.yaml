# The real motion-capture trial of box_lift_erg_hold.yaml (pyomeca test data, Apache-2.0;
# diagrams/data/humans/README.md) beside the braking QP's task (seed 001). The person sits
# in front of the robot, inside its workspace circle, so the paper's 2D separation is 0
# and the robot holds still; the exact 3D mode (capsules) lets it work while the arm is
# away and brake as it comes near. `erg-drake check` fails on this run, on purpose kept:
# the forearm reaches the links at ~1.6 m/s while the robot still moves at ~0.9 rad/s,
# and the abrupt braking commands 1.27x the torque limit. With capsules, t_col = d_s/v_h
# counts only the human's speed, not the robot's own motion toward the human.
name: box_lift_braking
description: Braking QP while a real recorded arm (motion capture, box lift) works beside the robot
duration: 6.0
robot:
  payload: flange_mass_2p5kg
controller:
  type: braking_qp
braking:
  period: 0.001
  human_speed: 1.6
  acquisition_time: 0.03
  kp: [20, 20, 20, 40, 40, 40]
  k_reg: 5.0
  omega_reg: 1.0e-7
  separation: capsules
  trajectory: {length: 0.5, acceleration: 0.8, speed: 0.6, cyclic: true}
humans:
  - file: data/humans/upper_limb_box_lift.c3d
    mapping: box_lift
    rpy_deg: [0.0, 0.0, 0.0]
    xyz: [0.10, -0.35, 0.0]
    hold_time: 0.1
