#!/usr/bin/env python3
"""Moving a full-size payload between two node processes over DDS (vt-ros chunked transport,
the `vt-ros-probe` sender and receiver) against a plain TCP copy of the same number of bytes
between two processes on the same machine, in one run. Prints a Markdown table with the
ratios (time and peak memory) for the README.

Runs itself inside a private network namespace (DDS discovery must not leave the machine):

    sudo ./bench/transfer.py [--target DIR] [--repeat 3] [--profile debug|release]
"""
import argparse
import os
import re
import resource
import socket
import statistics
import subprocess
import sys
import time

SIZES_MIB = [10, 40, 96]  # a 10–40 MB volume; 96 MiB ≈ a full-size f64 displacement field (160³ × 3 × 8 B)


def in_private_network():
    if os.environ.get("VT_BENCH_NETNS") == "1":
        return
    setup = "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec \"$@\""
    env = dict(os.environ, VT_BENCH_NETNS="1")
    os.execvpe("unshare", ["unshare", "-n", "bash", "-c", setup, "_", sys.executable, *sys.argv], env)


def dds_once(probe, mib, domain):
    receiver = subprocess.Popen([probe, "receive", str(domain), "/bench", "1"], stdout=subprocess.PIPE, text=True)
    time.sleep(0.5)
    sender = subprocess.run([probe, "send", str(domain), "/bench", str(mib), str(1 << 20), "4", "120"],
                            capture_output=True, text=True, check=True)
    out, _ = receiver.communicate(timeout=180)
    received = re.search(r"received (\d+) (\w+) ([\d.]+)", out)
    sent = re.search(r"sent (\d+) (\w+) ([\d.]+)", sender.stdout)
    assert received and sent and received.group(2) == sent.group(2), (out, sender.stdout)
    rss = lambda text: float(re.search(r"peak_rss_mib ([\d.]+)", text).group(1))
    return float(sent.group(3)), rss(sender.stdout), rss(out)


TCP_CHILD = r"""
import resource, socket, sys, time
role, port, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
if role == "recv":
    srv = socket.socket(); srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(("127.0.0.1", port)); srv.listen(1); print("ready", flush=True)
    conn, _ = srv.accept(); buf = bytearray(n); view = memoryview(buf); got = 0
    while got < n:
        k = conn.recv_into(view[got:], min(n - got, 1 << 20)); got += k
    conn.sendall(b"k")
else:
    data = bytes(n); s = socket.create_connection(("127.0.0.1", port)); t0 = time.perf_counter()
    s.sendall(data); s.recv(1); print("seconds", time.perf_counter() - t0)
print("peak_rss_mib", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, flush=True)
"""


def tcp_once(mib, port):
    n = mib << 20
    recv = subprocess.Popen([sys.executable, "-c", TCP_CHILD, "recv", str(port), str(n)], stdout=subprocess.PIPE, text=True)
    recv.stdout.readline()
    send = subprocess.run([sys.executable, "-c", TCP_CHILD, "send", str(port), str(n)], capture_output=True, text=True, check=True)
    out, _ = recv.communicate(timeout=60)
    seconds = float(re.search(r"seconds ([\d.e-]+)", send.stdout).group(1))
    rss = lambda text: float(re.search(r"peak_rss_mib ([\d.]+)", text).group(1))
    return seconds, rss(send.stdout), rss(out)


def main():
    in_private_network()
    ap = argparse.ArgumentParser()
    ap.add_argument("--target", default=os.environ.get("CARGO_TARGET_DIR", "target"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", default="debug", help="debug (the workspace's dev profile is optimised, opt-level 2) or release")
    args = ap.parse_args()
    probe = os.path.join(args.target, args.profile, "vt-ros-probe")
    if not os.path.exists(probe):
        flags = ["--release"] if args.profile == "release" else []
        subprocess.run(["cargo", "build", *flags, "-p", "vt-ros", "--bin", "vt-ros-probe"], check=True)
    print("| payload | DDS (vt-ros) | TCP copy | time ratio | peak RSS sender+receiver DDS / TCP | memory ratio |")
    print("|---|---|---|---|---|---|")
    for k, mib in enumerate(SIZES_MIB):
        dds = [dds_once(probe, mib, 120 + k) for _ in range(args.repeat)]
        tcp = [tcp_once(mib, 47000 + 10 * k + r) for r in range(args.repeat)]
        t_dds, t_tcp = statistics.median(d[0] for d in dds), statistics.median(t[0] for t in tcp)
        m_dds, m_tcp = max(d[1] + d[2] for d in dds), max(t[1] + t[2] for t in tcp)
        print(f"| {mib} MiB | {t_dds:.3f} s ({mib / t_dds:.0f} MiB/s) | {t_tcp:.3f} s ({mib / t_tcp:.0f} MiB/s) "
              f"| {t_dds / t_tcp:.1f}× | {m_dds:.0f} / {m_tcp:.0f} MiB | {m_dds / m_tcp:.1f}× |", flush=True)


if __name__ == "__main__":
    main()
