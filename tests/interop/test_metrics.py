"""Segmentation metrics against DeepMind's surface-distance (primary) and SimpleITK.

valvetrack's definitions (PHANTOM.md §4): msd = mean of the two directed,
surfel-area-weighted mean distances; hd95 = surface-distance's robust Hausdorff
at 95 %; Dice over the selected labels. Tolerance: 0.05 mm or 2 %.
"""
import nibabel as nib
import numpy as np
import pytest
import SimpleITK as sitk
import surface_distance as sd

from conftest import run, run_json


def save_labels(path, labels, spacing):
    aff = np.diag([*spacing, 1.0])
    aff[:3, 3] = [-10.0, 4.0, 2.5]
    img = nib.Nifti1Image(labels.astype(np.uint16), aff)
    img.set_qform(aff, code=1)
    img.set_sform(aff, code=1)
    nib.save(img, str(path))


def reference(a, b, spacing):
    d = sd.compute_surface_distances(a.astype(bool), b.astype(bool), spacing)
    ab, ba = sd.compute_average_surface_distance(d)
    return {
        "msd_mm": 0.5 * (ab + ba),
        "hd95_mm": sd.compute_robust_hausdorff(d, 95),
        "hd_mm": sd.compute_robust_hausdorff(d, 100),
        "dice": sd.compute_dice_coefficient(a.astype(bool), b.astype(bool)),
    }


def ours(tmp_path, a, b, spacing, *extra):
    pa, pb = tmp_path / "a.nii.gz", tmp_path / "b.nii.gz"
    save_labels(pa, a, spacing)
    save_labels(pb, b, spacing)
    return run_json("metrics", pa, pb, *extra)


def assert_close(got, want, keys=("msd_mm", "hd95_mm", "hd_mm")):
    for k in keys:
        tol = max(0.05, 0.02 * abs(want[k]))
        assert abs(got[k] - want[k]) <= tol, f"{k}: valvetrack {got[k]} vs reference {want[k]}"
    assert abs(got["dice"] - want["dice"]) < 1e-6


def grid(shape, spacing):
    idx = np.indices(shape).astype(float)
    c = [(n - 1) / 2 for n in shape]
    return [(idx[i] - c[i]) * spacing[i] for i in range(3)]


def test_concentric_spheres(tmp_path, binary):
    spacing = (0.5, 0.5, 0.5)
    x, y, z = grid((60, 60, 60), spacing)
    r = np.sqrt(x * x + y * y + z * z)
    a, b = r <= 10.0, r <= 12.0
    got = ours(tmp_path, a, b, spacing)["all"]
    want = reference(a, b, spacing)
    assert_close(got, want)
    # The analytic answer is 2 mm; both implementations see it through the voxelisation.
    assert 1.5 < got["msd_mm"] < 2.3 and 1.5 < got["hd95_mm"] < 2.5


def test_parallel_slabs_anisotropic(tmp_path, binary):
    spacing = (0.4, 0.4, 0.5)
    x, y, z = grid((50, 50, 60), spacing)
    a = (np.abs(z) <= 0.6) & (np.abs(x) < 8) & (np.abs(y) < 8)
    b = (np.abs(z - 1.0) <= 0.6) & (np.abs(x) < 8) & (np.abs(y) < 8)
    got = ours(tmp_path, a, b, spacing)["all"]
    assert_close(got, reference(a, b, spacing))


def test_simpleitk_hausdorff_and_dice(tmp_path, binary):
    spacing = (0.4, 0.4, 0.5)
    x, y, z = grid((48, 44, 40), spacing)
    a = (x / 6) ** 2 + (y / 5) ** 2 + (z / 4) ** 2 <= 1
    b = ((x - 0.8) / 6) ** 2 + (y / 5.5) ** 2 + ((z + 0.5) / 4) ** 2 <= 1
    got = ours(tmp_path, a, b, spacing)["all"]
    ia = sitk.GetImageFromArray(a.astype(np.uint8).transpose(2, 1, 0))
    ib = sitk.GetImageFromArray(b.astype(np.uint8).transpose(2, 1, 0))
    for im in (ia, ib):
        im.SetSpacing(spacing)
    ov = sitk.LabelOverlapMeasuresImageFilter()
    ov.Execute(ia, ib)
    assert abs(got["dice"] - ov.GetDiceCoefficient()) < 1e-6
    hd = sitk.HausdorffDistanceImageFilter()
    hd.Execute(ia, ib)
    # ITK measures between voxel centres of the whole regions; surface-distance between
    # surfels: the maxima agree to within a voxel.
    assert abs(got["hd_mm"] - hd.GetHausdorffDistance()) <= 0.5


def test_phantom_leaflets_shifted(tmp_path, tav_case):
    img = nib.load(str(tav_case / "seg_open.nii.gz"))
    seg = np.asarray(img.dataobj).astype(np.uint16)
    spacing = tuple(float(s) for s in img.header.get_zooms()[:3])
    shifted = np.roll(seg, 1, axis=0)  # one voxel ≈ 0.6 mm for TEE
    pa, pb = tmp_path / "a.nii.gz", tmp_path / "b.nii.gz"
    nib.save(img, str(pa))
    nib.save(nib.Nifti1Image(shifted, img.affine, img.header), str(pb))
    got = run_json("metrics", pa, pb)
    assert_close(got["all"], reference(seg > 0, shifted > 0, spacing))
    for label in (1, 2, 3):
        want = reference(seg == label, shifted == label, spacing)
        assert_close(got["per_label"][str(label)], want)


def test_grid_mismatch_is_an_error(tmp_path, binary):
    a = np.zeros((10, 10, 10)); a[3:6, 3:6, 3:6] = 1
    save_labels(tmp_path / "a.nii.gz", a, (1, 1, 1))
    save_labels(tmp_path / "b.nii.gz", a, (1, 1, 1.2))
    p = run("metrics", tmp_path / "a.nii.gz", tmp_path / "b.nii.gz", check=False)
    assert p.returncode != 0 and "grid" in p.stderr.lower()


def test_empty_label_is_an_error(tmp_path, binary):
    a = np.zeros((10, 10, 10)); a[3:6, 3:6, 3:6] = 1
    save_labels(tmp_path / "a.nii.gz", a, (1, 1, 1))
    save_labels(tmp_path / "b.nii.gz", np.zeros_like(a), (1, 1, 1))
    p = run("metrics", tmp_path / "a.nii.gz", tmp_path / "b.nii.gz", check=False)
    assert p.returncode != 0 and "no voxel in volume b" in p.stderr and "b.nii.gz" in p.stderr
