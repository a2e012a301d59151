#!/usr/bin/env python3
"""Summarises a libFuzzer log: executions, rate, final cov/ft/corpus, the last execution that
found new coverage (and its approximate second), crash/timeout lines. Usage: summarise.py LOG TARGET SECONDS"""
import re, sys
log, target, seconds = sys.argv[1], sys.argv[2], int(sys.argv[3])
lines = open(log, errors="replace").read().splitlines()
stats = [l for l in lines if re.match(r"#\d+\s", l)]
last = stats[-1] if stats else ""
new = [l for l in stats if re.search(r"\bNEW\b", l)]
def num(l, key):
    m = re.search(key + r":\s*(\d+)", l); return int(m.group(1)) if m else None
execs = num(" ".join(l for l in lines if "stat::number_of_executed_units" in l), "stat::number_of_executed_units")
rate = num(" ".join(l for l in lines if "stat::average_exec_per_sec" in l), "stat::average_exec_per_sec")
crashes = [l for l in lines if "ERROR: libFuzzer" in l or "panicked" in l or "SUMMARY:" in l]
final_cov = num(last, "cov")
# The plateau starts where cov first reached its final value (ft may still creep up).
first_final = next((l for l in stats if num(l, "cov") == final_cov), None)
n_last_new = int(re.match(r"#(\d+)", first_final).group(1)) if first_final else 0
plateau_s = round(n_last_new / rate) if rate else None
print(f"{target}\t{seconds}s\texecs={execs}\texec/s={rate}\tcov={num(last,'cov')}\tft={num(last,'ft')}"
      f"\tcorp={num(last,'corp')}\tcov_plateau_from=#{n_last_new} (~{plateau_s}s)\tcrashes={len(crashes)}")
for c in crashes[:5]: print("   ", c)
