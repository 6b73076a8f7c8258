# Certification of the static promise: 10,000 seeded random static-obstacle cases
# (random_static_case, case i with seed i; the first 1,000 are sweeps/static_safety.yaml's)
# on the real body (static_safety_base: robot.body franka), judged on Franka's hulls.
#   erg-drake sweep certify_static --out sweeps/certify_static      (resumable)
#   erg-drake sweep-report sweeps/certify_static --no-plots
# The report's promises table gives runs, broken runs and the 95 % upper bound on the rate.
base: static_safety_base.yaml
description: 10000 random static-obstacle cases on the real body; the static promise
random:
  kind: static_obstacles
  count: 10000
  seed: 0
