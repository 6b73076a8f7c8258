# Base of the random static-obstacle safety cases (tests/test_safety_sweep.py and the
# static-safety sweep): the paper's controller and ERG parameters (exp. 1, plus the wall
# parameters of exps. 2-3 and the sphere/cylinder parameters of exps. 5-6), every DSM term
# on, links as capsules with the model file's radii. Obstacles and references are drawn
# per case by erg_drake.sweep.random_cases.
# kappa_scale 0.1: the authors' code runs the ERG every 10 ms but advances q_v by ρΔ·1 ms,
# so the printed κ were tuned for q̇_v = ρΔ/10. Here q_v is integrated over the true 10 ms
# period and every κ is scaled by 0.1 to reproduce that behaviour.
name: static_safety
description: base of the random static-obstacle cases
duration: 3.0
controller:
  type: erg
erg:
  kappa_scale: 0.1
