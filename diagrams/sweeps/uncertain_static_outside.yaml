# Where the static promise stops: uncertain_static with every bound of the set doubled
# (random_uncertain_static_outside_case: a tool of 0–2 kg, links ±10 %, friction × 0–3,
# 0–2 ms delay, noise σ up to 2 mrad / 20 mrad/s).
#   erg-drake sweep uncertain_static_outside --out sweeps/uncertain_static_outside
#   erg-drake sweep-report sweeps/uncertain_static_outside --no-plots
base: static_safety_base.yaml
description: random static cases on plants drawn from twice the stated uncertainty set (where it stops)
random:
  kind: uncertain_static_outside
  count: 500
  seed: 0
