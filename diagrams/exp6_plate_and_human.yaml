# Seed 000 §V-E2, experiment 6 (Figs. 1, 13): the robot follows the hand-held plate (25 cm
# offset, IK) while a human's arm and head come between it and its reference; sphere and
# cylinder parameters delta 0.01, zeta 0.40, kappa 150. Links as zero-radius segments.
# kappa_scale 0.1: the authors' code advanced q_v by rho*Delta*1 ms per 10 ms tick.
name: exp6_plate_and_human
description: Seed 000 exp. 6 - follow the plate while avoiding the arm and head
duration: 12.0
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
plate:
  offset: 0.25
  waypoints:
    - {t: 0.0, xyz: [0.31, 0.0, 0.34], rpy_deg: [0, 0, -45]}
    - {t: 2.0, xyz: [0.45, 0.25, 0.30], rpy_deg: [0, 0, -45]}
    - {t: 4.0, xyz: [0.70, 0.10, 0.30], rpy_deg: [0, 0, -45]}
    - {t: 6.0, xyz: [0.42, -0.25, 0.40], rpy_deg: [10, 0, -30]}
    - {t: 8.0, xyz: [0.31, 0.0, 0.34], rpy_deg: [0, 0, -45]}
humans:
  - standing:
      shoulder: [1.35, -0.15, 0.55]
      facing: [-1.0, 0.0, 0.0]
    approaches:
      - {t_start: 2.5, direction: [-1.0, 0.0, 0.0], distance: 0.45, speed: 0.5, hold: 2.0}
