"""The scenario loader: every bad input gives one "file: field: problem" error, at the loader."""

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
