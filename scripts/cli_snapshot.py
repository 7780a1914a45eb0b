"""Every printed number of the tapcell CLI on fixed inputs, for comparing two versions
of the code (a restructuring must not change any of them).

    python3 scripts/cli_snapshot.py EXPERIMENT_DIR OUT_DIR

EXPERIMENT_DIR holds the runs of a small coupling experiment, made once with
`tapcell experiment --dir EXPERIMENT_DIR --taps 3 --grains 276 --window 2`; the same
folder serves both versions.  Each command's output (JSON where there is a --json, with
wall-clock times and the folder names removed) goes to OUT_DIR/<name>.txt; compare two
snapshots with `diff -r`.
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

TIMING_KEYS = {"seconds", "dem_seconds", "elapsed", "wall", "flips_per_second",
               "attempts_per_second", "time"}


def commands(exp: Path, out: Path) -> dict:
    data = Path(__file__).resolve().parents[1] / "analysis" / "tapcell" / "data"
    mc = ["mc", "--delta", "0.2", "0.3", "--runs", "2", "--size", "24"]
    return {
        "cij": ["cij", "--json"],
        "edwards": ["edwards", "--delta", "0.3", "--X", "0.2355", "--json"],
        "edwards_grand": ["edwards", "--delta", "0.2", "--X", "0.3", "--grand", "--json"],
        "edwards_text": ["edwards", "--delta", "0.3", "--X", "0.2", "--model", "text", "--json"],
        "fit": ["fit", "--delta", "0.3", "--rho-a", "0.565", "--json"],
        "fit_table": ["fit", "--delta", "0.3", str(exp / "pure_0.3" / "taps.txt"),
                      "--window", "2", "--json"],
        "calibrate": ["calibrate", str(data / "paper_dem_triples.txt"), "--json"],
        "coupled": ["coupled", "--delta1", "0.2", "--delta2", "0.3", "--X1", "0.10", "--X2",
                    "0.24", "--coupling", "all", "--json"],
        "mc_energy": mc + ["--dA", "-1", "0", "1", "--json"],
        "mc_groups": mc + ["--dA", "0", "--areas", "paper", "--json"],
        "mc_temperature": mc + ["--temperature", "0.5", "1", "--json"],
        "areas": ["areas", "--delta", "0.3", "--json"],
        "taps": ["taps", str(exp / "pure_0.3" / "taps.txt"), "--json"],
        "classify": ["classify", str(exp / "pure_0.3" / "jammed.dump"), "--json"],
        "report": ["report", *(str(exp / c) for c in ("pure_0.2", "pure_0.3", "coupled_0.2_0.3")),
                   "--out", str(out / "report"), "--window", "2", "--json"],
        "experiment": ["experiment", "--dir", str(exp), "--taps", "3", "--grains", "276",
                       "--window", "2", "--analyse-only", "--out", str(out / "experiment"),
                       "--json"],
        "dem_skip": ["dem", "--cell", "pure_0.3", "--dir", str(exp / "pure_0.3"), "--taps", "3",
                     "--grains", "276"],
        "carry": ["carry", "pack", "--dir", str(exp), "--carry", str(out / "carry")],
    }


def normalise(value, folders):
    if isinstance(value, dict):
        return {k: normalise(v, folders) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [normalise(v, folders) for v in value]
    if isinstance(value, str):
        for name, folder in folders.items():
            value = value.replace(folder, name)
    return value


def main(exp: Path, out: Path) -> int:
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    folders = {"EXP": str(exp), "OUT": str(out)}
    for name, args in commands(exp, out).items():
        proc = subprocess.run(["tapcell", *args], capture_output=True, text=True)
        text = proc.stdout
        try:
            text = json.dumps(normalise(json.loads(text), folders), indent=1, sort_keys=True)
        except json.JSONDecodeError:
            text = "\n".join(l for l in normalise(text, folders).splitlines()
                             if l.split(":")[0] not in TIMING_KEYS)
        (out / f"{name}.txt").write_text(f"exit {proc.returncode}\n{text}\n"
                                         f"{normalise(proc.stderr, folders)}")
        print(f"{name}: exit {proc.returncode}")
    # The files the report, the experiment and the carry write, besides the figures.
    for path in sorted(out.rglob("*")):
        if path.suffix in (".png",) or path.is_dir():
            continue
        if path.suffix == ".json":
            path.write_text(json.dumps(normalise(json.loads(path.read_text()), folders),
                                       indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()))
