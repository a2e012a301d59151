#!/usr/bin/env bash
# Runs fuzz targets one after the other, single-process (-jobs=1 -workers=1), each for SECONDS,
# corpora and artifacts outside the repository; prints per target executions, final cov/ft and
# the elapsed second of the last new coverage (the start of the plateau).
#   fuzz/run.sh SECONDS [TARGET...]        (default: every target)
set -euo pipefail
cd "$(dirname "$0")"
seconds=${1:-240}; shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || mapfile -t targets < <(RUSTC_BOOTSTRAP=1 cargo fuzz list)
export RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-/work/fuzz-target}
work=${FUZZ_WORK:-/work/fuzz-work}
declare -A max_len=([mesh_vtk]=8192 [mesh_vtp]=8192 [mesh_ply]=8192 [mesh_stl]=8192 [mesh_obj]=8192
  [mcap_recording]=16384 [greedy_mat]=1024 [itk_transform]=2048 [chunk_reassembly]=1024)
cargo fuzz build -O "${targets[@]/#/--}" >/dev/null 2>&1 || cargo fuzz build -O
for t in "${targets[@]}"; do
  mkdir -p "$work/$t/corpus" "$work/$t/artifacts"
  [ -d "seeds/$t" ] && cp -n seeds/"$t"/* "$work/$t/corpus/" 2>/dev/null || true
  (cd "$work/$t" && rm -f fuzz-0.log && "$CARGO_TARGET_DIR/x86_64-unknown-linux-gnu/release/$t" corpus \
     -jobs=1 -workers=1 -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 \
     -max_len="${max_len[$t]:-4096}" -artifact_prefix=artifacts/ -print_final_stats=1 >/dev/null 2>&1 || true)
  python3 summarise.py "$work/$t/fuzz-0.log" "$t" "$seconds"
done
