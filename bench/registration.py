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
results differ from seed to seed: it runs once per seed of `--greedy-seeds` (SSD adds no
noise: one run). valvetrack adds none; it runs once.

One phantom pair is not enough to compare accuracy: both tools' MSD moves by up to 0.2 mm
from one phantom instance to the next (measured: CT pairs of phantom seeds 1–3), more than
the tools differ on any one pair. So each pair is generated for every seed of
`--phantom-seeds`, and the table gives per phantom the Greedy mean over its noise seeds,
then the mean over the phantoms, whose ratio is the comparison.

    .venv/bin/python bench/registration.py [--cases tee,ct,binary] [--threads 2] [--small]
                                           [--phantom-seeds 1,2,3] [--greedy-seeds 1]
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


def run_pair(name, phantom_seed, size, tmp, greedy_seeds, threads):
    """Both tools on one pair of one phantom: valvetrack's result and Greedy's runs."""
    modality = "ct" if name == "ct" else "tee"
    case = tmp / f"{name}-phantom{phantom_seed}"
    subprocess.run([BIN, "--quiet", "phantom", "--valve", "tav", "--modality", modality, "--size", size,
                    "--seed", str(phantom_seed), "--out", case], check=True, stdout=subprocess.DEVNULL)
    fixed, moving, metric = case / "closed.nii.gz", case / "open.nii.gz", ["NCC", "2x2x2"]
    if name == "binary":
        # FE-like binary frames: the leaflet masks, registered with SSD (DESIGN §1 step 6).
        fixed, moving, metric = case / "b1.nii.gz", case / "b0.nii.gz", ["SSD"]
        binarise(case / "seg_closed.nii.gz", fixed)
        binarise(case / "seg_open.nii.gz", moving)
    work = case / "work"
    work.mkdir()
    runs = [run_tool("greedy", case, fixed, moving, metric, threads, work, seed)
            for seed in (greedy_seeds if metric[0] == "NCC" else greedy_seeds[:1])]
    return {"case": name, "phantom_seed": phantom_seed,
            "valvetrack": run_tool("valvetrack", case, fixed, moving, metric, threads, work),
            "greedy_runs": runs, "greedy": mean_of(runs)}


def mean_of(rows):
    return {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}


KEYS = ("seconds", "peak_mib", "msd_mm", "dice", "leaflet_warp_error_mm")


def print_row(case, tool, x):
    print(f"{case:<12} {tool:<16} {x['seconds']:7.1f} {x['peak_mib']:9.0f} {x['msd_mm']:7.3f} "
          f"{x['dice']:6.3f} {x['leaflet_warp_error_mm']:15.3f}")


def print_table(results):
    print(f"{'pair':<12} {'tool':<16} {'time s':>7} {'peak MiB':>9} {'MSD mm':>7} {'Dice':>6} {'leaflet err mm':>15}")
    for name in dict.fromkeys(r["case"] for r in results):
        rows = [r for r in results if r["case"] == name]
        for r in rows:
            label = f"{name} p{r['phantom_seed']}"
            print_row(label, "valvetrack", r["valvetrack"])
            print_row(label, f"greedy mean of {len(r['greedy_runs'])}", r["greedy"])
            if len(r["greedy_runs"]) > 1:
                print_row(label, "greedy min", {k: min(x[k] for x in r["greedy_runs"]) for k in KEYS})
                print_row(label, "greedy max", {k: max(x[k] for x in r["greedy_runs"]) for k in KEYS})
        v, g = mean_of([r["valvetrack"] for r in rows]), mean_of([r["greedy"] for r in rows])
        label = f"{name} mean{len(rows)}"
        print_row(label, "valvetrack", v)
        print_row(label, "greedy", g)
        print(f"{label:<12} {'ratio':<16} {v['seconds'] / g['seconds']:7.2f} {v['peak_mib'] / g['peak_mib']:9.2f} "
              f"{v['msd_mm'] / g['msd_mm']:7.3f} {v['dice'] / g['dice']:6.3f} "
              f"{v['leaflet_warp_error_mm'] / g['leaflet_warp_error_mm']:15.3f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="tee,ct,binary")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--small", action="store_true", help="small phantoms (a quick check of the script)")
    ap.add_argument("--phantom-seeds", default="1,2,3", help="phantom instances per pair")
    ap.add_argument("--greedy-seeds", default="1", help="Greedy's -seed values for NCC pairs, per phantom")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    greedy_seeds = [int(s) for s in args.greedy_seeds.split(",")]
    size = "small" if args.small else "full"
    with tempfile.TemporaryDirectory() as tmp:
        results = [run_pair(name, int(p), size, Path(tmp), greedy_seeds, args.threads)
                   for name in args.cases.split(",") for p in args.phantom_seeds.split(",")]
    print_table(results)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
