"""The steps of a tap by phase (tapcell.pipeline.protocol_scan.tap_phases) are fix tap's:
its flight, hold and sampling as it prints them, at a protocol other than the decks'."""

import re

from tapcell.dem.runfolder import RunFolder
from tapcell.pipeline.protocol_scan import tap_phases


def test_the_phases_of_a_tap_are_fix_taps_flight_and_hold(lmp, repo, tmp_path):
    out = tmp_path / "run"
    code, output = lmp(repo / "inputs" / "tap_pure.in",
                       {"ngrains": 690, "taps": 2, "out": out, "energy": 5,
                        "gravity": 19.62, "restart_every": 0})
    assert code == 0, output[-3000:]
    said = re.search(r"flight (\d+) steps; jammed when KE < \S+ m g d_p for (\d+) steps "
                     r"\(\S+ s\), sampled every (\d+) steps", output)
    assert said, output[-2000:]
    flight, hold, every = (int(g) for g in said.groups())
    run = RunFolder(out)
    phases = tap_phases(run.cell, run.table["steps"])
    assert phases["flight"][0] == 0 and (phases["flight"][1:] == flight).all()
    # the hold ends on a sample: hold steps rounded up to whole samples, and the step
    # of the record itself
    assert (phases["hold"] == every * -(-(hold - 1) // every) + 1).all()
    assert (phases["settle"] > 0).all()
    total = phases["flight"] + phases["settle"] + phases["hold"]
    assert (total == run.table["steps"]).all()
