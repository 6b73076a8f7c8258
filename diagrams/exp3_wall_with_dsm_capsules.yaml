# Experiment 3 with the links as capsules (the radii of models/panda_parameters.yaml).
base: exp3_wall_with_dsm.yaml
name: exp3_wall_with_dsm_capsules
description: Seed 000 exp. 3 with capsule links (radii of the model file)
robot:
  segment_radii: null
