#!/usr/bin/env bash
# One entry point for every development task. Creates (or reuses) the pinned environment first.
#   ./dev.sh demo    fill the holes of the shipped sample scan, write the result and a JSON report
#   ./dev.sh test    lint, type-check and run all tests (what CI runs)
#   ./dev.sh bench   run the benchmark side by side with the peers (see tests/benchmark/)
#   ./dev.sh fuzz    the full fuzz run (see tests/fuzz/)
#   ./dev.sh build   build and validate the extension zip into dist/
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"

find_python() {
  for cand in "${PYTHON:-}" python3.11 python3 python; do
    [ -n "$cand" ] || continue
    if command -v "$cand" >/dev/null 2>&1 &&
       "$cand" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
      echo "$cand"; return 0
    fi
  done
  echo "error: Python 3.11 is required (Blender's bpy 5.0.1 module is built for CPython 3.11 only)." >&2
  echo "       Install Python 3.11 and put python3.11 on PATH, or set PYTHON=/path/to/python3.11." >&2
  return 1
}

# make_env DIR REQUIREMENTS: create DIR as a venv and install the pinned requirements once.
make_env() {
  local dir="$1" req="$2" stamp="$1/.installed"
  if [ -f "$stamp" ] && cmp -s "$req" "$stamp"; then return 0; fi
  local py; py="$(find_python)"
  [ -x "$dir/bin/python" ] || "$py" -m venv "$dir"
  "$dir/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip >&2
  "$dir/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" >&2
  cp "$req" "$stamp"
}

env_dev() { make_env .venv requirements-dev.txt; }

cmd="${1:-help}"; shift || true
case "$cmd" in
  demo)
    env_dev
    mkdir -p out
    .venv/bin/python eafm_addon/batch.py tests/data/bunny10k_textured.obj out/bunny_filled.obj \
      --report out/bunny_report.json --overwrite "$@"
    ;;
  test)
    env_dev
    .venv/bin/ruff check core eafm_addon tests
    # mypy sees the repository root as the package it is inside Blender; the checkout's folder
    # name may not be a valid one, so check it through a link with the extension's name
    link_dir="$(mktemp -d)"; ln -s "$here" "$link_dir/eafm_hole_fill"
    (cd "$link_dir" && "$here/.venv/bin/mypy" --config-file "$here/pyproject.toml" \
      -p eafm_hole_fill.core -p eafm_hole_fill.eafm_addon)
    rm -rf "$link_dir"
    .venv/bin/python -m pytest "$@"
    # the add-on again on the oldest supported Blender, 4.2 LTS
    make_env .venv-bl42 requirements-bl42.txt
    .venv-bl42/bin/python -m pytest tests/addon -q
    ;;
  bench)
    env_dev
    make_env .venv-bench tests/benchmark/requirements.txt
    .venv-bench/bin/python tests/benchmark/run.py "$@"
    ;;
  fuzz)
    env_dev
    .venv/bin/python tests/fuzz/run.py "$@"
    ;;
  build)
    env_dev
    .venv/bin/python tests/tools/build_extension.py "$@"
    ;;
  *)
    sed -n '2,8p' "$0"
    ;;
esac
