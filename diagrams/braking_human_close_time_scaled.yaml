# braking_human_close with the trajectory time-scaled online by the braking capability
# (time_scaling: feasible, the default): in phase ② the task slows before any joint
# reaches its safe-velocity bound, so the box never binds and the tracking error stays
# below 1 mm; at d_s = 0 the robot is at rest, as in braking_human_close.
name: braking_human_close_time_scaled
description: Seed 001 Fig. 6 with online time scaling - the task slows, the box does not bind
duration: 20.0
robot:
  payload: flange_mass_2p5kg
controller:
  type: braking_qp
braking:
  time_scaling: feasible
  separation: workspace
  trajectory: {length: 0.5, acceleration: 0.8, speed: 0.6, cyclic: true}
humans:
  - standing:
      shoulder: [1.75, -0.15, 1.4]
      facing: [-1.0, 0.0, 0.0]
      arm_direction: [0.0, 0.0, -1.0]
    approaches:
      - {t_start: 1.0, direction: [-1.0, 0.0, 0.0], distance: 0.25, speed: 0.3, hold: 2.0}
      - {t_start: 6.5, direction: [-1.0, 0.0, 0.0], distance: 0.45, speed: 0.4, hold: 2.0}
      - {t_start: 13.0, direction: [-1.0, 0.0, 0.0], distance: 0.65, speed: 0.5, hold: 1.0}
