# Safety with people who move, judged on the robot's real hulls: 80 seeded cases
# (erg_drake.sweep.random_cases.random_human_task_case: joint steps or flange poses while
# one or two people lean in head first or reach with the hand or the arm at 1.6–2.5 m/s
# from any direction, or the recorded box lift at one of eight placements) in each
# human-safety mode: 240 runs of 10 s.
#   erg-drake sweep human_contact --out sweeps/human_contact
#   erg-drake sweep-report sweeps/human_contact --group-by mode
# analysis/human_contact_study.py runs it and writes analysis/human_contact.md.
base: human_study_base.yaml
description: ERG task with people reaching into its path (1.6-2.5 m/s), per human-safety mode
random:
  kind: human_task
  count: 80
  seed: 0
variants:
  mode:
    ssm: {erg.human_safety.mode: ssm}
    pfl: {erg.human_safety.mode: pfl}
    paper: {erg.human_safety.mode: paper}
