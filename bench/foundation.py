#!/usr/bin/env python3
"""Foundation benchmarks: valvetrack beside the reference tools, in one run.

Each measurement runs as its own process (wall time and peak RSS from wait4), the
reference implementation on the same input right after valvetrack, and the ratio is
reported. Run with the interop venv:  .venv/bin/python bench/foundation.py [--repeat N]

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

SURFACE_DISTANCE = """
import sys, nibabel as nib, numpy as np, surface_distance as sd
a = np.asarray(nib.load(sys.argv[1]).dataobj); b = np.asarray(nib.load(sys.argv[2]).dataobj)
sp = nib.load(sys.argv[1]).header.get_zooms()[:3]
for sel in [None, 1, 2, 3]:
    ma, mb = (a > 0, b > 0) if sel is None else (a == sel, b == sel)
    d = sd.compute_surface_distances(ma, mb, sp)
    sd.compute_average_surface_distance(d); sd.compute_robust_hausdorff(d, 95)
    sd.compute_dice_coefficient(ma, mb)
"""
NIBABEL_IO = """
import sys, nibabel as nib, numpy as np
img = nib.load(sys.argv[1]); data = np.asarray(img.dataobj)
nib.save(nib.Nifti1Image(data, img.affine, img.header), sys.argv[2])
"""
SITK_IO = """
import sys, SimpleITK as sitk
sitk.WriteImage(sitk.ReadImage(sys.argv[1]), sys.argv[2], True)
"""


def measured(cmd):
    """Runs cmd; returns (wall seconds, peak RSS in MiB)."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"failed: {' '.join(map(str, cmd))}\n{proc.stderr.read().decode()}")
    return wall, usage.ru_maxrss / 1024.0


def best_of(cmd, repeat):
    runs = [measured(cmd) for _ in range(repeat)]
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
        ref = best_of([py, "-c", SURFACE_DISTANCE, a, b], args.repeat)
        rows.append(("metrics: all + 3 leaflets", *ours, *ref, "surface-distance 0.1"))
        img = case / "open.nii.gz"
        ours = best_of([BIN, "--quiet", "convert", img, tmp / "o.nii.gz"], args.repeat)
        for name, script in [("nibabel 5.3.2", NIBABEL_IO), ("SimpleITK 2.5.3", SITK_IO)]:
            ref = best_of([py, "-c", script, img, tmp / "r.nii.gz"], args.repeat)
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
