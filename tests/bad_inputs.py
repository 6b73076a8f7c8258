"""Bad scenario text and the error each must give, shared by the loader's and the CLI's tests.

BAD_INPUTS: case -> (text, expected part of the one-line "file: field: problem" message).
"""

from erg_drake.resources import diagrams_dir

PD_SCENARIO = diagrams_dir() / "pd_steps.yaml"


BASE = PD_SCENARIO.read_text()


def changed(text: str, old: str, new: str) -> str:
    """text with old replaced by new; old must be there (a silent no-op would test nothing)."""
    assert old in text, old
    return text.replace(old, new)


BAD_INPUTS = {
    "yaml_syntax": ("name: [unclosed\n", "YAML syntax error: line"),
    "unknown_key": (BASE + "colour: red\n", "colour: unknown key"),
    "unknown_nested_key": (BASE + "robot: {paylod: flange_mass_2p5kg}\n",
                           "robot.paylod: unknown key"),
    "wrong_type": (changed(BASE, "duration: 4.0", "duration: soon"),
                   "duration: expected a number, got 'soon'"),
    "wrong_length": (changed(BASE, "[0.2, -0.6, 0.1, -2.2, 0.1, 1.7, 0.9]", "[0.2, -0.6]"),
                     "references[0].q: expected 7 values, got 2"),
    "nan": (changed(BASE, "[0.2, -0.6, 0.1,", "[.nan, -0.6, 0.1,"),
            "references[0].q[0]: must be finite"),
    "inf": (changed(BASE, "duration: 4.0", "duration: .inf"), "duration: must be finite"),
    "outside_limits_for_pd": (changed(BASE, "[0.2, -0.6, 0.1, -2.2", "[0.2, -0.6, 0.1, 0.5"),
                              "references[0].q: joint 4 = 0.5 rad is outside the joint range"),
    "unknown_controller": (changed(BASE, "type: pd", "type: lqr"),
                           "controller.type: unknown type 'lqr'"),
    "negative_gain": (changed(BASE, "type: pd", "type: pd\n  kp: [120, 120, 120, 100, 50, 45, -1]"),
                      "controller.kp: values must be > 0"),
}


# Exp. 3 with one field changed (the shipped file extended by `base`).
ERG = "base: exp3_wall_with_dsm.yaml\n"
WALL = "[0.6427876096865393, -0.7660444431189781, 0.0]"
BAD_INPUTS.update({
    "erg_kappa_not_positive": (ERG + "erg: {kappa_w: 0.0}\n", "erg.kappa_w: must be > 0"),
    "erg_zeta_not_above_delta": (ERG + "erg: {zeta_w: 0.005}\n",
                                 "erg.zeta_w: the influence margin must exceed delta_w"),
    "erg_e_term_not_positive": (ERG + "erg: {e_term: -1.0}\n", "erg.e_term: must be > 0"),
    "erg_zero_steps": (ERG + "erg: {prediction_steps: 0}\n", "erg.prediction_steps: must be >= 1"),
    "erg_horizon_shorter_than_period": (ERG + "erg: {prediction_steps: 2}\n",
                                        "erg.period: the prediction horizon"),
    "wall_zero_normal": (ERG + "obstacles: {walls: [{normal: [0, 0, 0], offset: 0.55}]}\n",
                         "obstacles.walls[0].normal: must be a unit normal, got length 0"),
    "wall_normal_not_unit": (ERG + "obstacles: {walls: [{normal: [2, 0, 0], offset: 0.55}]}\n",
                             "obstacles.walls[0].normal: must be a unit normal, got length 2"),
    "wall_contains_robot": (ERG + f"obstacles: {{walls: [{{normal: {WALL}, offset: 0.15}}]}}\n",
                            "obstacles.walls[0]: already intersects the robot at robot.initial_q"),
    "arm_cannot_hold_itself": (BASE + "robot: {payload_kg: 20.0}\n",
                               "robot.initial_q: gravity needs"),
    "sensing_older_than_its_max_age": (
        BASE + "faults: {obstacle_period: 0.1, obstacle_latency: 0.12, obstacle_max_age: 0.2}\n",
        "faults.obstacle_max_age: must exceed obstacle_latency + obstacle_period = 0.22 s"),
    "negative_radius": (ERG + "robot: {segment_radii: [0, 0, -0.1, 0, 0, 0, 0]}\n",
                        "robot.segment_radii: values must be >= 0"),
    "sphere_contains_robot": (ERG + "obstacles: {spheres: [{center: [0.3, 0.0, 0.6], radius: 0.1}]}\n",
                              "obstacles.spheres[0]: already intersects the robot"),
    "unknown_payload": (ERG + "robot: {payload: anvil}\n", "robot.payload: unknown payload 'anvil'"),
    "negative_tool": (ERG + "robot: {tool_kg: -0.5}\n", "robot.tool_kg: must be finite and >= 0"),
    "link_scale_length": (ERG + "robot: {link_mass_scale: [1, 1]}\n",
                          "robot.link_mass_scale: expected 7 values, got 2"),
    "link_scale_zero": (ERG + "robot: {link_mass_scale: [1, 1, 0, 1, 1, 1, 1]}\n",
                        "robot.link_mass_scale: values must be > 0"),
    "uncertainty_interval_reversed": (
        ERG + "robot: {uncertainty: {extra_mass_kg: [1.0, 0.2]}}\n",
        "robot.uncertainty.extra_mass_kg: expected [low, high] with low <= high"),
    "uncertainty_link_error": (ERG + "robot: {uncertainty: {link_mass_error: 1.5}}\n",
                               "robot.uncertainty.link_mass_error: must be in [0, 1)"),
    "missing_motion_file": (ERG + "humans: [{file: nowhere.c3d}]\n", "humans[0].file: motion file not found: nowhere.c3d"),
    "missing_base": ("base: nowhere.yaml\n", "base: base scenario 'nowhere.yaml' not found"),
})

# The robot on its table (diagrams/table_reach_down.yaml): the world must leave room for the
# fixed base, the start must clear what the simulated arm carries, walls need a controller
# that keeps them.
TABLE = "base: table_reach_down.yaml\n"
BAD_INPUTS.update({
    "table_through_the_base": (TABLE + "obstacles: {walls: [{normal: [0, 0, -1], offset: -0.05}]}\n",
                               "obstacles.walls[0]: cuts the robot's fixed base (panda_link0) by 0.050 m"),
    "wall_through_the_base": (TABLE + "robot: {initial_q: [0.0, 0.6, 0.0, -1.9, 0.0, 2.5, 0.785]}\n"
                              "obstacles: {walls: [{normal: [0, 0, -1], offset: 0}, "
                              "{normal: [-1, 0, 0], offset: 0.10}]}\n",
                              "obstacles.walls[1]: cuts the robot's fixed base (panda_link0) by 0.054 m"),
    "sphere_inside_the_base": (TABLE + "obstacles: {spheres: [{center: [-0.08, 0.0, 0.06], radius: 0.04}]}\n",
                               "obstacles.spheres[0]: cuts the robot's fixed base (panda_link0)"),
    "start_in_the_table_with_a_hand_the_model_lacks": (
        TABLE + "robot: {initial_q: [0.0, 1.5, 0.0, -0.5, 0.0, 1.0, 0.785], controller_payload: none}\n",
        "obstacles.walls[0]: already intersects the robot at robot.initial_q (clearance"),
    "braking_qp_with_a_table": (TABLE + "controller: {type: braking_qp}\n",
                                "obstacles.walls: the braking_qp controller keeps no walls"),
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
    "integer_field_with_a_fraction": (ERG + "erg: {prediction_steps: 100.5}\n",
                                      "erg.prediction_steps: expected an integer, got 100.5"),
    "negative_response_time": (changed(BASE, "type: pd", "type: braking_qp") + "braking: {response_time: -1}\n",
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
