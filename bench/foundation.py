#!/usr/bin/env python3
"""Foundation benchmarks: valvetrack beside the reference tools, in one run.

Each measurement runs as its own process (peak RSS from wait4), the reference
implementation on the same input right after valvetrack, and the ratio is reported.
valvetrack's time is the whole process; the reference's is its work after the Python
imports (interpreter start-up is not counted against it). Best of --repeat runs. Run with the interop venv:  .venv/bin/python bench/foundation.py [--repeat N]

  metrics      valvetrack metrics  vs  surface-distance (DeepMind), all leaflets + each
  nifti-io     valvetrack convert  vs  nibabel / SimpleITK: read .nii.gz, write .nii.gz
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = os.environ.get("VALVETRACK_BIN") or str(ROOT / "target" / "release" / "valvetrack")

# Each reference script prints the seconds of its own work (after imports) last.
SURFACE_DISTANCE = """
import sys, time, nibabel as nib, numpy as np, surface_distance as sd
t0 = time.perf_counter()
a = np.asarray(nib.load(sys.argv[1]).dataobj); b = np.asarray(nib.load(sys.argv[2]).dataobj)
sp = nib.load(sys.argv[1]).header.get_zooms()[:3]
for sel in [None, 1, 2, 3]:
    ma, mb = (a > 0, b > 0) if sel is None else (a == sel, b == sel)
    d = sd.compute_surface_distances(ma, mb, sp)
    sd.compute_average_surface_distance(d); sd.compute_robust_hausdorff(d, 95)
    sd.compute_dice_coefficient(ma, mb)
print(time.perf_counter() - t0)
"""
NIBABEL_IO = """
import sys, time, nibabel as nib, numpy as np
t0 = time.perf_counter()
img = nib.load(sys.argv[1]); data = np.asarray(img.dataobj)
nib.save(nib.Nifti1Image(data, img.affine, img.header), sys.argv[2])
print(time.perf_counter() - t0)
"""
SITK_IO = """
import sys, time, SimpleITK as sitk
t0 = time.perf_counter()
sitk.WriteImage(sitk.ReadImage(sys.argv[1]), sys.argv[2], True)
print(time.perf_counter() - t0)
"""


def measured(cmd, reports_work_time=False):
    """Runs cmd; returns (seconds, peak RSS in MiB). The seconds are the process's wall
    time, or for a reference script the time of its work after the Python imports
    (the last line it prints), so interpreter start-up is not counted against it."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"failed: {' '.join(map(str, cmd))}\n{proc.stderr.read().decode()}")
    seconds = float(out.decode().split()[-1]) if reports_work_time else wall
    return seconds, usage.ru_maxrss / 1024.0


def best_of(cmd, repeat, reports_work_time=False):
    runs = [measured(cmd, reports_work_time) for _ in range(repeat)]
    return min(r[0] for r in runs), max(r[1] for r in runs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", type=Path, help="also write the results here")
    args = ap.parse_args()
    py = sys.executable
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        case = tmp / "case"
        t, m = measured([BIN, "--quiet", "phantom", "--valve", "tav", "--modality", "ct", "--size", "full",
                         "--seed", "1", "--out", case])
        rows.append(("phantom (CT, 200x200x160, full case)", t, m, None, None, "-"))
        a, b = case / "seg_open.nii.gz", case / "seg_closed.nii.gz"
        ours = best_of([BIN, "--quiet", "metrics", a, b, "--labels", "L=1,R=2,N=3", "--json"], args.repeat)
        ref = best_of([py, "-c", SURFACE_DISTANCE, a, b], args.repeat, True)
        rows.append(("metrics: all + 3 leaflets", *ours, *ref, "surface-distance 0.1"))
        img = case / "open.nii.gz"
        ours = best_of([BIN, "--quiet", "convert", img, tmp / "o.nii.gz"], args.repeat)
        for name, script in [("nibabel 5.3.2", NIBABEL_IO), ("SimpleITK 2.5.3", SITK_IO)]:
            ref = best_of([py, "-c", script, img, tmp / "r.nii.gz"], args.repeat, True)
            rows.append(("nifti-io: read + write .nii.gz (int16 CT)", *ours, *ref, name))
    print(f"{'what':<44} {'valvetrack':>16} {'reference':>16} {'time ratio':>10}  reference tool")
    out = []
    for what, t, m, rt, rm, tool in rows:
        ref = f"{rt:7.2f} s {rm:5.0f} MiB" if rt is not None else "-"
        ratio = f"{rt / t:9.1f}x" if rt is not None else "-"
        print(f"{what:<44} {t:7.2f} s {m:5.0f} MiB {ref:>16} {ratio:>10}  {tool}")
        out.append({"what": what, "seconds": t, "peak_mib": m, "reference_seconds": rt, "reference_peak_mib": rm,
                    "speedup": None if rt is None else rt / t, "reference": tool})
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
