# Seed 000 §V-D1, experiment 2 (Figs. 6-7): wall avoided by the navigation field alone.
# Paper parameters; links as zero-radius segments (the paper's model).
# kappa_scale 0.1: the authors' code runs the ERG every 10 ms but advances q_v by
# ρΔ·1 ms, so the printed κ were tuned for q̇_v = ρΔ/10. Here q_v is integrated over the
# true 10 ms period and every κ is scaled by 0.1 to reproduce that behaviour.
name: exp2_wall_without_dsm
description: Seed 000 exp. 2 - wall in the navigation field only (no wall DSM)
duration: 8.0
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
  terms:
    ee_speed: false      # left out in exps. 2-3 (paper §V-D1)
    wall: false          # exp. 2: the wall acts only through the navigation field
obstacles:
  walls:
    # c = [cos 310°, sin 310°, 0], d = 0.55 m (paper §V-D)
    - {normal: [0.6427876096865393, -0.7660444431189781, 0.0], offset: 0.55}
references:
  - {t: 0.5, q: [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]}
  # steady-state inadmissible: would put the end effector behind the wall
  - {t: 3.5, q: [0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85]}
