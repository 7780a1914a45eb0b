"""README.md's layout names every module, script, carried study and document a newcomer
meets, and README stays at most 12 KB (a page read in five minutes)."""

import re

import pytest

from tests.conftest import REPO

README = (REPO / "README.md").read_text()
LAYOUT = README.split("## Layout", 1)[1].split("\n## ", 1)[0]


def _named(name: str) -> bool:
    return re.search(rf"(?<![\w.]){re.escape(name)}(?![\w])", LAYOUT) is not None


def test_readme_is_at_most_12_kb():
    assert len(README.encode()) <= 12 * 1024


@pytest.mark.parametrize("layer", ["theory", "dem", "pipeline", "cli"])
def test_every_module_of_the_package_is_in_the_layout(layer):
    modules = sorted(p.stem for p in (REPO / "analysis" / "tapcell" / layer).glob("*.py")
                     if p.stem != "__init__" and p.stem != "__main__")
    # paper_study's, study's and the protocol scan's parts are written as
    # paper_study_analysis, _compare, ... and protocol_scan (_impact, _fillings)
    missing = [m for m in modules if not _named(m)
               and not any(m.startswith(f"{p}_") and _named(m[len(p):])
                           for p in ("paper_study", "study", "protocol"))]
    assert not missing, f"README's layout lacks tapcell/{layer}/: {', '.join(missing)}"


def test_every_script_carried_study_and_document_is_in_the_layout():
    names = [p.name for p in (REPO / "scripts").iterdir() if p.suffix in (".py", ".sh")]
    names += [p.name + "/" for p in (REPO / "runs").iterdir() if p.is_dir()]
    names += [p.name + ("/" if p.is_dir() else "") for p in (REPO / "docs").iterdir()
              if p.suffix == ".md" or (p.is_dir() and (p / "README.md").exists())]
    # timestep_*.py are named together
    missing = [n for n in names if n not in LAYOUT
               and not (n.startswith("timestep_") and "timestep_*.py" in LAYOUT)]
    assert not missing, f"README's layout lacks: {', '.join(sorted(missing))}"
