# Obstacle-sensing study base (diagrams/sweeps/robustness_sensing.yaml): exp. 5's robot,
# ERG and human parameters, but the robot is sent toward the space a human arm moves
# into. The person stands in front of the robot and reaches 0.35 m toward it from
# t = 0.5 s and holds; the reference (flange at about (0.60, -0.15, 0.47) m, where the
# forearm ends up) comes at t = 0.3 s. With perfect sensing the ERG stops short of the
# arm; with old obstacle data it may not.
name: sensing_reach
description: the robot reaches toward where a human arm moves
duration: 5.0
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
      - {t_start: 0.5, direction: [-1.0, 0.0, 0.0], distance: 0.35, speed: 2.0, hold: 20.0}
references:
  - {t: 0.3, q: [-0.25, 0.2, 0.0, -1.7, 0.0, 1.9, 0.785]}
