# Base of the random static-obstacle safety cases (tests/test_safety_sweep.py and the
# static-safety sweep): the paper's controller and ERG parameters (exp. 1, plus the wall
# parameters of exps. 2-3 and the sphere/cylinder parameters of exps. 5-6), every DSM term
# on, links as capsules with the model file's radii. Obstacles and references are drawn
# per case by erg_drake.random_cases.
name: static_safety
description: base of the random static-obstacle cases
duration: 3.0
robot:
  payload: flange_mass_2p5kg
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
