# Certification of the people promises: 10,000 seeded cases per mode (ssm, pfl) of
# random_certify_human_case — one or two people, scripted reaches (head, hand, arm) from
# every side at up to v_h = 3 m/s or recorded hrc people placed at random, half the cases
# with sensing faults within their stated bounds — 10 s each, judged on the real hulls
# with the true people (erg_drake.judge.promises).
#   erg-drake sweep certify_human --out sweeps/certify_human      (resumable)
#   erg-drake sweep-report sweeps/certify_human --no-plots
base: certify_human_base.yaml
description: ERG task beside one or two people at up to v_h, per human-safety mode (ssm, pfl)
random:
  kind: certify_human
  count: 10000
  seed: 0
variants:
  mode:
    ssm: {erg.human_safety.mode: ssm}
    pfl: {erg.human_safety.mode: pfl}
