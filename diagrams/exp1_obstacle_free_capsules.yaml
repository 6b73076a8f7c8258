# Experiment 1 with the links as capsules (the radii of models/panda_parameters.yaml).
base: exp1_obstacle_free.yaml
name: exp1_obstacle_free_capsules
description: Seed 000 exp. 1 with capsule links
robot:
  segment_radii: null
