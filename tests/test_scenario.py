"""The scenario loader: every bad input gives one "file: field: problem" error, at the loader."""

import numpy as np
import pytest
from bad_inputs import BAD_INPUTS, BASE, GOOD_NUMBERS

from erg_drake.errors import InputError
from erg_drake.scenario.load import load_scenario, load_scenario_text


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_text_raises_one_line_naming_file_field_and_problem(case):
    text, expected = BAD_INPUTS[case]
    with pytest.raises(InputError) as raised:
        load_scenario_text(text, source="bad.yaml")
    message = str(raised.value)
    assert message.startswith("bad.yaml: "), message
    assert expected in message, message
    assert "\n" not in message and "np.float64" not in message, message


BAD_FILES = {
    "latin1_text": (BASE.replace("description:", "description: caf\xe9 ").encode("latin-1"),
                    "not a UTF-8 text file (byte 0xe9"),
    "png_image": (b"\x89PNG\r\n\x1a\n" + bytes(64), "not a UTF-8 text file (byte 0x89 at offset 0)"),
    "nul_bytes": (b"name: x\x00\x00\n", "a binary file (it holds NUL bytes)"),
    "truncated_yaml": (BASE.encode()[: BASE.index("[0.2, -0.6") + 6], "YAML syntax error: line"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_files_raise_one_line_errors(case, tmp_path):
    data, expected = BAD_FILES[case]
    path = tmp_path / "bad.yaml"
    path.write_bytes(data)
    with pytest.raises(InputError) as raised:
        load_scenario(path)
    assert str(raised.value).startswith(f"{path}: ") and expected in str(raised.value), raised.value


def test_a_folder_is_not_a_scenario(tmp_path):
    with pytest.raises(InputError, match="is a folder"):
        load_scenario(tmp_path)


@pytest.mark.parametrize("case", sorted(GOOD_NUMBERS))
def test_numbers_in_any_yaml_spelling_are_numbers(case):
    old, new, (field, value) = GOOD_NUMBERS[case]
    assert old in BASE
    scenario = load_scenario_text(BASE.replace(old, new))
    assert getattr(scenario, field) == value
    assert isinstance(getattr(scenario, field), float)


def test_the_checked_in_scenario_reference_is_generated_from_the_schema():
    from erg_drake.resources import diagrams_dir
    from erg_drake.scenario.field_docs import markdown

    text = markdown()
    assert (diagrams_dir() / "REFERENCE.md").read_text() == text, \
        "regenerate: python -m erg_drake.scenario.field_docs > diagrams/REFERENCE.md"
    for field in ("`kappa_scale`", "`response_time`", "`discrete_contact_approximation`",
                  "`target_realtime_rate`", "`segment_radii`"):
        assert field in text


def test_every_field_in_the_scenario_reference_has_a_meaning():
    from reference_tables import fields_without_meaning

    from erg_drake.scenario.field_docs import markdown

    assert fields_without_meaning(markdown()) == [], \
        "give these a docstring in erg_drake/schema/ (Drake's: DRAKE_FIELD_DOCS in field_docs.py)"


def test_drake_config_structs_load_from_yaml():
    scenario = load_scenario_text(BASE + "plant: {discrete_contact_approximation: sap}\n"
                                  "simulator: {target_realtime_rate: 0.5}\n")
    assert scenario.plant.discrete_contact_approximation == "sap"
    assert scenario.plant.time_step == 0.001  # the rest keeps its default
    assert scenario.simulator.target_realtime_rate == 0.5
    with pytest.raises(InputError, match="plant.timestep: unknown key"):
        load_scenario_text(BASE + "plant: {timestep: 0.01}\n")


def test_a_scenario_extends_its_base_file(tmp_path):
    (tmp_path / "a.yaml").write_text("name: a\nduration: 2.0\nerg: {kappa_w: 50.0, eta: 0.1}\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\nname: b\nerg: {eta: 0.2}\n")
    b = load_scenario(tmp_path / "b.yaml")
    assert (b.name, b.duration, b.erg.kappa_w, b.erg.eta) == ("b", 2.0, 50.0, 0.2)
    (tmp_path / "a.yaml").write_text("base: b.yaml\n")
    with pytest.raises(InputError, match=r"base: '.\.yaml' is already in the base chain \(a cycle\)"):
        load_scenario(tmp_path / "b.yaml")
    (tmp_path / "a.yaml").write_text("duration: soon\n")
    with pytest.raises(InputError, match=r"a\.yaml: duration: expected a number"):
        load_scenario(tmp_path / "b.yaml")


def test_a_base_may_be_a_shipped_scenario_s_bare_name(tmp_path):
    (tmp_path / "c.yaml").write_text("base: exp1_obstacle_free\nname: c\n")
    c = load_scenario(tmp_path / "c.yaml")
    from erg_drake.resources import diagrams_dir
    shipped = load_scenario(diagrams_dir() / "exp1_obstacle_free.yaml")
    assert c.name == "c" and c.references == shipped.references and c.erg == shipped.erg


def test_typed_load_without_the_text_round_trip_is_drake_s(rng):
    """typed_yaml.typed_from_tree merges the checked tree straight into the schema; it must
    give what Drake's yaml_load_typed gives on the same tree dumped to text, for every
    shipped scenario and a few random sweep cases."""
    import yaml
    from pydrake.common.yaml import yaml_load_typed

    from erg_drake.resources import diagrams_dir
    from erg_drake.scenario.load import dump_scenario, scenario_tree
    from erg_drake.schema import Scenario
    from erg_drake.scenario.typed_yaml import check_tree, typed_from_tree
    from erg_drake.sweep.cases import Sweep

    texts = [(p.read_text(), p.parent) for p in sorted(diagrams_dir().glob("*.yaml"))]
    texts += [(c.text, None) for c in Sweep("static_safety").cases(3)]
    for text, folder in texts:
        checked = check_tree(scenario_tree(text, "t", folder), Scenario, "", "t")
        direct = typed_from_tree(checked, Scenario)
        public = yaml_load_typed(schema=Scenario, data=yaml.safe_dump(checked))
        assert dump_scenario(direct) == dump_scenario(public)


def test_a_table_under_the_robot_is_an_ordinary_setup(tmp_path):
    """The mounting plane as a wall (free side z >= 0): the fixed base stands on it, so it
    is left out of the controller's body and the judge's hulls (it cannot move); the links
    that move are kept off it."""
    from erg_drake.judge.hulls import moving_hulls, robot_hulls
    from erg_drake.model.body import FIXED_FRAMES, franka_body, robot_body
    from erg_drake.resources import diagrams_dir
    path = tmp_path / "t.yaml"
    path.write_text("base: exp1_obstacle_free_capsules\n"
                    "obstacles: {walls: [{normal: [0, 0, -1], offset: 0}]}\n")
    s = load_scenario(path)  # accepted
    body, full = robot_body(s.robot), franka_body(payload=s.robot.payload)
    assert "panda_link0" in FIXED_FRAMES and "panda_link0" in full.point_frames
    assert "panda_link0" not in body.point_frames
    assert body.num_capsules == full.num_capsules - 1  # only the base's capsule left out
    np.testing.assert_array_equal(body.radii, full.radii[1:])
    assert [f for f in robot_hulls().frames if f not in moving_hulls().frames] == ["panda_link0"]
    shipped = load_scenario(diagrams_dir() / "table_reach_down.yaml")
    assert shipped.obstacles.walls[0].normal == [0, 0, -1]
