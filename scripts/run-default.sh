#!/usr/bin/env bash
# The main job on the built-in default case, from a fresh machine: builds valvetrack,
# generates the default phantom (adult trileaflet valve, TEE, full size) and checks it.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/default}
cargo build --release --bin valvetrack
bin=${CARGO_TARGET_DIR:-target}/release/valvetrack
"$bin" phantom --valve tav --age adult --modality tee --seed 1 --size full --out "$out" --preview "$out/preview.png"
"$bin" check "$out/case.yaml"
