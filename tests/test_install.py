"""The set-up as a user on a stock Debian has it: Debian's default PATH, no virtual
environment activated, so `tapcell`, `snakemake` and `lmp` are the launchers and the
executable that scripts/setup.sh put beside each other; runs land where the caller is,
whichever checkout the package was installed from."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from tests.conftest import REPO

DEBIAN_PATH = "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"


def plain_env(tmp_path) -> dict:
    env = {"PATH": DEBIAN_PATH, "HOME": str(tmp_path / "home"), "LANG": "C.UTF-8"}
    if os.getuid() == 0:
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    for name in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE"):
        if name in os.environ:
            env[name] = os.environ[name]
    (tmp_path / "home").mkdir(exist_ok=True)
    return env


def run(command, tmp_path, cwd=REPO, timeout=600):
    proc = subprocess.run(command, cwd=cwd, env=plain_env(tmp_path), capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    return proc.returncode, proc.stdout + proc.stderr


@pytest.fixture(scope="module")
def launcher():
    path = shutil.which("tapcell", path=DEBIAN_PATH)
    if path is None:
        pytest.fail("no tapcell on Debian's default PATH: run scripts/setup.sh")
    return Path(path)


def test_the_launcher_runs_the_projects_environment(launcher, tmp_path):
    text = launcher.read_text()
    assert "tapcell launcher" in text and str(REPO / ".venv" / "bin" / "tapcell") in text
    code, out = run(["tapcell", "--help"], tmp_path)
    assert code == 0 and "usage: tapcell" in out
    code, out = run(["tapcell", "cij", "--json"], tmp_path)
    assert code == 0, out
    assert len(json.loads(out)["C"]) == 5
    # The environment is made from Debian's own python3, not from one first on some PATH.
    config = (REPO / ".venv" / "pyvenv.cfg").read_text()
    assert "home = /usr/bin" in config


def test_snakemake_comes_from_the_same_environment(tmp_path):
    code, out = run(["snakemake", "--version"], tmp_path)
    assert code == 0, out
    code, out = run([str(REPO / ".venv" / "bin" / "python"), "-c",
                     "import snakemake, tapcell; print(tapcell.__file__)"], tmp_path)
    assert code == 0 and str(REPO / "analysis" / "tapcell") in out, out


@pytest.mark.parametrize("where", ["inputs", "."])
def test_the_pure_deck_runs_from_inputs_and_from_the_root(where, tmp_path):
    deck = "tap_pure.in" if where == "inputs" else "inputs/tap_pure.in"
    code, out = run(["lmp", "-log", "none", "-in", deck, "-var", "ngrains", "276", "-var",
                     "taps", "1", "-var", "out", str(tmp_path / "run")], tmp_path,
                    cwd=REPO / where)
    assert code == 0, out[-3000:]
    assert "fix tap: tap 1 of 1 jammed" in out


def test_the_coupled_deck_runs_without_activation(tmp_path):
    # The deck writes its stepped rear wall with lmp's own `stepwall`.
    code, out = run(["lmp", "-log", "none", "-in", "inputs/tap_coupled.in", "-var", "ngrains",
                     "276", "-var", "taps", "1", "-var", "out", str(tmp_path / "run")],
                    tmp_path)
    assert code == 0, out[-3000:]
    assert (tmp_path / "run" / "rear_wall.stl").stat().st_size > 0
    assert "fix tap: tap 1 of 1 jammed" in out


def test_a_run_lands_where_the_caller_is(tmp_path):
    here = tmp_path / "somewhere" / "deeper"
    here.mkdir(parents=True)
    code, out = run(["tapcell", "dem", "--cell", "pure_0.3", "--dir", "dem2", "--taps", "1",
                     "--grains", "276"], tmp_path, cwd=here)
    assert code == 0, out[-3000:]
    assert "status: ok" in out
    assert (here / "dem2" / "taps.txt").exists()
    assert not (REPO / "dem2").exists()


def test_a_bad_decks_folder_is_named(tmp_path):
    code, out = run(["tapcell", "dem", "--cell", "pure_0.3", "--dir", "run", "--taps", "1",
                     "--decks", str(tmp_path / "nowhere")], tmp_path, cwd=tmp_path)
    assert code == 2 and "no deck" in out and "nowhere" in out


def copy_of_the_checkout(target: Path) -> Path:
    """Another checkout of the project (the parts the workflow reads), with an lmp
    that is up to date so that the workflow does not build it again."""
    for name in ("workflow", "inputs", "liggghts_src", "fix_tap", "compute_config",
                 "lmp_driver"):
        shutil.copytree(REPO / name, target / name)
    shutil.copy2(REPO / "CMakeLists.txt", target)
    (target / "build").mkdir()
    shutil.copy(REPO / "build" / "lmp", target / "build" / "lmp")
    return target


def test_the_workflow_of_another_checkout_uses_its_own_decks_and_lmp(tmp_path):
    other = copy_of_the_checkout(tmp_path / "other")
    code, out = run(["snakemake", "--cores", "2", "--config", "bootstrap=4", "out=results"],
                    tmp_path, cwd=other, timeout=1800)
    assert code == 0, out[-4000:]
    statuses = [json.loads(p.read_text()) for p in other.glob("results/runs/*/*/status.json")]
    assert len(statuses) == 6 and all(s["status"] == "ok" for s in statuses)
    for status in statuses:
        # screen.txt opens with the deck lmp was given a copy of, then the command
        deck_line, command = (other / status["dir"] / "screen.txt").read_text().splitlines()[:2]
        assert deck_line.startswith(f"# deck {other}/inputs/tap_"), deck_line
        assert f"{other}/build/lmp" in command, command
    assert (other / "results" / "report" / "report.md").exists()
