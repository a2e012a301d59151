"""The velocity-field modes on a warp that reaches the image border, against Greedy itself.

Greedy composes fields (scaling and squaring, the compositive update) with samples beyond
the grid counted as zero (GREEDY_NOTES §1.3); valvetrack extends fields constantly beyond
the border. On a textured pair whose known smooth warp is 2.5 mm at the grid's faces,
Greedy's `-svlb` ends 0.75 voxel from the truth inside the structure and its MI `-svlb`
diverges, while ours recovers the warp (measured 0.29 and 0.41 voxel). The border rule is
the cause: our engine with Greedy's zero rule in its place ended at 0.72 voxel and diverged
with MI in the same way (measured). Plain greedy mode is not affected (0.19 voxel for both),
which the last test checks as the control.
"""
import nibabel as nib
import numpy as np
import pytest
from picsl_greedy import Greedy3D

from conftest import run

# The phantom of vt-registration's deformable tests (testdata::blobs, deform_tests::true_warp),
# rebuilt here so that Greedy can run on it too.
N, EXTENT, AMPLITUDE = 48, 24.0, 2.5
BLOBS = [([0.30, 0.20, -0.10], [0.12, 0.10, 0.15], 1.0), ([-0.35, 0.10, 0.20], [0.10, 0.16, 0.10], 0.8),
         ([0.05, -0.40, 0.05], [0.15, 0.08, 0.12], 0.9), ([-0.10, -0.05, -0.35], [0.09, 0.12, 0.09], -0.6),
         ([0.20, -0.20, 0.35], [0.08, 0.08, 0.10], 0.7), ([-0.25, 0.35, -0.25], [0.10, 0.09, 0.08], 0.6),
         ([0.00, 0.05, 0.00], [0.20, 0.18, 0.16], 0.5), ([0.40, 0.40, 0.10], [0.07, 0.07, 0.07], -0.5)]


def image(x, y, z):
    """Blobs in a soft ellipsoid plus texture everywhere (NCC needs structure at its scale)."""
    q = [x / EXTENT, y / EXTENT, z / EXTENT]
    v = sum(a * np.exp(-0.5 * sum(((q[i] - c[i]) / s[i]) ** 2 for i in range(3))) for c, s, a in BLOBS)
    r2 = (q[0] / 0.85) ** 2 + (q[1] / 0.9) ** 2 + (q[2] / 0.75) ** 2
    tau = 2 * np.pi
    texture = np.sin(tau * q[0] / 0.45 + 0.5) * np.sin(tau * q[1] / 0.38) * np.cos(tau * q[2] / 0.52 + 1.0)
    return v + 0.4 / (1 + np.exp(12 * (r2 - 1))) + 0.25 * texture


def true_warp(x, y, z):
    """Fixed → moving displacement (RAS mm), |Dw| ≤ 0.6: nonzero on the grid's faces."""
    tau, q = 2 * np.pi, [x / 30, y / 30, z / 30]
    return np.stack([AMPLITUDE * np.sin(tau * (q[1] + 0.3 * q[2]) + 0.4),
                     AMPLITUDE * np.sin(tau * (q[2] - 0.2 * q[0]) + 1.1),
                     AMPLITUDE * np.sin(tau * (q[0] + 0.25 * q[1]) - 0.7)], axis=-1)


def world():
    c = np.arange(N) - 0.5 * (N - 1)
    return np.meshgrid(c, c, c, indexing="ij")


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """Fixed = the image, moving = the image pushed through ψ(x) = x + w(x): M(ψ(x)) = F(x);
    and a second moving image under a non-monotonic intensity map (for MI)."""
    out = tmp_path_factory.mktemp("border")
    x, y, z = world()
    fixed = image(x, y, z)
    px, py, pz = x.copy(), y.copy(), z.copy()
    for _ in range(60):  # ψ⁻¹(y): the fixed point of x = y − w(x), a contraction here
        w = true_warp(px, py, pz)
        px, py, pz = x - w[..., 0], y - w[..., 1], z - w[..., 2]
    moving = image(px, py, pz)
    affine = np.eye(4)
    affine[:3, 3] = -0.5 * (N - 1)
    for name, data in [("fixed", fixed), ("moving", moving), ("moving_mi", 100 * np.cos(2.2 * moving))]:
        nib.save(nib.Nifti1Image(data.astype(np.float32), affine), str(out / f"{name}.nii.gz"))
    return out


def error_inside_voxels(warp_path):
    """Mean |u − w| (voxels of 1 mm) over the structure, away from the border."""
    u = np.asarray(nib.load(str(warp_path)).dataobj, dtype=np.float64).reshape(N, N, N, 3)
    u[..., :2] *= -1  # the file holds LPS displacements (GREEDY_NOTES §1.9)
    x, y, z = world()
    inside = (x / EXTENT / 0.85) ** 2 + (y / EXTENT / 0.9) ** 2 + (z / EXTENT / 0.75) ** 2 < 0.8
    return float(np.linalg.norm(u - true_warp(x, y, z), axis=-1)[inside].mean())


def both(pair, tmp_path, moving, *options):
    """Our and Greedy's deformable registration with the same command line; their errors."""
    errors = []
    for tool in ("valvetrack", "greedy"):
        out = tmp_path / f"{tool}.nii.gz"
        words = ["-d", "3", "-threads", "2", "-n", "100x50x10", *options,
                 "-i", pair / "fixed.nii.gz", pair / moving, "-o", out, "-wp", "0"]
        if tool == "valvetrack":
            run("greedy", *words)
        else:
            Greedy3D().execute(" ".join(map(str, [*words, "-seed", "1"])))
        errors.append(error_inside_voxels(out))
    return errors


def test_svf_with_lie_bracket_follows_a_warp_to_the_border_where_greedys_does_not(pair, tmp_path):
    ours, greedys = both(pair, tmp_path, "moving.nii.gz", "-m", "NCC", "2x2x2", "-svlb")
    assert ours < 0.35, f"ours {ours:.3f} voxel"
    assert greedys > 0.5, f"Greedy {greedys:.3f} voxel (the border effect is gone?)"


def test_mi_svf_converges_where_greedys_diverges(pair, tmp_path):
    ours, greedys = both(pair, tmp_path, "moving_mi.nii.gz", "-m", "MI", "-e", "2", "-svlb")
    assert ours < 0.6, f"ours {ours:.3f} voxel"
    assert greedys > 3.0, f"Greedy {greedys:.3f} voxel"


def test_greedy_mode_is_alike_in_both(pair, tmp_path):
    ours, greedys = both(pair, tmp_path, "moving.nii.gz", "-m", "NCC", "2x2x2")
    assert ours < 0.3 and greedys < 0.3, f"ours {ours:.3f}, Greedy {greedys:.3f} voxel"
    assert abs(ours - greedys) < 0.05
