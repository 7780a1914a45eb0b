"""The workflow's plan without DEM: dry runs of the studies (breadth first, in stages),
the config's checks and quoting, and a run whose lmp cannot start (a failed status, not a
stopped workflow).  The workflow run for real is tests/workflow."""

import json

import pytest

from tests.conftest import REPO, snakemake

# The dry runs plan into an empty folder: what a user's out/ holds (runs done, runs
# snakemake marks incomplete) is not theirs to count.
def test_dry_run_of_the_full_study(tmp_path):
    code, out = snakemake("-n", "--configfile", "workflow/config/paper.yaml",
                          "--config", f"out={tmp_path}")
    assert code == 0, out[-3000:]
    # 5 widths and one coupled cell, 50 realisations each: 300 DEM runs, each in three
    # stages (to 100, 300, 600)
    assert any(line.split()[:2] == ["dem", "900"] for line in out.splitlines()), out[-3000:]


def test_dry_run_of_the_coupling_study(tmp_path):
    code, out = snakemake("-n", "--configfile", "workflow/config/coupling.yaml",
                          "--config", f"out={tmp_path}")
    assert code == 0, out[-3000:]
    assert any(line.split()[:2] == ["dem", "60"] for line in out.splitlines()), out[-3000:]


def test_dry_run_of_the_paper_study_in_run_groups(tmp_path):
    # Five widths x 4 seeds to S = 100, pure 0.2, 0.3 and the coupled cell x 3 seeds to 600
    # (their first three S = 100 runs are the same runs), the experimental cell
    # 0.25 | 0.35 and its pure cells x 3 seeds to 300: 20 + 3 + 3 distinct DEM runs; the
    # nine runs to 600 go in three stages (to 100, 300, 600), the nine of 0.25 | 0.35 in
    # two: 26 + 2 x 9 + 9 DEM jobs.
    code, out = snakemake("-n", "-p", "--configfile", "workflow/config/paper_study.yaml",
                          "--config", f"out={tmp_path}")
    assert code == 0, out[-3000:]
    assert any(line.split()[:2] == ["dem", "53"] for line in out.splitlines()), out[-3000:]
    assert any(line.split()[:2] == ["run_status", "26"] for line in out.splitlines())
    # a long run goes to 600 taps, a width run to 100
    assert "--cell pure_0.2 --seed 15485863 --dir" in out and "--taps 600" in out
    assert "--cell pure_0.15 --seed 15485863" in out


def test_a_study_that_carries_hands_each_run_its_carry_folder(tmp_path):
    code, out = snakemake("-n", "-p", "--configfile", "workflow/config/paper_study.yaml",
                          "--config", f"out={tmp_path}", f"carry={tmp_path}/carry",
                          "carry_every=25")
    assert code == 0, out[-3000:]
    lines = [line for line in out.splitlines() if "tapcell dem " in line]
    assert lines and all("--carry-every 25" in line for line in lines)
    assert f"--carry {tmp_path}/carry/pure_0.2 --carry-every 25" in out
    assert f"--carry {tmp_path}/carry/coupled_0.2_0.3 --carry-every 25" in out


@pytest.mark.parametrize("S, jobs", [(100, 1), (300, 1 + 26), (600, 1 + 18 + 26)])
def test_the_study_goes_breadth_first(tmp_path, S, jobs):
    # A run's stage to S waits for every run's stage before S: to 300, all 26 runs' first
    # stage (to 100); to 600, those and the 18 runs' stages to 300.
    target = f"{tmp_path}/runs/pure_0.2/seed15485863/status_S{S}.json"
    code, out = snakemake("-n", "--configfile", "workflow/config/paper_study.yaml",
                          "--config", f"out={tmp_path}", "--", target)
    assert code == 0, out[-3000:]
    assert any(line.split()[:2] == ["dem", str(jobs)] for line in out.splitlines()), out[-3000:]


def test_a_study_in_stages_resumes_each_run_where_its_last_stage_ended(tmp_path):
    config = tmp_path / "staged.yaml"
    config.write_text(f"out: {tmp_path}/study\ngrains: 276\nwindow: 1\nranks: 1\n"
                      "pure: [0.2, 0.3]\ncoupled: []\ntaps: 3\nwindows: [1, 3]\n"
                      "seeds: [15485863]\n"
                      "deck: {length: 23}\nbootstrap: 2\n")
    code, log = snakemake("--cores", "2", "--configfile", str(config))
    assert code == 0, log[-4000:]
    assert log.count("rule dem:") == 4 and log.count("rule stage_barrier:") == 1
    barrier = json.loads((tmp_path / "study" / "stages" / "S1.json").read_text())
    assert len(barrier["runs"]) == 2
    for cell in ("pure_0.2", "pure_0.3"):
        run = tmp_path / "study" / "runs" / cell / "seed15485863"
        commands = [l for l in (run / "screen.txt").read_text().splitlines()
                    if l.startswith("# ") and not l.startswith("# deck ")]
        assert len(commands) == 2
        assert "-var taps 1 " in commands[0] and "-var resume 0" in commands[0]
        assert "-var taps 3 " in commands[1] and "-var resume 1" in commands[1]
        # the second stage began after both runs' first had ended
        assert (run / "status_S3.json").stat().st_mtime > \
            (tmp_path / "study" / "stages" / "S1.json").stat().st_mtime
        assert json.loads((run / "status.json").read_text())["taps_done"] == 3


def test_a_bad_config_is_refused():
    code, out = snakemake("-n", "--config", "coupled=[[0.2,0.25]]")
    assert code != 0 and "needs pure cell 0.25" in out


def test_a_config_that_tries_to_run_a_command_runs_nothing(tmp_path):
    # The dem rule put config values into its shell line as they were.
    planted = tmp_path / "planted"
    config = tmp_path / "config.yaml"
    config.write_text(f"out: {tmp_path}/out\n"
                      f"grains: \"276; id > {planted}; exit 1 #\"\n")
    code, out = snakemake("--cores", "1", "--configfile", "workflow/config/default.yaml",
                          str(config))
    assert code != 0 and "grains must be a whole number" in out, out[-2000:]
    config.write_text(f"out: {tmp_path}/out\ndeck:\n  energy: \"3; id > {planted}\"\n")
    code, out = snakemake("--cores", "1", "--configfile", "workflow/config/default.yaml",
                          str(config))
    assert code != 0 and "deck variable 'energy' must be one word" in out, out[-2000:]
    assert not planted.exists() and not (tmp_path / "out").exists()


def test_every_value_in_a_shell_line_is_quoted():
    # Snakemake's {name:q} quotes a value (each word of a list) for the shell.
    import re
    text = (REPO / "workflow" / "Snakefile").read_text()
    for block in re.findall(r"shell:\n((?:\s+\"[^\n]*\"\n)+)", text):
        for field in re.findall(r"\{([^{}]+)\}", block):
            assert field.endswith(":q"), f"{{{field}}} is not quoted in the Snakefile's shell"


def test_a_failed_run_writes_its_status_and_does_not_stop_the_workflow(tmp_path):
    from tapcell.cli import main
    status = tmp_path / "status.json"
    code = main(["dem", "--cell", "pure_0.2", "--dir", str(tmp_path / "run"), "--taps", "2",
                 "--grains", "69", "--lmp", str(tmp_path / "no-such-lmp"),
                 "--status", str(status)])
    assert code == 0
    record = json.loads(status.read_text())
    assert record["status"] == "failed" and "no-such-lmp" in record["error"]
    assert main(["dem", "--cell", "pure_0.2", "--dir", str(tmp_path / "run"), "--taps", "2",
                 "--lmp", str(tmp_path / "no-such-lmp")]) == 2
