#!/usr/bin/env python3
"""Hand mutants of the C++ logic's core lines: each one is built into the unit tests
(tapcell_core and tests/cpp, in a scratch copy of the checkout) and must make at least
one GoogleTest fail.

    python3 scripts/cpp_mutants.py [--out out/cpp_mutants]

Prints one line per mutant: the file, the change, and the tests that killed it (or
SURVIVED); exits 1 if one survived.  The table in docs/testing.md is its output.  Not in
CI: each mutant is a rebuild (about 20 s on one core).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# (file, original text, mutant text): each original occurs once in its file.
MUTANTS = [
    ("fix_tap/tap_logic.cpp", "return std::sqrt(2.0 * gravity * energy_mgd * diameter);",
     "return std::sqrt(gravity * energy_mgd * diameter);"),
    ("fix_tap/tap_logic.cpp", "(0.1631 * poisson + 0.8766)", "(0.1631 * poisson + 0.8)"),
    ("fix_tap/tap_logic.cpp", "times.hertz_pair = hertz(0.5 * mass, 0.5 * radius, 0.5 * plane);",
     "times.hertz_pair = hertz(0.5 * mass, 0.5 * radius, plane);"),
    ("fix_tap/tap_logic.cpp", "times.hertz_wall = hertz(mass, radius, 0.5 * plane);",
     "times.hertz_wall = hertz(0.5 * mass, radius, 0.5 * plane);"),
    ("fix_tap/tap_logic.cpp", "if (ke_per_grain_mgd >= threshold_) {",
     "if (ke_per_grain_mgd > 10 * threshold_) {"),
    ("fix_tap/tap_logic.cpp", "if (steps_in_tap_ - quiet_since_ + 1 >= hold_)",
     "if (steps_in_tap_ - quiet_since_ >= hold_)"),
    ("fix_tap/tap_logic.cpp", "if (steps_in_tap_ >= max_steps_) return record(TapEvent::RecordTimedOut);",
     "if (steps_in_tap_ > max_steps_) return record(TapEvent::RecordTimedOut);"),
    ("fix_tap/tap_logic.cpp", "return available > 0.0 && available >= needed;",
     "return available > 0.0;"),
    ("compute_config/config_geometry.cpp", "if (value < best) best = value;",
     "if (value > best) best = value;"),
    ("compute_config/config_geometry.cpp", "if (sides.size() != 6) return 0;",
     "if (sides.size() < 5) return 0;"),
    ("compute_config/config_geometry.cpp", "if (da <= 0.0) out.push_back(a);",
     "if (da < 0.0) out.push_back(a);"),
    ("lmp_driver/cell_checks.cpp", "for (long long d = 2; d * d <= n; ++d)",
     "for (long long d = 2; d * d < n; ++d)"),
    ("lmp_driver/cell_checks.cpp", "require(delta1 < delta2, request,",
     "require(delta1 <= delta2, request,"),
    ("lmp_driver/cell_checks.cpp", "require(delta > 0.0 && delta < kDeltaMax,",
     "require(delta > 0.0 && delta <= kDeltaMax + 0.1,"),
    ("lmp_driver/cell_checks.cpp", "if (it == run.end() && pair.first == known.first) held = known.second;",
     "if (it == run.end() && pair.first == known.first) held = \"nothing\";"),
    ("lmp_driver/cell_checks.cpp", 'require(value == "on" || value == "off", request, "tangential_damping", "on or off");',
     'require(value != "", request, "tangential_damping", "on or off");'),
    ("liggghts_src/restart_record.cpp", "0xEDB88320u ^ (c >> 1)", "0xEDB88321u ^ (c >> 1)"),
    ("liggghts_src/restart_record.cpp", "written >= 0.5 * previous_bytes",
     "written >= 0.0 * previous_bytes"),
    ("liggghts_src/restart_record.cpp", "if (rename(partial.c_str(), restart_file.c_str()) != 0) return false;",
     "rename(partial.c_str(), restart_file.c_str());"),
    ("compute_config/config_settings.cpp", "<< kArea + 1 <<", "<< kArea <<"),
    ("compute_config/config_settings.cpp", '" per_stripe " << kPerStripe',
     '" per_stripe " << kPerRange'),
]

COPIED = ("CMakeLists.txt", "fix_tap", "compute_config", "liggghts_src", "lmp_driver",
          "tests/cpp")
TESTS = ["test_tap_logic", "test_config_geometry", "test_cell_checks",
         "test_restart_record", "test_stepped_wall"]


def sh(command, cwd, check=True):
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    if check and done.returncode != 0:
        raise SystemExit(f"cpp_mutants: {' '.join(command)} failed:\n{done.stdout[-3000:]}"
                         f"{done.stderr[-3000:]}")
    return done


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "out" / "cpp_mutants")
    args = parser.parse_args()
    tree = args.out / "tree"
    if tree.exists():
        shutil.rmtree(tree)
    for name in COPIED:
        source, target = REPO / name, tree / name
        target.parent.mkdir(parents=True, exist_ok=True)
        (shutil.copytree if source.is_dir() else shutil.copy2)(source, target)
    build = tree / "build"
    sh(["cmake", "-S", str(tree), "-B", str(build), "-G", "Ninja",
        "-DCMAKE_BUILD_TYPE=Release"], tree)
    sh(["cmake", "--build", str(build), "--target", *TESTS], tree)
    clean = sh(["ctest", "--test-dir", str(build)], tree, check=False)
    if clean.returncode != 0:
        raise SystemExit("cpp_mutants: the unmutated tests fail:\n" + clean.stdout[-3000:])
    survived = 0
    for path, original, mutant in MUTANTS:
        file = tree / path
        text = file.read_text()
        if text.count(original) != 1:
            raise SystemExit(f"cpp_mutants: {path}: '{original}' is not there exactly once")
        file.write_text(text.replace(original, mutant))
        try:
            built = sh(["cmake", "--build", str(build), "--target", *TESTS], tree, check=False)
            if built.returncode != 0:
                killed = ["(does not build)"]
            else:
                run = sh(["ctest", "--test-dir", str(build)], tree, check=False)
                killed = re.findall(r"Test +#\d+: (\S+) .*\*\*\*(?:Failed|Exception)",
                                    run.stdout)
        finally:
            file.write_text(text)
        survived += not killed
        print(f"{path}: `{original}` -> `{mutant}`: "
              + (", ".join(killed) if killed else "SURVIVED"), flush=True)
    print(f"C++ hand mutants: {len(MUTANTS) - survived} killed of {len(MUTANTS)}")
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())
