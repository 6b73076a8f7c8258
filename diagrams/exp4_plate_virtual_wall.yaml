# Seed 000 §V-D2, experiment 4 (Fig. 10): the EE reference is a hand-held plate's pose
# displaced 25 cm along its normal (the flange faces the plate), turned into q_r by
# inverse kinematics; a virtual wall keeps the robot out of the human's workspace
# (delta_w 0.01, zeta_w 0.10, kappa_w 150). The plate's path crosses the wall at ~4 s.
# Links as zero-radius segments (the paper's model).
# kappa_scale 0.1: the authors' code advanced q_v by rho*Delta*1 ms per 10 ms tick.
name: exp4_plate_virtual_wall
description: Seed 000 exp. 4 - follow a hand-held plate behind a virtual wall
duration: 10.0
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
  zeta_w: 0.10
  kappa_w: 150.0
  delta_s: 0.01
  zeta_s: 0.40
  kappa_s: 150.0
  delta_c: 0.01
  zeta_c: 0.40
  kappa_c: 150.0
plate:
  offset: 0.25
  waypoints:
    - {t: 0.0, xyz: [0.31, 0.0, 0.34], rpy_deg: [0, 0, -45]}
    - {t: 2.0, xyz: [0.45, 0.25, 0.30], rpy_deg: [0, 0, -45]}
    - {t: 4.0, xyz: [0.70, 0.10, 0.30], rpy_deg: [0, 0, -45]}
    - {t: 6.0, xyz: [0.42, -0.25, 0.40], rpy_deg: [10, 0, -30]}
    - {t: 8.0, xyz: [0.31, 0.0, 0.34], rpy_deg: [0, 0, -45]}
obstacles:
  walls:
    # The human's side of the table begins 0.55 m in front of the base.
    - {normal: [1.0, 0.0, 0.0], offset: 0.55}
