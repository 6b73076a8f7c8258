# A real motion-capture trial (diagrams/data/humans/README.md: pyomeca test data,
# Apache-2.0): a seated person's right arm lifting a box. Shoulder ACRO_tip, elbow and
# wrist the epicondyle and styloid midpoints, head 0.25 m above T1 along T10->T1. The
# capture is placed in front of the robot (translation only: the lab frame is z up) so
# the lower arm sweeps within reach of the flange. The robot holds seed 000's q0 with
# the exp. 5 parameters; links as zero-radius segments.
name: box_lift_erg_hold
description: ERG holding q0 while a real recorded arm (motion capture, box lift) sweeps through the workspace
duration: 7.0
robot:
  payload: flange_mass_2p5kg
  segment_radii: [0, 0, 0, 0, 0, 0, 0]
controller:
  type: erg
  kp: [120, 120, 120, 100, 50, 45, 15]
  kd: [8, 8, 8, 5, 2, 2, 1]
erg:
  period: 0.01
  kappa_scale: 0.1
  eta: 0.05
  prediction_dt: 0.002
  prediction_steps: 100
  e_term: 12.0
  kappa_tau: 9.0
  delta_q: 0.1
  zeta_q: 0.15
  kappa_q: 115.0
  kappa_qd: 70.0
  kappa_ee: 70.0
  kappa_e: 7.5
  delta_w: 0.01
  zeta_w: 0.25
  kappa_w: 100.0
  delta_s: 0.01
  zeta_s: 0.40
  kappa_s: 150.0
  delta_c: 0.01
  zeta_c: 0.40
  kappa_c: 150.0
humans:
  - file: data/humans/upper_limb_box_lift.c3d
    mapping: box_lift
    rpy_deg: [0.0, 0.0, 0.0]
    xyz: [0.10, -0.35, 0.0]
    hold_time: 0.1
