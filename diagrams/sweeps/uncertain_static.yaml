# The static promise on plants that are not the model (issue: model uncertainty): the
# random static-obstacle cases of certify_static (case i with seed i), each on a plant drawn
# from robot.uncertainty's defaults (random_uncertain_static_case: an unknown tool of
# 0–1 kg near the fingers, links ±5 %, Gaz et al.'s friction × 0–1.5, 0–1 ms actuation
# delay, encoder noise σ up to 1 mrad / 10 mrad/s); the controller keeps its model.
# Judged on Franka's hulls. The failsafe is verified on the model only: this measures.
#   erg-drake sweep uncertain_static --out sweeps/uncertain_static      (resumable)
#   erg-drake sweep-report sweeps/uncertain_static --no-plots
base: static_safety_base.yaml
description: random static cases on plants drawn from the stated uncertainty set
random:
  kind: uncertain_static
  count: 2000
  seed: 0
