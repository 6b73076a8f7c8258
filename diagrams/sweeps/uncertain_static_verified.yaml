# uncertain_static's random plants (the same cases and draws) against a governor that rolls
# out the uncertainty set's tool vertices and keeps guard margins sized for the rest
# (diagrams/uncertain_static_base.yaml). Judged on Franka's hulls.
#   erg-drake sweep uncertain_static_verified --out sweeps/uncertain_static_verified
#   erg-drake sweep-report sweeps/uncertain_static_verified --no-plots
base: uncertain_static_base.yaml
description: random static cases on plants from the uncertainty set, the tool's vertices verified
random:
  kind: uncertain_static
  count: 2000
  seed: 0
