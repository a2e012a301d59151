#!/usr/bin/env python3
"""Registration side by side with Greedy, on full-size phantom pairs, in one run.

Both tools run the same Greedy command lines (the paper's settings, DESIGN §1):
valvetrack as `valvetrack greedy …`, Greedy through picsl_greedy (the same C++ code as
the `greedy` binary), each in its own process with the same thread count. For each
pair the open frame (moving) is registered to the closed frame (fixed): affine, then
deformable, then the open segmentation is propagated (label interpolation, 0.2 voxel).

Reported per tool: wall time and peak RSS of the two registrations, and accuracy:
MSD and Dice of the propagated segmentation against the closed truth
(`valvetrack metrics`), and the leaflet warp error: the true closed mid-surface pushed
through the fixed → moving map against the true open mid-surface (same vertices).

Greedy adds seeded random noise to NCC images (`-seed`, GREEDY_NOTES §1.4), so its NCC
results differ from seed to seed: it runs once per seed of `--greedy-seeds` and the table
gives the mean and the range over the seeds (SSD adds no noise: one run). valvetrack adds
none; it runs once.

    .venv/bin/python bench/registration.py [--cases tee,ct,binary] [--threads 2] [--small]
                                           [--greedy-seeds 1,2,3]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import nibabel as nib
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

ROOT = Path(__file__).resolve().parents[1]
BIN = os.environ.get("VALVETRACK_BIN") or str(ROOT / "target" / "release" / "valvetrack")
GREEDY = "import sys; from picsl_greedy import Greedy3D; Greedy3D().execute(' '.join(sys.argv[1:]))"


def measured(cmd):
    start = time.perf_counter()
    proc = subprocess.Popen([str(c) for c in cmd], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"failed: {' '.join(map(str, cmd))}\n{proc.stderr.read().decode()}")
    return wall, usage.ru_maxrss / 1024.0


def tool_command(tool, words):
    words = [str(w) for w in words]
    if tool == "valvetrack":
        return [BIN, "--quiet", "greedy", *words]
    return [sys.executable, "-c", GREEDY, *words]


def points(path):
    r = vtk.vtkPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    return vtk_to_numpy(r.GetOutput().GetPoints().GetData()).astype(np.float64)


def binarise(src, dst):
    img = nib.load(str(src))
    data = (np.asarray(img.dataobj) > 0).astype(np.float32)
    nib.save(nib.Nifti1Image(data, img.affine), str(dst))


def run_tool(tool, case, fixed, moving, metric, threads, work, seed=None):
    out = work / (tool if seed is None else f"{tool}-seed{seed}")
    out.mkdir()
    common = ["-d", 3, "-threads", threads, "-n", "100x50x10", "-m", *metric]
    if seed is not None:
        common += ["-seed", seed]
    t1, m1 = measured(tool_command(tool, [*common, "-a", "-dof", 12, "-ia-image-centers", "-i", fixed, moving,
                                          "-o", out / "affine.mat"]))
    t2, m2 = measured(tool_command(tool, [*common, "-svlb", "-i", fixed, moving, "-it", out / "affine.mat",
                                          "-o", out / "warp.nii.gz"]))
    chain = ["-r", out / "warp.nii.gz", out / "affine.mat"]
    # Propagation and point mapping use valvetrack for both, so only the registrations differ.
    subprocess.run(tool_command("valvetrack", ["-d", 3, "-rf", fixed, "-ri", "LABEL", "0.2vox",
                                               "-rm", case / "seg_open.nii.gz", out / "seg.nii.gz",
                                               "-rs", case / "truth" / "closed_midsurface.vtk", out / "pts.vtk",
                                               *chain]), check=True)
    metrics = json.loads(subprocess.run([BIN, "--quiet", "metrics", case / "seg_closed.nii.gz", out / "seg.nii.gz",
                                         "--json"], check=True, capture_output=True, text=True).stdout)["all"]
    err = np.linalg.norm(points(out / "pts.vtk") - points(case / "truth" / "open_midsurface.vtk"), axis=1)
    return {"seconds": t1 + t2, "affine_seconds": t1, "deformable_seconds": t2, "peak_mib": max(m1, m2),
            "msd_mm": metrics["msd_mm"], "dice": metrics["dice"], "leaflet_warp_error_mm": float(err.mean())}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="tee,ct,binary")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--small", action="store_true", help="small phantoms (a quick check of the script)")
    ap.add_argument("--greedy-seeds", default="1,2,3", help="Greedy's -seed values for NCC pairs")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    seeds = [int(s) for s in args.greedy_seeds.split(",")]
    size = "small" if args.small else "full"
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name in args.cases.split(","):
            modality = "ct" if name == "ct" else "tee"
            case = tmp / name
            subprocess.run([BIN, "--quiet", "phantom", "--valve", "tav", "--modality", modality, "--size", size,
                            "--seed", "1", "--out", case], check=True, stdout=subprocess.DEVNULL)
            fixed, moving, metric = case / "closed.nii.gz", case / "open.nii.gz", ["NCC", "2x2x2"]
            if name == "binary":
                # FE-like binary frames: the leaflet masks, registered with SSD (DESIGN §1 step 6).
                fixed, moving, metric = tmp / "b1.nii.gz", tmp / "b0.nii.gz", ["SSD"]
                binarise(case / "seg_closed.nii.gz", fixed)
                binarise(case / "seg_open.nii.gz", moving)
            work = tmp / f"{name}-work"
            work.mkdir()
            runs = [run_tool("greedy", case, fixed, moving, metric, args.threads, work, seed)
                    for seed in (seeds if metric[0] == "NCC" else seeds[:1])]
            row = {"case": name, "valvetrack": run_tool("valvetrack", case, fixed, moving, metric, args.threads, work),
                   "greedy_runs": runs, "greedy": {k: float(np.mean([r[k] for r in runs])) for k in runs[0]}}
            results.append(row)
    keys = ("seconds", "peak_mib", "msd_mm", "dice", "leaflet_warp_error_mm")
    print(f"{'case':<8} {'tool':<16} {'time s':>7} {'peak MiB':>9} {'MSD mm':>7} {'Dice':>6} {'leaflet err mm':>15}")
    for r in results:
        rows = [("valvetrack", r["valvetrack"]), (f"greedy mean of {len(r['greedy_runs'])}", r["greedy"])]
        if len(r["greedy_runs"]) > 1:
            rows += [("greedy min", {k: min(x[k] for x in r["greedy_runs"]) for k in keys}),
                     ("greedy max", {k: max(x[k] for x in r["greedy_runs"]) for k in keys})]
        for tool, x in rows:
            print(f"{r['case']:<8} {tool:<16} {x['seconds']:7.1f} {x['peak_mib']:9.0f} {x['msd_mm']:7.3f} "
                  f"{x['dice']:6.3f} {x['leaflet_warp_error_mm']:15.3f}")
        v, g = r["valvetrack"], r["greedy"]
        print(f"{r['case']:<8} {'ratio':<16} {v['seconds'] / g['seconds']:7.2f} {v['peak_mib'] / g['peak_mib']:9.2f}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
