#!/usr/bin/env bash
# The cohort benchmark of issue 6: 12 phantom cases (trileaflet / bicuspid / unicuspid ×
# adult / pediatric × TEE / CT) through `valvetrack cohort`, which writes the paper's
# Table 3 / Table 4 / Fig. 7 outputs. Usage: bench/cohort.sh [small|full] [OUT] [JOBS] [PARAMS.json]
# (small phantoms: pass bench/small-params.json, 1.5 mm FE edges as in the pipeline tests)
# Full size takes about 3 minutes per case on the 2-core development machine.
# VALVETRACK_BIN=path uses that binary instead of building the release one (the dev profile
# is optimised too, and a release build with Rerun takes ~25 minutes here).
set -euo pipefail
cd "$(dirname "$0")/.."
size=${1:-full}
out=${2:-out/cohort-$size}
jobs=${3:-1}
params=()
[ -n "${4:-}" ] && params=(--params "$4")
bin=${VALVETRACK_BIN:-}
if [ -z "$bin" ]; then
  cargo build --release --bin valvetrack
  bin=${CARGO_TARGET_DIR:-target}/release/valvetrack
fi
cases=()
for valve in tav bav uav; do
  for age in adult pediatric; do
    for modality in tee ct; do
      dir="$out/cases-in/$valve-$age-$modality"
      [ -f "$dir/case.yaml" ] || "$bin" -q phantom --valve "$valve" --age "$age" --modality "$modality" \
        --seed 1 --size "$size" --out "$dir"
      cases+=("$dir/case.yaml")
    done
  done
done
"$bin" cohort "${cases[@]}" --jobs "$jobs" "${params[@]}" --out "$out"
