"""Mutual information (`-m MI`, `-m NMI`) against Greedy itself (picsl_greedy runs the same
C++ code as the `greedy` binary): the same affine command line on the same phantom pair
gives the same matrix within a fraction of a voxel. Greedy's affine jitter is drawn from a
clock-seeded generator, ours is a fixed hash, so the two agree only up to that sampling noise.

Greedy's own `-m NMI` diverges on this pair (its matrix scales z by ~13: with the histogram
restricted to the overlap, shrinking the overlap raises NMI); ours stays at the MI answer,
so our NMI is compared with Greedy's MI matrix.
"""
import numpy as np
import pytest
import vtk
from picsl_greedy import Greedy3D
from vtk.util.numpy_support import vtk_to_numpy

from conftest import run


def mesh_points(path):
    r = vtk.vtkPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    return vtk_to_numpy(r.GetOutput().GetPoints().GetData()).astype(np.float64)


def moved(matrix, points):
    return points @ matrix[:3, :3].T + matrix[:3, 3]


@pytest.mark.parametrize("metric", ["MI", "NMI"])
def test_mi_affine_matches_greedys(tav_case, tmp_path, metric):
    fixed, moving = tav_case / "closed.nii.gz", tav_case / "open.nii.gz"
    cmd = "-d 3 -a -dof 12 -ia-image-centers -n 100x50x10 -m {} -i " + f"{fixed} {moving} -o"
    # Compared where it matters: the leaflets (the closed mid-surface, fixed space).
    points = mesh_points(tav_case / "truth" / "closed_midsurface.vtk")
    # Greedy's MI affine sometimes diverges on this pair (its random jitter; seen with -seed 1
    # too, where its threads still change the sampling): the leaflets then fly hundreds of mm.
    # The pair's true motion is a few mm, so a Greedy run moving them more than 20 mm on
    # average is its known failure; try the next seed (at most three).
    for seed in (1, 2, 3):
        Greedy3D().execute(f"{cmd.format('MI')} {tmp_path / 'g.mat'} -seed {seed}")
        g = np.loadtxt(tmp_path / "g.mat")
        travel = np.linalg.norm(moved(g, points) - points, axis=1)
        if travel.mean() < 20.0:
            break
    run("greedy", *cmd.format(metric).split(), tmp_path / "v.mat")
    v = np.loadtxt(tmp_path / "v.mat")
    assert g.shape == v.shape == (4, 4) and np.array_equal(v[3], [0, 0, 0, 1])
    apart = np.linalg.norm(moved(v, points) - moved(g, points), axis=1)
    # Voxels are 0.75 mm; Greedy's own result moves the leaflets by several mm.
    assert 2.0 < travel.mean() < 20.0, travel.mean()
    assert apart.mean() < 0.4 and apart.max() < 0.8, (apart.mean(), apart.max())
    assert apart.mean() < 0.1 * travel.mean(), (apart.mean(), travel.mean())
