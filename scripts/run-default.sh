#!/usr/bin/env bash
# The main job on the built-in default case, from a fresh machine: builds valvetrack and runs
# the whole method (`valvetrack run` without a case) on the default phantom: an adult
# trileaflet valve, TEE, full size. Writes the case to OUT/case/ and the results to OUT/.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/default}
cargo build --release --workspace --bins   # valvetrack and the node binaries it starts
bin=${CARGO_TARGET_DIR:-target}/release/valvetrack
"$bin" run --out "$out"
