"""Bad scenario text and the error each must give, shared by the loader's and the CLI's tests.

BAD_INPUTS: case -> (text, expected part of the one-line "file: field: problem" message).
"""

from erg_drake.resources import diagrams_dir

PD_SCENARIO = diagrams_dir() / "pd_steps.yaml"


BASE = PD_SCENARIO.read_text()

BAD_INPUTS = {
    "yaml_syntax": ("name: [unclosed\n", "YAML syntax error: line"),
    "unknown_key": (BASE + "colour: red\n", "colour: unknown key"),
    "unknown_nested_key": (BASE.replace("payload: flange", "paylod: flange"),
                           "robot.paylod: unknown key"),
    "wrong_type": (BASE.replace("duration: 4.0", "duration: soon"),
                   "duration: expected a number, got 'soon'"),
    "wrong_length": (BASE.replace("[0.2, -0.6, 0.1, -2.2, 0.1, 1.7, 0.9]", "[0.2, -0.6]"),
                     "references[0].q: expected 7 values, got 2"),
    "nan": (BASE.replace("[0.2, -0.6, 0.1,", "[.nan, -0.6, 0.1,"),
            "references[0].q[0]: must be finite"),
    "inf": (BASE.replace("duration: 4.0", "duration: .inf"), "duration: must be finite"),
    "outside_limits_for_pd": (BASE.replace("[0.2, -0.6, 0.1, -2.2", "[0.2, -0.6, 0.1, 0.5"),
                              "references[0].q: joint 4 = 0.5 rad is outside the joint range"),
    "unknown_controller": (BASE.replace("type: pd", "type: lqr"),
                           "controller.type: unknown type 'lqr'"),
    "negative_gain": (BASE.replace("type: pd", "type: pd\n  kp: [120, 120, 120, 100, 50, 45, -1]"),
                      "controller.kp: values must be > 0"),
}


ERG = (diagrams_dir() / "exp3_wall_with_dsm.yaml").read_text()
BAD_INPUTS.update({
    "erg_kappa_not_positive": (ERG.replace("kappa_w: 100.0", "kappa_w: 0.0"), "erg.kappa_w: must be > 0"),
    "erg_zeta_not_above_delta": (ERG.replace("zeta_w: 0.25", "zeta_w: 0.005"),
                                 "erg.zeta_w: the influence margin must exceed delta_w"),
    "erg_e_term_not_positive": (ERG.replace("e_term: 12.0", "e_term: -1.0"), "erg.e_term: must be > 0"),
    "erg_zero_steps": (ERG.replace("prediction_steps: 100", "prediction_steps: 0"),
                       "erg.prediction_steps: must be >= 1"),
    "erg_horizon_shorter_than_period": (ERG.replace("prediction_steps: 100", "prediction_steps: 2"),
                                        "erg.period: the prediction horizon"),
    "wall_zero_normal": (ERG.replace("[0.6427876096865393, -0.7660444431189781, 0.0]", "[0, 0, 0]"),
                         "obstacles.walls[0].normal: must not be zero"),
    "wall_contains_robot": (ERG.replace("offset: 0.55}", "offset: 0.05}"),
                            "obstacles.walls[0]: already intersects the robot at robot.initial_q"),
    "negative_radius": (ERG.replace("segment_radii: [0, 0, 0, 0, 0, 0, 0]", "segment_radii: [0, 0, -0.1, 0, 0, 0, 0]"),
                        "robot.segment_radii: values must be >= 0"),
    "sphere_contains_robot": (ERG.replace("  walls:\n", "  spheres: [{center: [0.3, 0.0, 0.6], radius: 0.1}]\n  walls:\n"),
                              "obstacles.spheres[0]: already intersects the robot"),
    "unknown_payload": (ERG.replace("payload: flange_mass_2p5kg", "payload: anvil"),
                        "robot.payload: unknown payload 'anvil'"),
    "missing_motion_file": (ERG + "humans: [{file: nowhere.c3d}]\n", "humans[0].file: motion file not found: nowhere.c3d"),
})

KEYFRAMES = """humans:
  - keyframes:
      - {t: 0.0}
      - {t: 0.0}
"""
BAD_INPUTS.update({
    "empty": ("", "the file is empty"),
    "only_comments": ("# nothing here\n", "the file is empty"),
    "top_level_list": ("- 1\n- 2\n", "(top level): expected a mapping, got list"),
    "keyframe_times_do_not_increase": (
        BASE + KEYFRAMES, "humans[0].keyframes[1].t: times must increase: 0 s does not follow 0 s"),
    "integer_field_with_a_fraction": (ERG.replace("prediction_steps: 100", "prediction_steps: 100.5"),
                                      "erg.prediction_steps: expected an integer, got 100.5"),
    "negative_response_time": (BASE.replace("type: pd", "type: braking_qp") + "braking: {response_time: -1}\n",
                               "braking.response_time: must be >= 0"),
})

# Numbers in spellings YAML 1.1 reads as strings (or as numbers): accepted as numbers.
GOOD_NUMBERS = {
    "exponent_without_dot": ("duration: 4.0", "duration: 1e9", ("duration", 1e9)),
    "capital_exponent": ("duration: 4.0", "duration: 4E0", ("duration", 4.0)),
    "signed_exponent": ("duration: 4.0", "duration: +4.0e-0", ("duration", 4.0)),
    "underscores": ("duration: 4.0", "duration: 1_000", ("duration", 1000.0)),
    "integer_as_float": ("duration: 4.0", "duration: 4", ("duration", 4.0)),
}
