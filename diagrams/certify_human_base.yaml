# Base of the human certification family (sweeps/certify_human.yaml): the human-study task
# with the governor told the v_h the recorded people are held to (humans[].max_speed 3.0 m/s,
# the glitch bound; erg_drake.humans.glitches), so scripted people are drawn up to it too.
base: human_study_base.yaml
name: certify_human
description: ERG task beside one or two people moving at up to v_h = 3 m/s (certification base)
erg:
  human_safety: {speed: 3.0}
