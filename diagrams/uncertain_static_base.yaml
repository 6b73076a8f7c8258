# Base of the verified-uncertainty study (diagrams/sweeps/uncertain_static_verified.yaml):
# static_safety_base's governor with the stated uncertainty set (robot.uncertainty's
# defaults) in its verification: the unknown tool's vertices rolled out as plant hypotheses
# (erg.verify_uncertainty), and guard margins for what the vertices do not cover (friction,
# link errors, delay, noise: measured on random plants, not proven; analysis/uncertainty.md).
base: static_safety_base.yaml
name: uncertain_static
description: random static-obstacle cases, the failsafe verified on the uncertainty set's tool vertices
erg:
  verify_uncertainty: true
  guard_margins:
    joint_range: 0.01
    joint_speed: 0.06
    ee_speed: 0.08
