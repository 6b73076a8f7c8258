# The robot on its table: the mounting plane z = 0 as a wall (the free side z >= 0), the arm
# with a Franka Hand reaching down toward the table. The fixed base stands on the table
# (erg_drake.model.body.FIXED_FRAMES: its clearance is the mounting's); the moving links,
# hand and fingers keep clear of it. The second and third references would put the hand
# into the table: the governor stops the hand above it (3.5 cm, judged on Franka's hulls).
name: table_reach_down
description: The robot on its table, reaching down to it with a Franka Hand
duration: 16.0
robot:
  body: franka
  payload: franka_hand_0p7kg
controller:
  type: erg
erg:
  kappa_scale: 0.1
  # a worktop is where the hand works: the wall's repulsion starts 8 cm above it (ζ_w;
  # the paper's 0.25 m would hold the hand 15 cm up)
  zeta_w: 0.08
obstacles:
  walls:
    - {normal: [0, 0, -1], offset: 0}
references:
  - {t: 0.5, q: [0.0, 0.6, 0.0, -1.9, 0.0, 2.5, 0.785]}
  # steady-state inadmissible: the flange at z = 0.07 m, the fingers in the table
  - {t: 4.5, q: [0.5, 1.25, 0.0, -1.0, 0.0, 2.25, 0.785]}
  - {t: 9.0, q: [-0.4, 0.8, 0.0, -1.8, 0.0, 2.6, 0.785]}
  - {t: 13.0, q: [0.0, 0.6, 0.0, -1.9, 0.0, 2.5, 0.785]}
