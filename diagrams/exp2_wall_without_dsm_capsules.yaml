# Experiment 2 with the links as capsules (the radii of models/panda_parameters.yaml).
base: exp2_wall_without_dsm.yaml
name: exp2_wall_without_dsm_capsules
description: Seed 000 exp. 2 with capsule links (radii of the model file)
robot:
  segment_radii: null
