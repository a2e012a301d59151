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

# iproute2 (ip) and util-linux (unshare) make the private networks the DDS tests run in;
# libssl-dev and pkg-config build openssl-sys (DDS Security: RustDDS's `security` feature).
if ! command -v ip >/dev/null || ! command -v unshare >/dev/null || ! pkg-config --exists openssl 2>/dev/null; then
    echo "== installing iproute2, util-linux, libssl-dev and pkg-config"
    apt-get update -qq && apt-get install -y -qq iproute2 util-linux libssl-dev pkg-config
fi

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
cargo fetch
cargo build --workspace --bins
cargo build -p vt-record --example record_sample
cargo nextest run --workspace --no-run

# Every test runs inside a private network namespace (loopback only, multicast on lo): the
# DDS nodes discover each other by multicast, and that must never leave through the
# machine's real interfaces. Tests that need several hosts make further namespaces
# inside this one (ip netns + veth). Needs root (or CAP_SYS_ADMIN + CAP_NET_ADMIN).
in_private_network() {
    unshare -n bash -c 'ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec "$@"' _ "$@"
}
if ! in_private_network true; then
    echo "error: cannot make a private network namespace (unshare -n, ip from iproute2): run the tests as root" >&2
    exit 1
fi

echo "== Rust tests (in a private network namespace)"
in_private_network cargo nextest run --workspace --no-fail-fast

echo "== interop tests against nibabel, SimpleITK, surface-distance, meshio, VTK, Greedy"
export VALVETRACK_BIN="${CARGO_TARGET_DIR:-$root/target}/debug/valvetrack"
export RECORD_SAMPLE_BIN="${CARGO_TARGET_DIR:-$root/target}/debug/examples/record_sample"
in_private_network "$venv/bin/python" -m pytest -q tests/interop
