"""A study under way: where it stands and how long the rest takes (study_progress), and
its processes found and stopped by their own ids (study_processes, stop_study)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plan import as_plan


def study_progress(out: Path, plan, cores: int = 2, last: int = 10) -> dict:
    """Where a study (a StudyPlan, or its config) stands: per run its taps done of its
    target and the
    mean wall-clock seconds of its last `last` taps (the table's `wall` column); the
    taps left, their cost (a run not started, or one whose table has no timing, costs
    the median of the runs of its kind that have one) and the time left on `cores`
    cores, one run per core.  A damaged table is reported as such, not counted."""
    from ..dem.runfolder import RunFolderError
    from ..dem.taptable import TapTableError, read_tap_table
    runs, rows = as_plan(plan).runs, []
    for run in runs:
        folder = run.path(out)
        row = {"cell": run.cell.name, "seed": run.seed, "target": run.taps, "done": 0,
               "seconds_per_tap": None, "problem": None}
        if (folder / "taps.txt").exists():
            try:
                table = read_tap_table(folder / "taps.txt")
            except (TapTableError, RunFolderError, OSError) as err:
                row["problem"] = str(err)
                rows.append(row)
                continue
            tapped = table["tap"] > 0
            row["done"] = int(table["tap"].max()) if len(table["tap"]) else 0
            wall = table["wall"][tapped][-last:] if "wall" in table else []
            if len(wall):
                row["seconds_per_tap"] = float(np.mean(wall))
        rows.append(row)
    kinds = [run.cell.kind for run in runs]
    for kind in ("pure", "coupled"):
        known = [r["seconds_per_tap"] for r, k in zip(rows, kinds)
                 if k == kind and r["seconds_per_tap"] is not None]
        typical = float(np.median(known)) if known else None
        for r, k in zip(rows, kinds):
            if k == kind:
                r["cost_per_tap"] = r["seconds_per_tap"] if r["seconds_per_tap"] is not None \
                    else typical
    for r in rows:
        r["left"] = max(0, r["target"] - r["done"]) if r["problem"] is None else None
        r["seconds_left"] = (r["left"] * r["cost_per_tap"]
                             if r["left"] is not None and r["cost_per_tap"] is not None
                             else None)
    unknown = [r for r in rows if r["left"] and r["seconds_left"] is None]
    total = sum(r["seconds_left"] or 0.0 for r in rows)
    return {"runs": rows, "taps_done": sum(r["done"] for r in rows),
            "taps_target": sum(r["target"] for r in rows),
            "core_seconds_left": total, "cores": cores,
            # one run per core: the longest run bounds the wall time from below
            "hours_left": max(total / cores,
                              max((r["seconds_left"] or 0.0) for r in rows)) / 3600.0,
            "runs_without_cost": len(unknown),
            "damaged": [f"{r['cell']}/seed{r['seed']}" for r in rows if r["problem"]]}


STUDY_LOCK = ".study.lock"      # OUT/.study.lock: held by the workflow's snakemake


def study_processes(out: Path, plan) -> list[tuple[str, str]]:
    """(where, holder) of every process that holds a lock of this study: the workflow's
    snakemake (OUT/.study.lock, taken when it starts) and each run's tapcell dem (the
    run folder's .dem.lock)."""
    from ..files import DEM_LOCK, lock_holder
    found = []
    holder = lock_holder(Path(out) / STUDY_LOCK)
    if holder:
        found.append((str(Path(out) / STUDY_LOCK), holder))
    for run in as_plan(plan).runs:
        lock = run.path(out) / DEM_LOCK
        holder = lock_holder(lock)
        if holder:
            found.append((str(lock.parent), holder))
    return found


def stop_study(out: Path, plan, wait: float = 120.0, echo=print) -> dict:
    """Stops what this study started, by the process ids its locks name: first the
    workflow's snakemake (so that it starts nothing new), then each run's tapcell dem,
    which stops its lmp and writes no status (the run resumes from its restart file).
    Processes on other hosts (a cluster's nodes) are the scheduler's: snakemake cancels
    its jobs when it is stopped.  Waits until the locks are free or `wait` s pass."""
    import os
    import signal
    import socket
    import time
    from ..files import holder_process
    plan = as_plan(plan)
    here = socket.gethostname()
    signalled, elsewhere = [], []
    for phase in ("snakemake", "tapcell dem"):
        for where, holder in study_processes(out, plan):
            process = holder_process(holder)
            if not holder.startswith(phase) or process is None:
                continue
            pid, host = process
            if host != here:
                elsewhere.append(f"{where}: {holder}")
                continue
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                continue
            signalled.append(f"{where}: {holder}")
            echo(f"SIGTERM to {holder} ({where})")
        if phase == "snakemake" and signalled:
            time.sleep(2.0)        # it passes the signal to its jobs first
    def running_here():
        return [(w, h) for w, h in study_processes(out, plan)
                if (holder_process(h) or (0, here))[1] == here]
    deadline = time.time() + wait
    left = running_here()
    while left and time.time() < deadline:
        time.sleep(1.0)
        left = running_here()
    return {"signalled": signalled, "elsewhere": elsewhere,
            "still_running": [f"{w}: {h}" for w, h in left]}
