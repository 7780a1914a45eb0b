#!/usr/bin/env bash
# Sets everything up and runs all tests: the C++ unit tests (ctest) and the Python
# and DEM tests (pytest).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$here/scripts/setup.sh"
source "$here/scripts/env.sh"
echo "== C++ unit tests"
ctest --test-dir "$here/build" --output-on-failure
echo "== Python and DEM tests"
cd "$here"
TAPCELL_REQUIRE_LMP=1 "$here/.venv/bin/python" -m pytest tests --strict-markers -rs --durations=25 "$@"
