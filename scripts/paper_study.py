#!/usr/bin/env python3
"""The paper's study page from the workflow's output (docs/results/paper_study.md,
.json and figures): run the workflow first, then

    snakemake --cores 2 --configfile workflow/config/paper_study.yaml
    .venv/bin/python scripts/paper_study.py [--config workflow/config/paper_study.yaml] \\
        [--out docs/results] [--bootstrap 200]

(.venv/bin/python: the project's environment, scripts/setup.sh.)  Every run counts at
the windows it has reached, a run not finished (carried, or under way) too; the page
says how many realisations each number has and which runs have not finished, so it can
be made while the study goes on.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import yaml

from tapcell.dem.runner import checkout_commit
from tapcell.files import write_text_atomic
from tapcell.pipeline.paper_study import PaperStudy
from tapcell.pipeline.paper_study_analysis import study_mismatches
from tapcell.pipeline.paper_study_page import summary_lines
from tapcell.pipeline.study import validate_config

REPO = Path(__file__).resolve().parents[1]
# README's summary table sits between these two lines; the script rewrites it.
README_BLOCK = ("<!-- paper_study summary: scripts/paper_study.py writes this table -->",
                "<!-- end of paper_study summary -->")


def update_readme(readme: Path, result: dict) -> None:
    """Replace the table between README_BLOCK's markers with summary_lines(result)."""
    text = readme.read_text()
    start, end = (text.find(m) for m in README_BLOCK)
    if start < 0 or end < start:
        sys.exit(f"{readme}: no paper_study summary block ({README_BLOCK[0]} ... "
                 f"{README_BLOCK[1]}); use --no-readme")
    block = "\n".join([README_BLOCK[0], *summary_lines(result), ""])
    new = text[:start] + block + text[end:]
    write_text_atomic(readme, new)


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=REPO / "workflow/config/paper_study.yaml")
    parser.add_argument("--out", type=Path, default=None,
                        help="where the page goes (default: docs/results, the committed "
                        "results, and README.md's table with them)")
    parser.add_argument("--prefix", default="paper_study")
    parser.add_argument("--bootstrap", type=positive_int, default=None,
                        help="resamples over realisations (default: the config's)")
    parser.add_argument("--jobs", type=positive_int, default=1,
                        help="worker processes for the coupled cells' bootstrap "
                        "predictions (the same numbers for any number)")
    parser.add_argument("--study-dir", type=Path, help="the workflow's out folder "
                        "(default: the config's out)")
    parser.add_argument("--allow-missing", action="store_true",
                        help="make the page although some of the config's runs have no "
                        "run folder yet (the page counts the runs there are)")
    parser.add_argument("--no-readme", action="store_true",
                        help="leave README.md's summary table alone (it is rewritten only "
                        "for --out docs/results)")
    args = parser.parse_args()
    try:
        plan = validate_config(yaml.safe_load(args.config.read_text()))
    except (OSError, yaml.YAMLError, ValueError) as err:
        sys.exit(f"--config {args.config}: {err}")
    config = plan.config
    study_dir = args.study_dir or plan.out
    if not (study_dir / "runs").is_dir():
        sys.exit(f"{study_dir}: no runs/; run the workflow first")
    # A page from a runs folder that is not this study's would replace the committed
    # results with numbers of other runs, or of none.
    missing, wrong = study_mismatches(study_dir, plan)
    if wrong:
        sys.exit(f"{study_dir}: runs that are not the config's ({args.config}); nothing "
                 "was written:\n  " + "\n  ".join(wrong))
    if missing and (len(missing) == len(plan.runs) or not args.allow_missing):
        sys.exit(f"{study_dir}: {len(missing)} of the config's {len(plan.runs)} runs have no "
                 "run folder" + (" (--allow-missing to go on)" if len(missing) < len(plan.runs)
                                 else "") + "; nothing was written:\n  " + "\n  ".join(missing))
    if args.out is None:
        args.out = REPO / "docs/results"
        print(f"paper_study: writing the committed results in {args.out} and README.md's "
              "table (--out DIR to write elsewhere)", flush=True)
    study = PaperStudy(study_dir, plan,
                       resamples=args.bootstrap or config.get("bootstrap", 200),
                       model=config.get("model", "paper"), jobs=args.jobs).compute()
    result = study.results
    commit = checkout_commit()
    python = (".venv/bin/python" if Path(sys.prefix).resolve() == (REPO / ".venv").resolve()
              else "python3")
    files = study.report(args.out, f"{python} scripts/paper_study.py " +
                         shlex.join(sys.argv[1:]), commit, prefix=args.prefix)
    # README links to docs/results: its table follows only that page.
    if not args.no_readme and args.out.resolve() == (REPO / "docs/results").resolve():
        update_readme(REPO / "README.md", result)
        files["readme"] = str(REPO / "README.md")
    for name, path in files.items():
        print(f"{name}: {path}")


if __name__ == "__main__":
    main()
