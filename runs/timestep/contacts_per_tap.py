#!/usr/bin/env python3
"""How many contacts a tap has, step by step: could a smaller step be used only while
grains collide?  LIGGGHTS has one timestep for all grains, so such a scheme saves steps
only where no contact at all is open.  This branches one tap from a run folder's last
restart (its own cell and physics, from its cell.txt) into a new folder, with the
deck plus a per-step record of the open grain-pair contacts, the grains touching floor
or walls and the mean height, and summarises them per phase of the tap.

    .venv/bin/python runs/timestep/contacts_per_tap.py --run RUN_FOLDER [--work out/contacts]
        [--out docs/timestep] [--lmp lmp]

Writes WORK/deck.in, WORK/run (the branched run, with contacts.txt) and
OUT/contacts_per_tap.md, .json and .png.  WORK/run must not exist (nothing is
overwritten).
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np

from tapcell.dem.runfolder import read_cell, taps_done
from tapcell.dem.runner import checkout_commit
from tapcell.files import save_figure, write_text_atomic

REPO = Path(__file__).resolve().parents[2]
MARKER = "\nthermo_style"
# Inserted before the deck's thermo_style: one row per step (contact/atom counts each
# pair twice; a grain touches floor or a wall when its centre is nearer than d_p/2).
MEASUREMENT = """
compute      contacts_atom all contact/atom
compute      contacts_sum all reduce sum c_contacts_atom
variable     touching atom (z<0.5*${dp})+(y<0.5*${dp})+(y>${W}-0.5*${dp})
compute      touching_sum all reduce sum v_touching
compute      height_mean all reduce ave z
variable     pair_contacts equal c_contacts_sum/2
variable     mean_height equal c_height_mean/${dp}
fix          contacts all ave/time 1 1 1 v_pair_contacts c_touching_sum v_mean_height &
             file ${out}/contacts.txt
"""


def relative(word: str) -> str:
    return word.replace(str(REPO) + "/", "")


def measurement_deck(kind: str) -> str:
    if kind != "pure":        # the coupled cell's rear wall is stepped: no single ${W}
        raise SystemExit(f"contacts_per_tap: a pure cell's run folder is needed, got {kind}")
    deck = (REPO / "inputs" / f"tap_{kind}.in").read_text()
    if deck.count(MARKER) != 1:
        raise SystemExit(f"contacts_per_tap: inputs/tap_{kind}.in has no single "
                         f"'thermo_style' line to insert the record before")
    return deck.replace(MARKER, MEASUREMENT + MARKER)


def branch(run: Path, work: Path, lmp: str) -> tuple[Path, list, dict]:
    for name in ("tap.restart", "cell.txt", "taps.txt"):
        if not (run / name).is_file():
            raise SystemExit(f"contacts_per_tap: {run} has no {name} (--run: a run folder)")
    cell = read_cell(run)
    kind = cell["cell"]
    deck_text = measurement_deck(kind)
    done = taps_done(run)
    target = work / "run"
    if target.exists():
        raise SystemExit(f"contacts_per_tap: {target} exists: remove it or give another "
                         f"--work (nothing is overwritten)")
    work.mkdir(parents=True, exist_ok=True)
    deck = work / "deck.in"
    write_text_atomic(deck, deck_text)
    variables = {key: (f"{value:.10g}" if isinstance(value, float) else value)
                 for key, value in cell.items() if key != "cell"}
    variables.update(out=str(target), resume=1, restart_from=str(run / "tap.restart"),
                     taps=done + 1, restart_every=0)
    command = [lmp, "-log", "none", "-in", str(deck)]
    for key, value in variables.items():
        command += ["-var", key, str(value)]
    print("contacts_per_tap:", shlex.join(command), flush=True)
    finished = subprocess.run(command, capture_output=True, text=True)
    if finished.returncode != 0:
        tail = "\n".join((finished.stdout + finished.stderr).splitlines()[-15:])
        raise SystemExit(f"contacts_per_tap: lmp failed ({finished.returncode}):\n{tail}")
    return target / "contacts.txt", command, cell


def phases(step, pairs, touching, height) -> dict:
    """The flight: from the lift to the step where the mean height, past its top, is
    back at its value before the lift; the settling: the rest of the tap."""
    top = int(np.argmax(height))
    back = top + int(np.argmax(height[top:] <= height[0])) if np.any(height[top:] <= height[0]) \
        else len(height)
    parts = {"flight": slice(0, back), "settling": slice(back, len(step))}
    summary = {}
    for name, part in parts.items():
        p, t = pairs[part], touching[part]
        summary[name] = {"steps": int(len(p)),
                         "pair_contacts_min": int(p.min()) if len(p) else None,
                         "pair_contacts_median": float(np.median(p)) if len(p) else None,
                         "touching_min": int(t.min()) if len(t) else None,
                         "steps_without_contact": int(np.sum((p == 0) & (t == 0)))}
    return summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, required=True,
                        help="a run folder with cell.txt, taps.txt and tap.restart")
    parser.add_argument("--work", type=Path, default=REPO / "out" / "contacts")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "timestep")
    parser.add_argument("--lmp", default="lmp")
    args = parser.parse_args()
    record, command, cell = branch(args.run.absolute(), args.work.absolute(), args.lmp)

    step, pairs, touching, height = np.loadtxt(record, comments="#", ndmin=2).T
    dump = (args.work / "run" / "jammed.dump").read_text().splitlines()
    grains = int(dump[dump.index("ITEM: NUMBER OF ATOMS") + 1])
    summary = phases(step, pairs, touching, height)
    summary.update(grains=grains, steps=int(len(step)),
                   dt=cell["dt"], run=str(args.run),
                   steps_without_contact=int(np.sum((pairs == 0) & (touching == 0))),
                   pair_contacts_min=int(pairs.min()), pair_contacts_max=int(pairs.max()),
                   command=shlex.join([".venv/bin/python", "runs/timestep/contacts_per_tap.py"]
                                      + sys.argv[1:]),
                   lmp_command=shlex.join(relative(word) for word in command),
                   commit=checkout_commit())
    args.out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out / "contacts_per_tap.json", json.dumps(summary, indent=1) + "\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(step - step[0], pairs / grains, label="open grain-pair contacts per grain")
    ax.plot(step - step[0], touching / grains, label="grains touching floor or a wall, share")
    ax.set_xlabel(f"steps since the lift (dt = {cell['dt']:g} s)")
    ax.set_ylim(bottom=0)
    twin = ax.twinx()
    twin.plot(step - step[0], height, color="0.5", lw=0.8, ls="--")
    twin.set_ylabel("mean height (d_p), dashed")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    save_figure(fig, args.out / "contacts_per_tap.png")

    flight, settling = summary["flight"], summary["settling"]
    lines = [
        f"# Contacts per step of a tap ({grains} grains, pure delta = {cell.get('delta', '')}, "
        f"dt = {cell['dt']:g} s)", "",
        f"Command: `{summary['command']}` (commit {summary['commit']}; the lmp command is "
        f"in contacts_per_tap.json).  One tap branched "
        f"from the run's last restart; per step the open grain-pair contacts (overlapping "
        f"pairs), the grains touching floor or a wall and the mean height.", "",
        "| phase | steps | pair contacts, least | median | grains touching a wall, least "
        "| steps without any contact |",
        "|---|---|---|---|---|---|"]
    for name, part in (("flight", flight), ("settling", settling)):
        lines.append(f"| {name} | {part['steps']} | {part['pair_contacts_min']} | "
                     f"{part['pair_contacts_median']:.0f} | {part['touching_min']} | "
                     f"{part['steps_without_contact']} |")
    lines += ["", "The flight ends where the mean height, past its top, is back at its value "
              "before the lift.", "", "![contacts per step](contacts_per_tap.png)", ""]
    write_text_atomic(args.out / "contacts_per_tap.md", "\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
