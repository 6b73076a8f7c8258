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
controller:
  type: braking_qp
braking:
  separation: capsules
humans:
  - file: data/humans/upper_limb_box_lift.c3d
    mapping: data/humans/upper_limb_box_lift.markers.yaml
    rpy_deg: [0.0, 0.0, 0.0]
    xyz: [0.10, -0.35, 0.0]
    hold_time: 0.1
