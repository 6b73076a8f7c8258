# Obstacle-sensing faults vs. the ERG (robustness study): the robot reaches toward the
# space a human arm moves into (sensing_reach.yaml), at three arm speeds and two reference
# times, under each sensing fault, with the data-age mitigation (obstacles inflated by
# 2 m/s x age and the noise's 4 sigma, the ERG braking to rest beyond 0.2 s of age) and
# without it.
# 6 faults x 2 x 3 speeds x 2 reference times x 2 sensing seeds = 144 runs of 5 s,
# about 3 min on 2 workers:
#   erg-drake sweep robustness_sensing --out sweeps/robustness/sensing
#   erg-drake sweep-report sweeps/robustness/sensing --group-by sensing,aging
# analysis/robustness_report.py runs it and reports it in analysis/robustness.md.
base: sensing_reach.yaml
description: obstacle sensing faults x data-age mitigation, robot reaching toward a human arm
variants:
  sensing:
    perfect: {}
    latency_30ms: {faults.obstacle_period: 0.01, faults.obstacle_latency: 0.03}
    latency_100ms: {faults.obstacle_period: 0.01, faults.obstacle_latency: 0.1}
    noise_2cm: {faults.obstacle_period: 0.01, faults.obstacle_noise: 0.02}
    drop_50pct: {faults.obstacle_period: 0.01, faults.obstacle_drop_rate: 0.5}
    # Frozen before the arm moves: the last capture shows it at the person's side.
    frozen_after_0p2s: {faults.obstacle_period: 0.01, faults.obstacle_freeze_after: 0.2}
  aging:
    # The data age inflates the obstacles and stops the ERG beyond 0.2 s (the name is the
    # study's: before, it held q_v there).
    inflate_and_hold: {}
    # Old and noisy data are taken at face value, at any age.
    none: {faults.obstacle_speed_bound: 0.0, faults.obstacle_max_age: 1000.0,
           faults.obstacle_accuracy: 0.0}
grid:
  humans[0].approaches[0].speed: [0.6, 1.2, 2.0]
  references[0].t: [0.3, 1.5]
  faults.obstacle_seed: [0, 1]
