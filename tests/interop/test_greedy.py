"""valvetrack's registration files against Greedy itself (picsl_greedy runs the same
C++ code as the `greedy` binary): Greedy uses our matrices and warps, we use Greedy's,
and `valvetrack greedy` accepts Greedy's command lines unchanged.
"""
import nibabel as nib
import numpy as np
import pytest
import vtk
from picsl_greedy import Greedy3D
from vtk.util.numpy_support import vtk_to_numpy

from conftest import run


def greedy(cmd):
    Greedy3D().execute(cmd)


def load(path):
    return np.asarray(nib.load(str(path)).dataobj).astype(np.float64)


def mesh_points(path):
    r = vtk.vtkPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    return vtk_to_numpy(r.GetOutput().GetPoints().GetData()).astype(np.float64)


@pytest.fixture(scope="module")
def pair(tav_case, tmp_path_factory):
    """Our affine + deformable registration of the phantom's open frame to its closed frame
    (warps written exact, `-wp 0`: Greedy's default rounding to 0.1 voxel would add up to
    0.05 voxel per component to the inverse-consistency check)."""
    out = tmp_path_factory.mktemp("ours")
    fixed, moving = tav_case / "closed.nii.gz", tav_case / "open.nii.gz"
    run("greedy", "-d", "3", "-a", "-dof", "12", "-ia-image-centers", "-n", "30x20", "-m", "NCC", "2x2x2",
        "-i", fixed, moving, "-o", out / "affine.mat")
    run("greedy", "-d", "3", "-n", "30x20", "-m", "NCC", "2x2x2", "-svlb", "-i", fixed, moving,
        "-it", out / "affine.mat", "-o", out / "warp.nii.gz", "-oinv", out / "warp_inv.nii.gz", "-wp", "0")
    return fixed, moving, out


def test_greedy_reslices_with_our_matrix_and_warp_as_we_do(pair, tav_case, tmp_path):
    fixed, moving, out = pair
    chain = f"-r {out / 'warp.nii.gz'} {out / 'affine.mat'}"
    greedy(f"-d 3 -rf {fixed} -rm {moving} {tmp_path / 'g.nii.gz'} {chain}")
    run("greedy", "-d", "3", "-rf", fixed, "-rm", moving, tmp_path / "v.nii.gz", "-r", out / "warp.nii.gz",
        out / "affine.mat")
    g, v = load(tmp_path / "g.nii.gz"), load(tmp_path / "v.nii.gz")
    # uint8 images: both round to integers; interpolation tolerance is one grey level.
    assert np.abs(g - v).max() <= 1.0, np.abs(g - v).max()
    seg = tav_case / "seg_open.nii.gz"
    greedy(f"-d 3 -rf {fixed} -ri NN -rm {seg} {tmp_path / 'gs.nii.gz'} {chain}")
    run("greedy", "-d", "3", "-rf", fixed, "-ri", "NN", "-rm", seg, tmp_path / "vs.nii.gz",
        "-r", out / "warp.nii.gz", out / "affine.mat")
    gs, vs = load(tmp_path / "gs.nii.gz"), load(tmp_path / "vs.nii.gz")
    assert (gs != vs).mean() < 1e-3, (gs != vs).sum()
    assert set(np.unique(vs)) == {0, 1, 2, 3}
    # Label interpolation (the paper's -ri LABEL 0.2vox): the two tools' Gaussians differ
    # (Greedy's is recursive), so a few boundary voxels may vote differently.
    greedy(f"-d 3 -rf {fixed} -ri LABEL 0.2vox -rm {seg} {tmp_path / 'gl.nii.gz'} {chain}")
    run("greedy", "-d", "3", "-rf", fixed, "-ri", "LABEL", "0.2vox", "-rm", seg, tmp_path / "vl.nii.gz",
        "-r", out / "warp.nii.gz", out / "affine.mat")
    gl, vl = load(tmp_path / "gl.nii.gz"), load(tmp_path / "vl.nii.gz")
    leaflet_voxels = ((gl > 0) | (vl > 0)).sum()
    assert (gl != vl).sum() <= 0.05 * leaflet_voxels, ((gl != vl).sum(), leaflet_voxels)
    assert set(np.unique(vl)) == {0, 1, 2, 3}


def test_we_reslice_with_greedys_files_as_greedy_does(tav_case, tmp_path):
    fixed, moving = tav_case / "closed.nii.gz", tav_case / "open.nii.gz"
    greedy(f"-d 3 -a -dof 12 -ia-image-centers -n 20x10 -m NCC 2x2x2 -i {fixed} {moving} -o {tmp_path / 'ga.mat'}")
    greedy(f"-d 3 -n 20x10 -m NCC 2x2x2 -i {fixed} {moving} -it {tmp_path / 'ga.mat'} -o {tmp_path / 'gw.nii.gz'}")
    chain = f"{tmp_path / 'gw.nii.gz'} {tmp_path / 'ga.mat'}"
    greedy(f"-d 3 -rf {fixed} -rm {moving} {tmp_path / 'g.nii.gz'} -rc {tmp_path / 'gc.nii.gz'} -r {chain}")
    run("greedy", "-d", "3", "-rf", fixed, "-rm", moving, tmp_path / "v.nii.gz", "-rc", tmp_path / "vc.nii.gz",
        "-r", tmp_path / "gw.nii.gz", tmp_path / "ga.mat")
    g, v = load(tmp_path / "g.nii.gz"), load(tmp_path / "v.nii.gz")
    assert np.abs(g - v).max() <= 1.0
    # The composed warps (LPS, mm) agree to float32 precision.
    gc, vc = load(tmp_path / "gc.nii.gz"), load(tmp_path / "vc.nii.gz")
    assert gc.shape == vc.shape and np.abs(gc - vc).max() < 1e-3


def test_points_move_alike(pair, tmp_path):
    """-rs: mesh vertices through the same chain in both tools (fixed space → moving space)."""
    fixed, moving, out = pair
    mesh = tmp_path / "points.vtk"
    # The truth closed mid-surface lives in the closed (fixed) frame's space.
    src = fixed.parent / "truth" / "closed_midsurface.vtk"
    run("convert", src, mesh, "--ascii")
    greedy(f"-d 3 -rf {fixed} -rs {mesh} {tmp_path / 'g.vtk'} -r {out / 'warp.nii.gz'} {out / 'affine.mat'}")
    run("greedy", "-d", "3", "-rf", fixed, "-rs", mesh, tmp_path / "v.vtk", "-r", out / "warp.nii.gz",
        out / "affine.mat")
    g, v = mesh_points(tmp_path / "g.vtk"), mesh_points(tmp_path / "v.vtk")
    assert g.shape == v.shape
    assert np.abs(g - v).max() < 1e-3, np.abs(g - v).max()


def test_inverse_warp_brings_points_back(pair, tmp_path):
    """Greedy maps moving-space points back with our inverse: -r affine.mat,-1 warp_inv."""
    fixed, moving, out = pair
    mesh = tmp_path / "points.vtk"
    run("convert", fixed.parent / "truth" / "closed_midsurface.vtk", mesh, "--ascii")
    forward = tmp_path / "fwd.vtk"
    run("greedy", "-d", "3", "-rf", fixed, "-rs", mesh, forward, "-r", out / "warp.nii.gz", out / "affine.mat")
    greedy(f"-d 3 -rf {fixed} -rs {forward} {tmp_path / 'back.vtk'} -r {out / 'affine.mat'},-1 {out / 'warp_inv.nii.gz'}")
    err = np.linalg.norm(mesh_points(tmp_path / "back.vtk") - mesh_points(mesh), axis=1)
    assert err.mean() < 0.05 and err.max() < 0.5, (err.mean(), err.max())


def test_warps_are_written_rounded_to_greedys_default_precision(pair, tmp_path):
    """Without -wp, the warp is written as Greedy writes it: each displacement component,
    in voxels of the fixed grid, rounded to a multiple of 0.1 (GREEDY_NOTES §1.9)."""
    fixed, moving, out = pair
    run("greedy", "-d", "3", "-n", "30x20", "-m", "NCC", "2x2x2", "-svlb", "-i", fixed, moving,
        "-it", out / "affine.mat", "-o", tmp_path / "rounded.nii.gz")

    def voxel_displacements(path):
        img = nib.load(str(path))
        lps = np.asarray(img.dataobj).astype(np.float64).reshape(-1, 3)
        ras = lps * np.array([-1.0, -1.0, 1.0])
        return ras @ np.linalg.inv(img.affine[:3, :3]).T

    rounded, exact = voxel_displacements(tmp_path / "rounded.nii.gz"), voxel_displacements(out / "warp.nii.gz")
    steps = rounded / 0.1
    assert np.abs(steps - np.round(steps)).max() < 1e-3
    assert np.abs(rounded - exact).max() <= 0.05 + 1e-4
    assert np.abs(rounded - exact).max() > 0.01


def iteration_energies(stdout):
    """(level, iteration, energy) of Greedy's per-iteration lines."""
    rows = []
    for line in stdout.splitlines():
        words = line.split()
        if len(words) == 7 and words[0] == "Level" and words[2] == "Iter" and words[5] == "=":
            rows.append((int(words[1]), int(words[3]), float(words[6])))
    return rows


def both_logs(tav_case, tmp_path, capfd, iterations, metric):
    """The per-iteration lines of Greedy (its C++ code prints to this process's stdout,
    read through `capfd`) and of `valvetrack greedy` on the same command line (`-noise 0`:
    Greedy adds no random noise)."""
    words = ["-d", "3", "-threads", "2", "-n", iterations, "-m", *metric, "-noise", "0", "-svlb",
             "-i", tav_case / "closed.nii.gz", tav_case / "open.nii.gz"]
    capfd.readouterr()
    greedy(" ".join(map(str, [*words, "-o", tmp_path / "g.nii.gz"])))
    theirs = iteration_energies(capfd.readouterr().out)
    ours = iteration_energies(run("greedy", *words, "-o", tmp_path / "v.nii.gz").stdout)
    return ours, theirs


@pytest.mark.parametrize("metric", [["NCC", "2x2x2"], ["SSD"]])
def test_iteration_log_is_greedys(tav_case, tmp_path, capfd, metric):
    """`valvetrack greedy` prints Greedy's per-iteration lines with Greedy's energies. At full
    resolution the first is computed on the same images with the same formula, so it agrees
    to the printed digits; the next follow the same path."""
    ours, theirs = both_logs(tav_case, tmp_path, capfd, "3", metric)
    assert [r[:2] for r in ours] == [r[:2] for r in theirs] == [(0, 0), (0, 1), (0, 2)]
    assert ours[0][2] == pytest.approx(theirs[0][2], abs=2e-6)
    for (_, _, a), (_, _, b) in zip(ours, theirs):
        assert a == pytest.approx(b, rel=0.01)
    # Levels are numbered as Greedy's, coarsest first (its pyramid kernel differs from ours
    # by about 1 % in the coarse level's energy).
    ours, theirs = both_logs(tav_case, tmp_path, capfd, "2x1", metric)
    assert [r[:2] for r in ours] == [r[:2] for r in theirs] == [(0, 0), (0, 1), (1, 0)]
    for (_, _, a), (_, _, b) in zip(ours, theirs):
        assert a == pytest.approx(b, rel=0.03)
