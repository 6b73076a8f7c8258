# Seed 001 §IV, first experiment (Fig. 5): a human walks toward the robot while it runs
# its task, two linear segments parallel to Y with trapezoidal profiles (0.8 m/s²,
# 0.6 m/s), time-scaled online by the braking capability. The separation distance is the
# paper's: the human's points projected on XY in a minimum-area ellipse, the robot's
# workspace a circle (its reach), d_s the gap between them. The person starts 3.3 m from
# the base, walks 2.2 m toward it at up to 1.6 m/s (ISO 13855), stays, and walks back.
name: braking_human_walking
description: Seed 001 Fig. 5 - a human walks toward the working robot and back
duration: 10.0
robot:
  payload: flange_mass_2p5kg
controller:
  type: braking_qp
braking:
  period: 0.001
  human_speed: 1.6
  acquisition_time: 0.03
  kp: [20, 20, 20, 40, 40, 40]
  k_reg: 5.0
  omega_reg: 1.0e-7
  separation: workspace
  trajectory: {length: 0.5, acceleration: 0.8, speed: 0.6, cyclic: true}
humans:
  - standing:
      shoulder: [3.3, -0.15, 1.4]
      facing: [-1.0, 0.0, 0.0]
      arm_direction: [0.0, 0.0, -1.0]
    approaches:
      - {t_start: 1.0, direction: [-1.0, 0.0, 0.0], distance: 2.2, speed: 1.6, hold: 2.0, retreat_speed: 1.0}
