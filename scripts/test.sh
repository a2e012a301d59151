#!/usr/bin/env bash
# The one command that runs every test of valvetrack, from a fresh machine:
#   1. a Python venv (.venv) with the pinned third-party reference tools
#      (nibabel, SimpleITK, surface-distance, meshio) for the interop tests;
#   2. the Rust tests of every crate (cargo nextest);
#   3. the interop tests (pytest), which run the built `valvetrack` binary
#      beside the reference tools.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

venv=${VALVETRACK_VENV:-$root/.venv}
req=tests/interop/requirements.txt
stamp=$venv/.requirements.sha256
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    echo "== setting up the Python venv for the interop tests ($venv)"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$req"
    echo "$want" > "$stamp"
fi

if ! cargo nextest --version >/dev/null 2>&1; then
    echo "== installing cargo-nextest"
    cargo install --locked cargo-nextest
fi

echo "== building"
cargo build --workspace --bins

echo "== Rust tests"
cargo nextest run --workspace --no-fail-fast

echo "== interop tests against nibabel, SimpleITK, surface-distance, meshio, VTK, Greedy"
export VALVETRACK_BIN="${CARGO_TARGET_DIR:-$root/target}/debug/valvetrack"
"$venv/bin/python" -m pytest -q tests/interop
