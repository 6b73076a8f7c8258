"""The field tables of a generated reference (erg_drake.scenario.field_docs, .sweep.spec_docs),
read back as a markdown renderer reads them, shared by the scenario's and the sweep's tests."""

FIELD_TABLE = "| field | type | default | meaning |"


def field_rows(text: str):
    """(section, field, cells) of every row of every field table; the cells are split at
    every "|", as markdown splits them, so a stray "|" shows up as a fifth cell."""
    section, in_table = None, False
    for line in text.splitlines():
        if line.startswith("## "):
            section, in_table = line[3:], False
        elif line == FIELD_TABLE:
            in_table = True
        elif in_table and line.startswith("| `"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            yield section, cells[0].strip("`"), cells


def fields_without_meaning(text: str) -> list[str]:
    """"section: field" of every row whose meaning is empty (or that is not four cells);
    AssertionError if some section with a field table has no rows (a parse gone wrong)."""
    rows = list(field_rows(text))
    tables = sum(1 for line in text.splitlines() if line == FIELD_TABLE)
    assert tables and len({section for section, _, _ in rows}) == tables
    return [f"{section}: {field}" for section, field, cells in rows
            if len(cells) != 4 or not cells[3]]
