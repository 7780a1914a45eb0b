#!/usr/bin/env python3
"""The paper's study page from the workflow's output (docs/results/paper_study.md,
.json and figures): run the workflow first, then

    snakemake --cores 2 --configfile workflow/config/paper_study.yaml
    python3 scripts/paper_study.py [--config workflow/config/paper_study.yaml] \\
        [--out docs/results] [--bootstrap 200]

Only finished runs (those with the workflow's stats.json) count, each at the windows it
reached; the page says how many realisations each number has, so it can be made while
the study goes on.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from pathlib import Path

import yaml

from tapcell.pipeline.paper_study import analyse, write_outputs
from tapcell.pipeline.study import study_runs

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=REPO / "workflow/config/paper_study.yaml")
    parser.add_argument("--out", type=Path, default=Path("docs/results"))
    parser.add_argument("--prefix", default="paper_study")
    parser.add_argument("--bootstrap", type=int, default=None,
                        help="resamples over realisations (default: the config's)")
    parser.add_argument("--study-dir", type=Path, help="the workflow's out folder "
                        "(default: the config's out)")
    args = parser.parse_args()
    config = yaml.safe_load(args.config.read_text())
    study_dir = args.study_dir or Path(config["out"])
    if not (study_dir / "runs").is_dir():
        sys.exit(f"{study_dir}: no runs/; run the workflow first")
    _, windows = study_runs(config)
    result = analyse(study_dir, config, windows,
                     resamples=args.bootstrap or config.get("bootstrap", 200),
                     model=config.get("model", "paper"))
    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip() or "unknown"
    files = write_outputs(result, args.out, "python3 scripts/paper_study.py " +
                          shlex.join(sys.argv[1:]), commit, prefix=args.prefix)
    for name, path in files.items():
        print(f"{name}: {path}")


if __name__ == "__main__":
    main()
