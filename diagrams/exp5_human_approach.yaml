# Seed 000 §V-E1, experiment 5 (Figs. 11-12): the reference stays at the initial
# configuration while a human's head (sphere, r = 0.10 m) and arm (cylinders, r = 0.05 m)
# approach and retreat; sphere/cylinder parameters delta 0.01, zeta 0.40, kappa 150.
# A scripted person stands in front of the robot with the right arm reaching toward it:
# a slow approach the robot can evade, then a 2.0 m/s one it cannot (the paper's ~21 s
# and ~28 s events). Links as zero-radius segments (the paper's model).
# kappa_scale 0.1: the authors' code advanced q_v by rho*Delta*1 ms per 10 ms tick.
name: exp5_human_approach
description: Seed 000 exp. 5 - the robot holds q0 while a human arm and head approach and retreat
duration: 16.0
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
  - standing:
      shoulder: [1.35, -0.15, 0.55]
      facing: [-1.0, 0.0, 0.0]
    approaches:
      - {t_start: 1.0, direction: [-1.0, 0.0, 0.0], distance: 0.45, speed: 0.4, hold: 2.0}
      - {t_start: 7.5, direction: [-1.0, 0.0, 0.0], distance: 0.50, speed: 2.0, hold: 1.5, retreat_speed: 0.5}
