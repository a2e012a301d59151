"""NIfTI geometry and values against nibabel (RAS) and SimpleITK (LPS).

Files nibabel writes are read by valvetrack (through `valvetrack convert`, which
re-writes them as float64) and compared value by value; files valvetrack writes
are opened in nibabel and SimpleITK and their affines compared with the geometry
valvetrack reports (`valvetrack info --json`).
"""
import math

import nibabel as nib
import numpy as np
import pytest
import SimpleITK as sitk

from conftest import run, run_json

DTYPES = [np.uint8, np.int16, np.uint16, np.int32, np.float32, np.float64]


def oblique_affine():
    """A rotated, anisotropic voxel → RAS affine, like a real oblique acquisition."""
    a, b = math.radians(12.0), math.radians(-7.0)
    rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, math.cos(b), -math.sin(b)], [0, math.sin(b), math.cos(b)]])
    aff = np.eye(4)
    aff[:3, :3] = rz @ rx @ np.diag([0.6, 0.7, 0.9])
    aff[:3, 3] = [-20.5, 13.25, -7.0]
    return aff


def sample_data(dtype, shape=(7, 6, 5)):
    rng = np.random.default_rng(3)
    if np.issubdtype(dtype, np.integer):
        info = np.iinfo(dtype)
        return rng.integers(max(info.min, -3000), min(info.max, 3000), size=shape).astype(dtype)
    return (rng.standard_normal(shape) * 100).astype(dtype)


def write_nib(path, data, affine, sform=True, qform=True, slope=None, inter=None):
    img = nib.Nifti1Image(data, None)
    if sform:
        img.set_sform(affine, code=1)
    else:
        img.set_sform(affine, code=0)
    if qform:
        img.set_qform(affine, code=1)
    else:
        img.set_qform(affine, code=0)
    if slope is not None:
        img.header.set_slope_inter(slope, inter)
    nib.save(img, str(path))
    return img


def read_back(tmp_path, src, *extra):
    out = tmp_path / "back.nii"
    run("convert", src, out, "--dtype", "f64", *extra)
    return nib.load(str(out))


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: np.dtype(d).name)
@pytest.mark.parametrize("ext", [".nii", ".nii.gz"])
def test_nibabel_written_dtypes_read_identically(tmp_path, dtype, ext, binary):
    data = sample_data(dtype)
    src = tmp_path / f"in{ext}"
    write_nib(src, data, oblique_affine())
    back = read_back(tmp_path, src)
    np.testing.assert_array_equal(np.asarray(back.dataobj), data.astype(np.float64))
    np.testing.assert_allclose(back.affine, nib.load(str(src)).affine, atol=1e-5)
    info = run_json("info", src)
    assert info["dims"] == list(data.shape)
    np.testing.assert_allclose(np.array(info["affine"]), nib.load(str(src)).affine, atol=1e-5)


def test_sform_only_is_used(tmp_path, binary):
    src = tmp_path / "sform.nii.gz"
    write_nib(src, sample_data(np.int16), oblique_affine(), qform=False)
    hdr = nib.load(str(src)).header
    assert int(hdr["qform_code"]) == 0 and int(hdr["sform_code"]) == 1
    info = run_json("info", src)
    np.testing.assert_allclose(np.array(info["affine"]), hdr.get_sform(), atol=1e-5)


def test_qform_only_with_flipped_handedness(tmp_path, binary):
    """qform only, with a left-handed voxel axis order (qfac = -1)."""
    aff = oblique_affine() @ np.diag([1.0, 1.0, -1.0, 1.0])
    src = tmp_path / "qform.nii"
    write_nib(src, sample_data(np.float32), aff, sform=False)
    hdr = nib.load(str(src)).header
    assert int(hdr["sform_code"]) == 0 and hdr["pixdim"][0] == -1
    info = run_json("info", src)
    np.testing.assert_allclose(np.array(info["affine"]), hdr.get_qform(), atol=1e-5)
    back = read_back(tmp_path, src)
    np.testing.assert_allclose(back.affine, hdr.get_qform(), atol=1e-5)


def test_no_transform_codes_means_pixdim_only(tmp_path, binary):
    """NIfTI method 1: x = pixdim · ijk, origin 0 (nibabel's fallback centres the grid; we do not)."""
    src = tmp_path / "plain.nii"
    img = nib.Nifti1Image(sample_data(np.uint8), None)
    img.header.set_zooms((0.5, 0.6, 0.7))
    img.set_sform(None, code=0)
    img.set_qform(None, code=0)
    nib.save(img, str(src))
    info = run_json("info", src)
    np.testing.assert_allclose(np.array(info["affine"]), np.diag([0.5, 0.6, 0.7, 1.0]), atol=1e-6)


def test_scaling_applies_to_gray_not_to_labels(tmp_path, binary):
    data = np.arange(60, dtype=np.int16).reshape(5, 4, 3)
    src = tmp_path / "scaled.nii.gz"
    write_nib(src, data, oblique_affine(), slope=2.0, inter=-10.0)
    gray = read_back(tmp_path, src)
    np.testing.assert_array_equal(np.asarray(gray.dataobj), data * 2.0 - 10.0)
    out = tmp_path / "labels.nii.gz"
    run("convert", src, out, "--labels", "--dtype", "u16")
    lab = nib.load(str(out))
    np.testing.assert_array_equal(np.asarray(lab.dataobj), data)
    assert lab.get_data_dtype() == np.uint16


def test_4d_frames(tmp_path, binary):
    data = sample_data(np.int16, (6, 5, 4, 3))
    src = tmp_path / "cine.nii.gz"
    write_nib(src, data, oblique_affine())
    info = run_json("info", src)
    assert info["frames"] == 3
    for f in range(3):
        back = read_back(tmp_path, src, "--frame", f)
        np.testing.assert_array_equal(np.asarray(back.dataobj), data[..., f].astype(np.float64))
    bad = run("convert", src, tmp_path / "x.nii", "--frame", 3, check=False)
    assert bad.returncode != 0 and "frame" in bad.stderr and "cine.nii.gz" in bad.stderr


def test_our_files_in_nibabel_and_simpleitk(tmp_path, binary):
    """What valvetrack writes: sform = qform (code 1); RAS in nibabel, LPS in SimpleITK."""
    src = tmp_path / "in.nii.gz"
    aff = oblique_affine()
    data = sample_data(np.float32)
    write_nib(src, data, aff)
    ours = tmp_path / "ours.nii.gz"
    run("convert", src, ours, "--dtype", "f32")
    img = nib.load(str(ours))
    hdr = img.header
    assert int(hdr["sform_code"]) == 1 and int(hdr["qform_code"]) == 1
    np.testing.assert_allclose(hdr.get_sform(), hdr.get_qform(), atol=1e-5)
    np.testing.assert_allclose(img.affine, aff, atol=1e-5)
    np.testing.assert_array_equal(np.asarray(img.dataobj), data)
    assert hdr["descrip"].tobytes().strip(b"\0") == b""

    s = sitk.ReadImage(str(ours))
    lps = np.diag([-1.0, -1.0, 1.0])
    direction = np.array(s.GetDirection()).reshape(3, 3)
    np.testing.assert_allclose(np.array(s.GetOrigin()), lps @ aff[:3, 3], atol=1e-4)
    np.testing.assert_allclose(np.array(s.GetSpacing()), [0.6, 0.7, 0.9], atol=1e-5)
    np.testing.assert_allclose(direction @ np.diag(s.GetSpacing()), lps @ aff[:3, :3], atol=1e-4)
    # SimpleITK arrays are z, y, x.
    np.testing.assert_array_equal(sitk.GetArrayFromImage(s).transpose(2, 1, 0), data)


def test_phantom_images_geometry(tav_case):
    """The phantom's images: affine as reported, dtypes as the modality stores them."""
    for name, dtype in [("open.nii.gz", np.uint8), ("closed.nii.gz", np.uint8),
                        ("seg_open.nii.gz", None), ("seg_closed.nii.gz", None)]:
        path = tav_case / name
        img = nib.load(str(path))
        info = run_json("info", path)
        np.testing.assert_allclose(img.affine, np.array(info["affine"]), atol=1e-5)
        if dtype is not None:
            assert img.get_data_dtype() == dtype
        s = sitk.ReadImage(str(path))
        np.testing.assert_allclose(np.array(s.GetOrigin()), np.diag([-1, -1, 1]) @ img.affine[:3, 3], atol=1e-4)
