# Base of the model-mismatch robustness study (diagrams/sweeps/robustness.yaml): the random
# static-obstacle cases of static_safety_base on the body the study was run with, the
# paper's chain of joint-origin segments with the data file's radii (6 cm), judged on that
# chain. It does not contain the robot's real hulls (the franka body does): see
# analysis/robustness.md.
base: static_safety_base.yaml
name: robustness
description: random static-obstacle cases on the paper chain with 6 cm radii (robustness study)
robot:
  body: paper
erg:
  # The study was measured with the "hold" guard (a longer look, not a proof); the default
  # failsafe guard changes its findings: analysis/robustness.md.
  guard: hold
