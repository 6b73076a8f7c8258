# Model mismatch vs. the ERG (robustness study): every fault with and without the static
# safety margins δ in the DSM or payload hypotheses, and tightened torque/speed limits, on
# seeded random static-obstacle cases (3 s each, every DSM term on). 7 faults x 4 margins x 5
# tightenings x 24 cases = 3360 runs, about 35 min on 2 workers:
#   erg-drake sweep robustness --out sweeps/robustness
#   erg-drake sweep-report sweeps/robustness --group-by fault,margins,erg.dsm_tightening
# analysis/robustness_report.py runs it (and the same axes on exps. 1 and 3) and writes
# analysis/robustness.md.
base: robustness_base.yaml
description: faults x DSM margins (δ, payload set) x DSM limit tightening on random static cases
variants:
  fault:
    none: {}
    # The base's plant carries the 2.5 kg flange mass.
    payload_plant_2p5_model_0p7: {robot.controller_payload: franka_hand_0p7kg}
    payload_plant_0p7_model_2p5: {robot.payload: franka_hand_0p7kg,
                                  robot.controller_payload: flange_mass_2p5kg}
    friction_gaz: {faults.friction: true}
    noise_1mrad_10mrad_s: {faults.noise_q: 0.001, faults.noise_v: 0.01}
    delay_1_period: {faults.actuation_delay_steps: 1}
    combined: {robot.payload: franka_hand_0p7kg, robot.controller_payload: flange_mass_2p5kg,
               faults.friction: true, faults.noise_q: 0.001, faults.noise_v: 0.01,
               faults.actuation_delay_steps: 1}
  margins:
    # The paper's δ act in the navigation field only.
    none: {}
    # The DSM enforces the joint range shrunk by δ_q = 0.1 rad and obstacles grown by 1 cm.
    delta_paper: {erg.dsm_static_margins: true}
    delta_2cm: {erg.dsm_static_margins: true, erg.delta_w: 0.02, erg.delta_s: 0.02,
                erg.delta_c: 0.02}
    # The DSM also rolls out both payloads on the controller's gravity compensation and
    # takes the smallest margin (no δ in the DSM).
    payload_set: {erg.payload_hypotheses: [franka_hand_0p7kg, flange_mass_2p5kg]}
grid:
  erg.dsm_tightening: [0.0, 0.05, 0.10, 0.20, 0.30]
random:
  kind: static_obstacles
  count: 24
  seed: 0
