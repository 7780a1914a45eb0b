"""The decks' variables by kind (data/cell_variables.txt): one list that lmp's check_cell
is compiled with and tapcell reads, so the study page's physics is never a copy."""

import re

import pytest

from tapcell.dem.cell import CELL_VARIABLE_KINDS, read_cell_variables
from tests.conftest import REPO


def _check_cell_words(deck: str) -> list[str]:
    """The variable names of a deck's check_cell line (its & continuations joined)."""
    text = (REPO / "inputs" / deck).read_text().replace("&\n", " ")
    line = next(l for l in text.splitlines() if l.startswith("check_cell"))
    return line.split()[2::2]


@pytest.mark.parametrize("deck", ["tap_pure.in", "tap_coupled.in"])
def test_every_word_a_deck_hands_check_cell_has_a_kind(deck):
    words = _check_cell_words(deck)
    known = {w for names in CELL_VARIABLE_KINDS.values() for w in names}
    assert set(words) <= known, set(words) - known
    # and every run and physics word is handed over by each deck
    assert set(CELL_VARIABLE_KINDS["run"]) | set(CELL_VARIABLE_KINDS["physics"]) <= set(words)


def test_a_runs_physics_are_the_words_of_kind_physics_that_its_cell_txt_holds(tmp_path):
    """The study page compares a run's physics (CellRecord.physics) with the config's:
    every physics word of the list that cell.txt holds, in the list's order, and no
    word of another kind."""
    from tapcell.dem.runfolder import read_cell
    physics = CELL_VARIABLE_KINDS["physics"]
    assert "friction" in physics and "delta" not in physics
    words = " ".join(f"{name} 1.5" for name in reversed(physics))
    (tmp_path / "cell.txt").write_text(f"cell pure delta 0.3 dp 0.002 seed 15485863 {words}\n")
    record = read_cell(tmp_path)
    assert list(record.physics) == list(physics)
    assert set(record.physics.values()) == {1.5}
    (tmp_path / "cell.txt").write_text("cell pure delta 0.3 friction 0.2 dt 2e-5\n")
    assert read_cell(tmp_path).physics == {k: v for k, v in (("dt", 2e-5), ("friction", 0.2))
                                           if k in physics}


def test_check_cell_is_compiled_from_the_list_not_a_copy():
    source = (REPO / "lmp_driver" / "cell_checks.cpp").read_text()
    assert '#include "cell_variables.inc"' in source
    assert not re.search(r"k(Run|Physics|Cell)Variables\[\]\s*=", source)
    assert "cell_variables.txt" in (REPO / "CMakeLists.txt").read_text()


@pytest.mark.parametrize("text, needle", [
    ("run taps\nphysics dt\n", "no line of kind cell"),
    ("run taps\nrun out\nphysics dt\ncell delta\n", "cell_variables.txt:2"),
    ("run taps\nphysic dt\ncell delta\n", "cell_variables.txt:2"),
    ("run\nphysics dt\ncell delta\n", "cell_variables.txt:1")])
def test_a_malformed_list_is_named(text, needle):
    with pytest.raises(ValueError, match=needle):
        read_cell_variables(text)


def test_a_list_of_one_name_per_kind_with_comments_parses():
    text = "# kinds\nrun taps  # how the run goes on\n\nphysics dt\ncell delta delta1\n"
    assert read_cell_variables(text) == {"run": ("taps",), "physics": ("dt",),
                                         "cell": ("delta", "delta1")}
