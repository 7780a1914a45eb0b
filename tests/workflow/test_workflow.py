"""The Snakemake workflow: a dry run of the paper's full study, and the small study
run for real, once straight through and once stopped after its first DEM run and
resumed (the same aggregate)."""

import json
import os
import shutil
import subprocess

import pytest

from tests.conftest import REPO, mpi_env

SMALL = ["--config", "bootstrap=4"]     # the default study: 276 grains, 4 taps


def snakemake(*args, timeout=1800):
    exe = shutil.which("snakemake")
    if exe is None:
        pytest.fail("snakemake is not installed (pip install -e analysis[test])")
    proc = subprocess.run([exe, "--nolock", *args], cwd=REPO, env=mpi_env(),
                          capture_output=True, text=True, timeout=timeout)
    return proc.returncode, proc.stdout + proc.stderr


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
    # 0.25 | 0.35 x 3 seeds to 100: 20 + 3 + 3 distinct DEM runs; the nine runs to 600 go
    # in three stages (to 100, 300, 600): 26 + 2 x 9 DEM jobs.
    code, out = snakemake("-n", "-p", "--configfile", "workflow/config/paper_study.yaml",
                          "--config", f"out={tmp_path}")
    assert code == 0, out[-3000:]
    assert any(line.split()[:2] == ["dem", "44"] for line in out.splitlines()), out[-3000:]
    assert any(line.split()[:2] == ["run_status", "26"] for line in out.splitlines())
    # a long run goes to 600 taps, a width run to 100
    assert "--cell pure_0.2 --seed 15485863 --dir" in out and "--taps 600" in out
    assert "--cell pure_0.15 --seed 15485863" in out


@pytest.mark.parametrize("S, jobs", [(100, 1), (300, 1 + 26), (600, 1 + 9 + 26)])
def test_the_study_goes_breadth_first(tmp_path, S, jobs):
    # A run's stage to S waits for every run's stage before S: to 300, all 26 runs' first
    # stage (to 100); to 600, those and the nine runs' stages to 300.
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
                    if l.startswith("# ")]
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


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    out = tmp_path_factory.mktemp("study_straight")
    code, log = snakemake("--cores", "2", *SMALL, f"out={out}")
    assert code == 0, log[-4000:]
    return out


def test_the_small_study_runs_end_to_end(straight):
    agg = json.loads((straight / "aggregate.json").read_text())
    assert set(agg) == {"pure_0.2", "pure_0.3", "coupled_0.2_0.3"}
    for cell in agg.values():
        assert len(cell["seeds"]) == 2 and not cell["failed"]
    pred = json.loads((straight / "predictions.json").read_text())
    assert set(pred["coupled"]["coupled_0.2_0.3"]["4"]["couplings"]) == \
        {"independent", "equal-height", "equal-c"}
    report = (straight / "report" / "report.md").read_text()
    assert "± " in report and "No run failed." in report
    assert (straight / "report" / "rho_area.png").stat().st_size > 10000


def test_the_paper_study_page_from_a_study(straight, tmp_path):
    import yaml
    from tapcell.pipeline.paper_study import analyse, write_outputs
    from tapcell.pipeline.study import study_runs
    config = {**yaml.safe_load((REPO / "workflow/config/default.yaml").read_text()),
              "out": str(straight)}
    # Each bootstrap resample is a joint prediction of the coupled cell (a minute at
    # 276 grains, where the exact sum is taken): two are enough to have errors.
    result = analyse(straight, config, study_runs(config)[1], resamples=2)
    agg = json.loads((straight / "aggregate.json").read_text())
    # The shape, with the workflow's means, and more keys.
    pure = result["pure"]["0.3"]["4"]
    assert pure["rho"]["a"] == agg["pure_0.3"]["windows"]["4"]["rho"]["mean"][0]
    assert pure["realisations"] == 2 and pure["grains_per_row"] > 20
    assert pure["X"] > 0 and "X_err" in pure and "X_at_N" in pure
    # each realisation's own numbers, whose mean is the window's
    per = pure["per_realisation"]
    assert sorted(per) == sorted(map(str, pure["seeds"]))
    assert sum(r["rho"]["a"] for r in per.values()) / len(per) == pytest.approx(pure["rho"]["a"])
    coupled = result["coupled"]["0.2|0.3"]["4"]
    assert set(coupled["measured"]) == {"1", "2"} and "a" in coupled["measured"]["1"]
    assert set(coupled["predicted"]) == {"independent", "equal-height", "equal-c"}
    assert coupled["measured"]["1"]["a"] == \
        agg["coupled_0.2_0.3"]["windows"]["4"]["halves"]["1"]["rho"]["mean"][0]
    assert set(coupled["agree"]) == set(coupled["predicted"])
    files = write_outputs(result, tmp_path, "test", "abc")
    page = (tmp_path / "paper_study.md").read_text()
    assert "| 0.3 | 4 | 2 |" in page and "equal-c" in page and "## Realisations" in page
    back = json.loads((tmp_path / "paper_study.json").read_text())
    assert back["pure"]["0.2"]["4"]["realisations"] == 2
    assert {"fig4", "series", "stripes", "fig6 0.2|0.3"} <= set(files)


def test_the_page_counts_a_run_under_way_at_the_windows_it_reached(straight, tmp_path):
    """A carried or running run has no stats.json: its statistics are made from its
    folder at the windows it has reached (the same numbers the workflow made), and the
    page says it has not finished."""
    import yaml
    from tapcell.pipeline.paper_study import analyse, page_lines, run_record
    from tapcell.pipeline.study import study_runs
    study = tmp_path / "study"
    shutil.copytree(straight / "runs", study / "runs")
    going = study / "runs" / "pure_0.3" / "seed15485867"
    (going / "stats.json").unlink()
    (going / "status.json").unlink()
    config = {**yaml.safe_load((REPO / "workflow/config/default.yaml").read_text()),
              "out": str(study)}
    # The pure cells only: the coupled cell's joint prediction costs a minute.
    runs = {run: w for run, w in study_runs(config)[1].items() if run[0].startswith("pure_")}
    runs["pure_0.3", 15485867] = [4, 8]      # as if it were going on to S = 8
    result = analyse(study, config, runs, resamples=5)
    agg = json.loads((straight / "aggregate.json").read_text())
    pure = result["pure"]["0.3"]
    assert set(pure) == {"4"} and pure["4"]["realisations"] == 2
    assert pure["4"]["rho"]["a"] == pytest.approx(
        agg["pure_0.3"]["windows"]["4"]["rho"]["mean"][0], abs=1e-12)
    assert result["runs_finished"] == 3 and result["runs_planned"] == 4
    assert result["runs_in_progress"] == {"pure_0.3/seed15485867": 4}
    page = "\n".join(page_lines(result, "test", "abc", {}))
    assert "pure_0.3/seed15485867 (4 taps)" in page
    # Finished but its statistics not made yet (the workflow's status only): finished.
    (going / "status.json").write_text(json.dumps({"status": "ok", "taps_done": 4}))
    window = config["window"]
    record = run_record(going, "pure_0.3", 15485867, [4], window)
    assert record["status"] == "ok" and not record["in_progress"]
    assert record["stats"]["4"]["rho"] == pytest.approx(
        json.loads((straight / "runs/pure_0.3/seed15485867/stats.json").read_text())
        ["stats"]["4"]["rho"], abs=1e-12)
    # A failed run is not averaged, whatever taps it left; one short of its first
    # window is not a record.
    (going / "status.json").write_text(json.dumps({"status": "failed", "error": "killed"}))
    assert run_record(going, "pure_0.3", 15485867, [4], window)["status"] == "failed"
    (going / "status.json").unlink()
    assert run_record(going, "pure_0.3", 15485867, [8], window) is None


def test_stopped_after_the_first_run_and_resumed_gives_the_same_result(straight, tmp_path):
    out = tmp_path / "study_resumed"
    first = f"{out}/runs/pure_0.2/seed15485863/status.json"
    code, log = snakemake("--cores", "1", first, *SMALL, f"out={out}")
    assert code == 0, log[-4000:]
    assert not (out / "aggregate.json").exists()
    code, log = snakemake("--cores", "2", *SMALL, f"out={out}")
    assert code == 0, log[-4000:]
    assert "pure_0.2: 4 taps there already" not in log     # not even asked again
    assert log.count("rule dem:") == 5                      # the other five runs
    for name in ("aggregate.json", "predictions.json"):
        assert json.loads((out / name).read_text()) == \
            json.loads((straight / name).read_text())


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


def test_a_killed_workflow_resumes_its_unfinished_run(tmp_path):
    """Killed (SIGKILL to the whole process group) while a DEM run is under way, the
    workflow is run again with --rerun-incomplete: that run continues from its restart
    file, and the study completes."""
    import signal
    import time
    out = tmp_path / "study_killed"
    proc = subprocess.Popen([shutil.which("snakemake"), "--nolock", "--cores", "1", *SMALL,
                             f"out={out}"], cwd=REPO, env=mpi_env(), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    started = time.time()
    killed = None
    while time.time() - started < 600 and killed is None:
        for table in out.glob("runs/*/*/taps.txt"):
            rows = [l for l in table.read_text().splitlines() if l[:1].isdigit()]
            if (len(rows) >= 2 and (table.parent / "tap.restart").exists()
                    and not (table.parent / "status.json").exists()):
                os.killpg(proc.pid, signal.SIGKILL)
                killed = table.parent
                break
        time.sleep(0.2)
    proc.wait()
    assert killed is not None, "no DEM run got to its first tap"
    code, log = snakemake("--cores", "2", "--rerun-incomplete", *SMALL, f"out={out}")
    assert code == 0, log[-4000:]
    assert f"{killed.parent.name}: resuming after tap" in log
    taps = [int(l.split()[0]) for l in (killed / "taps.txt").read_text().splitlines()
            if l[:1].isdigit()]
    assert taps == [0, 1, 2, 3, 4]
    assert json.loads((killed / "status.json").read_text())["action"] == "resumed"
    assert (out / "report" / "report.md").exists()
