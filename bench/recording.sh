#!/usr/bin/env bash
# What recording costs on the node graph: `valvetrack run` of one case with the record node writing
# OUT/recording, against the same graph with --no-record (the record node only relays the report), in one
# run, alternating, N times each; prints the median wall times, their ratio and the recording's size.
#
#   sudo bench/recording.sh [small|full] [N] [PARAMS.json]
#
# Runs inside a private network namespace (DDS discovery stays on its loopback). Uses the valvetrack
# binary of $CARGO_TARGET_DIR (default target/) debug or release, whichever $PROFILE says (debug).
set -euo pipefail
cd "$(dirname "$0")/.."
size=${1:-small}
n=${2:-3}
params=${3:-}
bin=${CARGO_TARGET_DIR:-$PWD/target}/${PROFILE:-debug}/valvetrack
work=$(mktemp -d /tmp/vt-bench-recording.XXXXXX)
trap 'rm -rf "$work"' EXIT

if [ "${VT_IN_NETNS:-}" != 1 ]; then
    exec unshare -n env VT_IN_NETNS=1 bash -c \
        'ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec "$@"' \
        _ "$0" "$@"
fi

"$bin" -q phantom --size "$size" --seed 1 --out "$work/case" >/dev/null
run_args=("$work/case/case.yaml")
[ -n "$params" ] && run_args+=(--params "$params")

declare -a with without
for k in $(seq "$n"); do
    for mode in record no-record; do
        out="$work/out-$mode-$k"
        extra=()
        [ "$mode" = no-record ] && extra=(--no-record)
        start=$(date +%s.%N)
        "$bin" -q run "${run_args[@]}" --out "$out" "${extra[@]}" >/dev/null
        end=$(date +%s.%N)
        t=$(awk "BEGIN {print $end - $start}")
        if [ "$mode" = record ]; then with+=("$t"); size_bytes=$(du -sb "$out/recording" | cut -f1); else without+=("$t"); fi
        echo "run $k $mode: ${t} s" >&2
        rm -rf "$out/case"
    done
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
m_with=$(median "${with[@]}")
m_without=$(median "${without[@]}")
awk -v s="$size" -v n="$n" -v a="$m_with" -v b="$m_without" -v bytes="$size_bytes" 'BEGIN {
    printf "%s phantom, %d runs each (median): recorded %.2f s, not recorded %.2f s, ratio %.3f; recording %.1f MB\n",
        s, n, a, b, a / b, bytes / 1e6 }'
