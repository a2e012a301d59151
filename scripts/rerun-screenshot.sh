#!/usr/bin/env bash
# The README's picture of the Rerun inspection (docs/rerun-view.png): a real phantom run logged
# with `valvetrack run --rerun`, served by the `rerun` CLI's web viewer (pip rerun-sdk 0.36.3,
# the version of the crate) on 127.0.0.1 only, rendered by headless Chromium with software
# WebGL and captured over the DevTools protocol (scripts/cdp_screenshot.py). Not part of CI:
# it needs the chromium package and ~3 minutes.
#
#   scripts/rerun-screenshot.sh [WORK_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
work=${1:-$(mktemp -d /tmp/rerun-screenshot.XXXXXX)}
mkdir -p "$work"
export CI=1  # Rerun's usage analytics stay off

if ! command -v chromium >/dev/null; then
    apt-get update -qq && apt-get install -y -qq chromium
fi
venv=${RERUN_VENV:-$work/venv}
if [ ! -x "$venv/bin/rerun" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check "rerun-sdk==0.36.3" "websocket-client==1.8.0" "pillow==11.3.0"
fi

bin=${VALVETRACK_BIN:-}
if [ -z "$bin" ]; then
    cargo build --quiet -p valvetrack
    bin=${CARGO_TARGET_DIR:-$root/target}/debug/valvetrack
fi
# A small adult trileaflet TEE phantom with the paper's parameters (a coarser medial mesh for speed).
rm -rf "$work/case" "$work/out" "$work/run.rrd"
"$bin" --quiet phantom --size small --seed 1 --out "$work/case"
"$bin" --quiet run "$work/case/case.yaml" --out "$work/out" --edge-mm 1.0 --in-process --rerun "$work/run.rrd"

"$venv/bin/rerun" --bind 127.0.0.1 --web-viewer --web-viewer-port 9090 --port 9877 "$work/run.rrd" \
    >"$work/rerun.log" 2>&1 &
viewer=$!
trap 'kill "$viewer" 2>/dev/null || true; wait "$viewer" 2>/dev/null || true' EXIT
sleep 5
url="http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9877%2Fproxy"
"$venv/bin/python" scripts/cdp_screenshot.py "$url" "$work/shot.png" "${WAIT_S:-90}" 1600 1000

# A 256-colour palette keeps the picture well under 500 kB.
"$venv/bin/python" - "$work/shot.png" docs/rerun-view.png <<'PY'
import os, sys
from PIL import Image
src, dst = sys.argv[1], sys.argv[2]
img = Image.open(src).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
tmp = dst + ".tmp"
img.save(tmp, format="PNG", optimize=True)
os.replace(tmp, dst)
print(f"{dst}: {os.path.getsize(dst)} bytes")
PY
