# Seed 001 §IV, second experiment (Fig. 6): a human works close to the robot. Phase 1:
# within 0.4 m of the workspace the task needs less than the safe velocities and runs
# normally; phase 2: closer than 0.2 m, the velocity constraints bind and the robot slows
# (tracking error grows); phase 3: the human moves away and the task resumes.
name: braking_human_close
description: Seed 001 Fig. 6 - a human working close by (phases 1-3)
duration: 15.0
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
      shoulder: [1.75, -0.15, 1.4]
      facing: [-1.0, 0.0, 0.0]
      arm_direction: [0.0, 0.0, -1.0]
    approaches:
      - {t_start: 1.0, direction: [-1.0, 0.0, 0.0], distance: 0.25, speed: 0.3, hold: 3.0}
      - {t_start: 7.5, direction: [-1.0, 0.0, 0.0], distance: 0.45, speed: 0.3, hold: 2.0}
