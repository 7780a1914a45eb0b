"""The Snakemake workflow: a dry run of the paper's full study, and the small study
run for real, once straight through and once stopped after its first DEM run and
resumed (the same aggregate)."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from tapcell.theory.joint_ensemble import COUPLINGS
from tests.conftest import REPO, mpi_env, snakemake

SMALL = ["--config", "bootstrap=4"]     # the default study: 276 grains, 4 taps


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
    couplings = pred["coupled"]["coupled_0.2_0.3"]["4"]["couplings"]
    assert set(couplings) == set(COUPLINGS)
    for c in couplings.values():          # each half's shape, with bootstrap errors
        assert set(c["grains_per_half_row"]) == set(c["top"]) == {"1", "2"}
        # the workflow predicts for the model's default cell (M = 6000), not the DEM's
        assert c["grains"]["1"] + c["grains"]["2"] == pytest.approx(6000, abs=1)
    report = (straight / "report" / "report.md").read_text()
    assert "± " in report and "No run failed." in report
    assert (straight / "report" / "rho_area.png").stat().st_size > 10000


def test_the_paper_study_page_from_a_study(straight, tmp_path):
    import yaml
    from tapcell.pipeline.paper_study_analysis import analyse
    from tapcell.pipeline.paper_study_page import write_outputs
    from tapcell.pipeline.study import validate_config
    config = {**yaml.safe_load((REPO / "workflow/config/default.yaml").read_text()),
              "out": str(straight)}
    # Each bootstrap resample is a joint prediction of the coupled cell (a minute at
    # 276 grains, where the exact sum is taken): two are enough to have errors.
    result = analyse(straight, validate_config(config), resamples=2)
    agg = json.loads((straight / "aggregate.json").read_text())
    # The shape, with the workflow's means, and more keys.
    pure = result["pure"]["0.3"][4]        # a window is an int inside, text in the JSON
    assert pure["rho"]["a"] == agg["pure_0.3"]["windows"]["4"]["rho"]["mean"][0]
    assert pure["realisations"] == 2 and pure["grains_per_row"] > 20
    assert pure["X"] > 0 and "X_err" in pure and "X_at_N" in pure
    # each realisation's own numbers, whose mean is the window's
    per = pure["per_realisation"]
    assert sorted(per) == sorted(map(str, pure["seeds"]))
    assert sum(r["rho"]["a"] for r in per.values()) / len(per) == pytest.approx(pure["rho"]["a"])
    coupled = result["coupled"]["0.2|0.3"][4]
    assert set(coupled["measured"]) == {"1", "2"} and "a" in coupled["measured"]["1"]
    assert set(coupled["predicted"]) == set(COUPLINGS)
    assert {"grains_per_half_row", "top", "a"} <= set(coupled["predicted"]["exchange"]["1"])
    assert set(coupled["shape"]) == set(COUPLINGS)
    assert coupled["measured"]["1"]["a"] == \
        agg["coupled_0.2_0.3"]["windows"]["4"]["halves"]["1"]["rho"]["mean"][0]
    assert set(coupled["agree"]) == set(coupled["predicted"])
    files = write_outputs(result, tmp_path, "test", "abc")
    page = (tmp_path / "paper_study.md").read_text()
    details = (tmp_path / "paper_study_details.md").read_text()
    assert "| 0.3 | 4 | 2 |" in details and "equal-c" in details
    assert "## Realisations" in details
    assert "The halves' shape" in details and "| own-x |" in details
    # the page at a glance: the comparison, each half a row, every figure linked
    assert "| pure 0.3 | 4 | 2 | — |" in page and "| 0.2|0.3 wide | 4 | 2 |" in page
    assert all(f"]({Path(name).name})" in page for key, name in files.items()
               if key not in ("page", "details", "json", "stripes"))
    assert len(page.splitlines()) <= 120
    # Fig. 6 draws rho_i against <A_i>: every coupling's areas per half
    assert len(coupled["predicted"]["equal-c"]["1"]["area"]) == 5
    assert coupled["area"]["1"]["a"] == \
        agg["coupled_0.2_0.3"]["windows"]["4"]["halves"]["1"]["area"]["mean"][0]
    back = json.loads((tmp_path / "paper_study.json").read_text())
    assert back["pure"]["0.2"]["4"]["realisations"] == 2
    assert {"fig4", "series", "stripes", "fig6 0.2|0.3"} <= set(files)


def test_the_page_counts_a_run_under_way_at_the_windows_it_reached(straight, tmp_path):
    """A carried or running run has no stats.json: its statistics are made from its
    folder at the windows it has reached (the same numbers the workflow made), and the
    page says it has not finished."""
    import yaml
    from tapcell.pipeline.paper_study_analysis import analyse, run_record
    from tapcell.pipeline.paper_study_page import details_lines
    from dataclasses import replace
    from tapcell.pipeline.study import validate_config
    study = tmp_path / "study"
    shutil.copytree(straight / "runs", study / "runs")
    going = study / "runs" / "pure_0.3" / "seed15485867"
    (going / "stats.json").unlink()
    (going / "status.json").unlink()
    config = {**yaml.safe_load((REPO / "workflow/config/default.yaml").read_text()),
              "out": str(study)}
    # The pure cells only: the coupled cell's joint prediction costs a minute.
    plan = validate_config(config)
    runs = [run for run in plan.runs if run.cell.kind == "pure"]
    # as if pure_0.3 seed 15485867 were going on to S = 8
    runs = [replace(run, windows=(4, 8)) if run.key == ("pure_0.3", 15485867) else run
            for run in runs]
    result = analyse(study, plan, runs, resamples=5)
    agg = json.loads((straight / "aggregate.json").read_text())
    pure = result["pure"]["0.3"]
    assert set(pure) == {4} and pure[4]["realisations"] == 2
    assert pure[4]["rho"]["a"] == pytest.approx(
        agg["pure_0.3"]["windows"]["4"]["rho"]["mean"][0], abs=1e-12)
    assert result["runs_finished"] == 3 and result["runs_planned"] == 4
    assert result["runs_in_progress"] == {"pure_0.3/seed15485867": 4}
    page = "\n".join(details_lines(result, "test", "abc", {}))
    assert "pure_0.3/seed15485867 (4 taps)" in page
    # Finished but its statistics not made yet (the workflow's status only): finished.
    (going / "status.json").write_text(json.dumps({"status": "ok", "taps_done": 4}))
    window = config["window"]
    record = run_record(going, "pure_0.3", 15485867, [4], window)
    assert record["status"] == "ok" and not record["in_progress"]
    assert record["stats"][4]["rho"] == pytest.approx(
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


def test_tapcell_stop_ends_the_study_it_names_and_it_goes_on_afterwards(tmp_path):
    """One command stops the study: its snakemake (backgrounded, where Ctrl-C cannot
    reach it) and the run under way, by the process ids in their locks; a process of
    another study is left alone; the stopped run writes no status and resumes."""
    import signal
    import time
    import yaml
    from tapcell.pipeline.study import study_processes
    out = tmp_path / "study_stopped"
    config = yaml.safe_load((REPO / "workflow/config/default.yaml").read_text())
    # one run, long enough (30 taps) to be stopped half way
    config.update(out=str(out), bootstrap=4, pure=[0.3], seeds=[15485863], taps=30,
                  windows=[30])
    config["coupled"] = []          # the default config, merged under this one, has one
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(config))
    bystander = subprocess.Popen(["sleep", "300"], start_new_session=True)
    proc = subprocess.Popen([shutil.which("snakemake"), "--nolock", "--cores", "1",
                             "--configfile", str(path)], cwd=REPO, env=mpi_env(),
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        started, running = time.time(), None
        while time.time() - started < 600 and running is None:
            for where, holder in study_processes(out, config):
                table = Path(where) / "taps.txt"
                if not holder.startswith("tapcell dem") or not table.exists():
                    continue
                rows = [l for l in table.read_text().splitlines() if l[:1].isdigit()]
                if len(rows) >= 2 and (table.parent / "tap.restart").exists():
                    running = table.parent
            time.sleep(0.2)
        assert running is not None, "no DEM run got to its first tap"
        stop = subprocess.run([shutil.which("tapcell"), "stop", "--config", str(path)],
                              capture_output=True, text=True, timeout=300)
        assert stop.returncode == 0, stop.stdout + stop.stderr
        assert "SIGTERM to snakemake, pid" in stop.stdout
        assert "SIGTERM to tapcell dem, pid" in stop.stdout
        proc.wait(timeout=120)
        assert study_processes(out, config) == []
        assert bystander.poll() is None                    # not this study's: still there
        assert not list(running.glob("status_S*.json"))    # stopped, not finished
    finally:
        for p in (proc, bystander):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
    code, log = snakemake("--cores", "2", "--rerun-incomplete", "--configfile", str(path))
    assert code == 0, log[-4000:]
    assert f"{running.parent.name}: resuming after tap" in log
    taps = [int(l.split()[0]) for l in (running / "taps.txt").read_text().splitlines()
            if l[:1].isdigit()]
    assert taps == list(range(31))
    assert (out / "report" / "report.md").exists()


def _dem_jobs(out: str) -> int:
    """The dem jobs a dry run plans (0 when its job table has none)."""
    for line in out.splitlines():
        if line.split()[:1] == ["dem"] and len(line.split()) == 2:
            return int(line.split()[1])
    return 0


def test_an_unpacked_study_plans_only_the_stages_left(tmp_path):
    """The stage statuses travel with the carry: a study carried after its first stage
    and unpacked elsewhere (tapcell carry unpack --study) plans its second stage and
    not its first; carried to the end, it plans no DEM at all."""
    config = tmp_path / "staged.yaml"
    config.write_text(f"out: {tmp_path}/study\ngrains: 276\nwindow: 1\nranks: 1\n"
                      "pure: [0.2]\ncoupled: []\ntaps: 3\nwindows: [1, 3]\n"
                      f"seeds: [15485863, 32452843]\ncarry: {tmp_path}/carry\ncarry_every: 1\n"
                      "deck: {length: 23}\nbootstrap: 2\n")
    first = [f"{tmp_path}/study/runs/pure_0.2/seed{s}/status_S1.json"
             for s in (15485863, 32452843)]
    code, log = snakemake("--cores", "2", "--configfile", str(config), "--", *first)
    assert code == 0, log[-4000:]
    carried = tmp_path / "carry" / "pure_0.2" / "seed15485863"
    assert (carried / "status_S1.json").exists() and not (carried / "status_S3.json").exists()

    def unpacked_plan(name):
        out = tmp_path / name
        code = subprocess.run(["tapcell", "carry", "unpack", "--study", str(tmp_path / "carry"),
                               "--out", str(out)], capture_output=True, text=True).returncode
        assert code == 0
        code, plan = snakemake("-n", "--configfile", str(config), "--config", f"out={out}")
        assert code == 0, plan[-3000:]
        return plan

    plan = unpacked_plan("elsewhere")
    assert _dem_jobs(plan) == 2
    assert "wildcards: cell=pure_0.2, seed=15485863, stage=3" in plan
    assert "stage=1" not in plan
    code, log = snakemake("--cores", "2", "--configfile", str(config))
    assert code == 0, log[-4000:]
    assert (carried / "status_S3.json").exists(), log[-6000:]
    assert json.loads((carried / "status_S3.json").read_text())["taps_done"] == 3
    assert _dem_jobs(unpacked_plan("finished")) == 0


def _strict(text: str):
    def refuse(constant):
        raise ValueError(f"not JSON: {constant}")
    return json.loads(text, parse_constant=refuse)


def test_every_json_the_workflow_writes_is_strict(straight):
    """jq and JavaScript read NaN as an error: the workflow writes null instead."""
    files = sorted(straight.rglob("*.json"))
    assert {p.name for p in files} >= {"stats.json", "status.json", "aggregate.json",
                                       "predictions.json", "status_S4.json"}
    for path in files:
        _strict(path.read_text())
