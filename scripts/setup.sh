#!/usr/bin/env bash
# tapcell set-up on a fresh Debian machine: system packages, the `lmp` executable
# (installed to /usr/local/bin), and the Python package with its test tools in a
# virtual environment of Debian's own python3 (.venv/ in the checkout; Debian's Python
# is externally managed, PEP 668), with `tapcell` and `snakemake` launchers beside
# `lmp`, so that the README's commands need no
# activation step.  Safe to run again: it skips what is already there.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

packages=(liggghts libliggghts-dev openmpi-bin libopenmpi-dev libeigen3-dev
          cmake ninja-build g++ libgtest-dev python3 python3-venv python3-pip ffmpeg)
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

# Debian's python3, whatever else comes first on PATH (a pyenv or conda one).
python=/usr/bin/python3
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import sys" 2>/dev/null; then
  echo "setup: making the virtual environment $venv from $python"
  rm -rf "$venv"
  "$python" -m venv "$venv"
fi
echo "setup: installing the tapcell Python package into $venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check -e "$here/analysis[test]"

# Launchers beside lmp.  A snakemake that is not ours is left alone.
for tool in tapcell snakemake; do
  target="$prefix/bin/$tool"
  if [ "$tool" = snakemake ] && [ -e "$target" ] && ! grep -q "tapcell launcher" "$target" 2>/dev/null; then
    echo "setup: $target exists and is not tapcell's; use $venv/bin/snakemake"
    continue
  fi
  mkdir -p "$prefix/bin"
  printf '#!/bin/sh\n# tapcell launcher (scripts/setup.sh): the project environment of %s\nexec "%s/bin/%s" "$@"\n' \
    "$here" "$venv" "$tool" > "$target.partial"
  chmod +x "$target.partial"
  mv "$target.partial" "$target"
done
echo "setup: tapcell and snakemake launchers in $prefix/bin"
command -v tapcell >/dev/null || { echo "setup: $prefix/bin is not on PATH" >&2; exit 1; }
