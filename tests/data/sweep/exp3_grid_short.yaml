# 4 short runs of exp. 3 (tests: scheduler vs local cluster).
base: exp3_wall_with_dsm.yaml
duration: 1.0
grid:
  erg.kappa_w: [50, 150]
  erg.terms.wall: [true, false]
