#!/usr/bin/env bash
# tapcell set-up on a fresh Debian machine: system packages, the `lmp` executable
# (installed to /usr/local/bin), and the Python package with its test tools.
# Safe to run again: it skips what is already there.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

packages=(liggghts libliggghts-dev openmpi-bin libopenmpi-dev libeigen3-dev
          cmake ninja-build g++ libgtest-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
fi

echo "setup: building lmp"
cmake -S "$here" -B "$here/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$here/build" -- -j2 >/dev/null
prefix=/usr/local
[ -w "$prefix/bin" ] || prefix="$HOME/.local"
cmake --install "$here/build" --prefix "$prefix" >/dev/null
echo "setup: lmp installed as $prefix/bin/lmp"

echo "setup: installing the tapcell Python package"
python3 -m pip install -q --disable-pip-version-check -e "$here/analysis[test]" 2>&1 |
  grep -v "Running pip as the 'root' user" || true
command -v tapcell >/dev/null || { echo "setup: tapcell is not on PATH" >&2; exit 1; }
