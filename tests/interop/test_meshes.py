"""Mesh files against the reference readers and writers.

PolyData (.vtk legacy, .vtp) is checked with VTK's own Python package, the format's
reference implementation (meshio reads neither PolyData nor .vtp). meshio writes the
PLY, STL and OBJ files valvetrack must read.
"""
import meshio
import numpy as np
import pytest
import vtk
from vtk.util.numpy_support import vtk_to_numpy, numpy_to_vtk

from conftest import run, run_json


def read_vtk(path):
    """Points, triangles, point arrays and cell arrays of a PolyData file, via VTK."""
    reader = vtk.vtkXMLPolyDataReader() if str(path).endswith(".vtp") else vtk.vtkPolyDataReader()
    reader.SetFileName(str(path))
    if not str(path).endswith(".vtp"):
        reader.ReadAllScalarsOn()
        reader.ReadAllVectorsOn()
        reader.ReadAllFieldsOn()
    reader.Update()
    poly = reader.GetOutput()
    points = vtk_to_numpy(poly.GetPoints().GetData()).astype(np.float64)
    polys = vtk_to_numpy(poly.GetPolys().GetConnectivityArray()).reshape(-1, 3)
    def arrays(data):
        return {data.GetArrayName(i): vtk_to_numpy(data.GetArray(i)) for i in range(data.GetNumberOfArrays())}
    return points, polys, arrays(poly.GetPointData()), arrays(poly.GetCellData())


def test_truth_meshes_open_in_vtk(tav_case):
    po, to, pd_o, cd_o = read_vtk(tav_case / "truth" / "open_midsurface.vtk")
    pc, tc, pd_c, cd_c = read_vtk(tav_case / "truth" / "closed_midsurface.vtk")
    assert po.shape == pc.shape and po.shape[0] > 1000
    np.testing.assert_array_equal(to, tc)
    for name in ("u", "v", "boundary"):
        assert name in pd_o, f"point array {name} missing: {list(pd_o)}"
    assert "leaflet" in cd_o and "truth_areal_strain" in cd_o
    np.testing.assert_array_equal(np.unique(cd_o["leaflet"]), [1, 2, 3])
    # Boundary codes: 0 interior, 1 attached, 2 free edge.
    assert set(np.unique(pd_o["boundary"]).astype(int)) == {0, 1, 2}
    assert np.all((pd_o["u"] >= 0) & (pd_o["u"] <= 1)) and np.all((pd_o["v"] >= 0) & (pd_o["v"] <= 1))
    info = run_json("info", tav_case / "truth" / "open_midsurface.vtk")
    assert info["vertices"] == po.shape[0] and info["triangles"] == to.shape[0]


@pytest.mark.parametrize("fmt", ["vtk-binary", "vtk-ascii", "vtp"])
def test_our_formats_read_identically_in_vtk(tmp_path, tav_case, fmt):
    src = tav_case / "truth" / "open_midsurface.vtk"
    out = tmp_path / ("mesh.vtp" if fmt == "vtp" else "mesh.vtk")
    run("convert", src, out, *(["--ascii"] if fmt == "vtk-ascii" else []))
    p0, t0, pd0, cd0 = read_vtk(src)
    p1, t1, pd1, cd1 = read_vtk(out)
    np.testing.assert_array_equal(p1, p0)
    np.testing.assert_array_equal(t1, t0)
    for name in ("u", "v", "boundary"):
        np.testing.assert_array_equal(pd1[name], pd0[name])
    for name in ("leaflet", "truth_areal_strain"):
        np.testing.assert_array_equal(cd1[name], cd0[name])


@pytest.mark.parametrize("ascii_file", [False, True])
def test_unstructured_grid_output_opens_in_meshio_with_arrays(tmp_path, tav_case, ascii_file):
    src = tav_case / "truth" / "open_midsurface.vtk"
    out = tmp_path / "grid.vtk"
    run("convert", src, out, "--unstructured-grid", *(["--ascii"] if ascii_file else []))
    ref_points, ref_tris, ref_pd, ref_cd = read_vtk(src)
    m = meshio.read(str(out))
    np.testing.assert_array_equal(m.points, ref_points)
    np.testing.assert_array_equal(m.get_cells_type("triangle"), ref_tris)
    for name in ("u", "v", "boundary"):
        np.testing.assert_array_equal(np.ravel(m.point_data[name]), np.ravel(ref_pd[name]))
    for name in ("leaflet", "truth_areal_strain"):
        np.testing.assert_array_equal(np.ravel(m.cell_data[name][0]), np.ravel(ref_cd[name]))


def vtk_tetra_surface():
    pts = np.array([[0, 0, 0], [1.5, 0, 0], [0, 2.0, 0], [0, 0, 2.5]], float)
    tris = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    return pts, tris


@pytest.mark.parametrize("writer", ["legacy-ascii", "legacy-binary", "xml-ascii", "xml-binary", "xml-appended-zlib"])
def test_vtk_written_files_read(tmp_path, writer, binary):
    """Files VTK itself writes, with a scalar and a 3-component point array and a cell array."""
    pts, tris = vtk_tetra_surface()
    poly = vtk.vtkPolyData()
    points = vtk.vtkPoints()
    points.SetData(numpy_to_vtk(pts))
    poly.SetPoints(points)
    cells = vtk.vtkCellArray()
    for t in tris:
        cells.InsertNextCell(3, [int(i) for i in t])
    poly.SetPolys(cells)
    temp = numpy_to_vtk(np.array([1.25, -2.5, 3.0, 4.75]))
    temp.SetName("temperature")
    poly.GetPointData().AddArray(temp)
    vec = numpy_to_vtk(pts * 2.0)
    vec.SetName("velocity")
    poly.GetPointData().AddArray(vec)
    leaf = numpy_to_vtk(np.array([1, 2, 2, 3], dtype=np.int32))
    leaf.SetName("leaflet")
    poly.GetCellData().AddArray(leaf)
    if writer.startswith("legacy"):
        path = tmp_path / "m.vtk"
        w = vtk.vtkPolyDataWriter()
        w.SetFileTypeToBinary() if writer.endswith("binary") else w.SetFileTypeToASCII()
    else:
        path = tmp_path / "m.vtp"
        w = vtk.vtkXMLPolyDataWriter()
        if writer == "xml-ascii":
            w.SetDataModeToAscii()
        elif writer == "xml-binary":
            w.SetDataModeToBinary()
            w.SetCompressorTypeToNone()
        else:
            w.SetDataModeToAppended()
            w.SetCompressorTypeToZLib()
    w.SetFileName(str(path))
    w.SetInputData(poly)
    assert w.Write() == 1
    out = tmp_path / "back.vtk"
    proc = run("convert", path, out, check=False)
    if writer == "xml-appended-zlib" and proc.returncode != 0:
        # Compressed appended data is outside what valvetrack reads: it must say so clearly.
        assert "m.vtp" in proc.stderr and "compress" in proc.stderr.lower() or "appended" in proc.stderr.lower()
        return
    assert proc.returncode == 0, proc.stderr
    p, t, pd, cd = read_vtk(out)
    np.testing.assert_allclose(p, pts, atol=1e-12)
    np.testing.assert_array_equal(t, tris)
    np.testing.assert_allclose(np.ravel(pd["temperature"]), [1.25, -2.5, 3.0, 4.75])
    np.testing.assert_allclose(pd["velocity"].reshape(-1, 3), pts * 2.0)
    np.testing.assert_array_equal(np.ravel(cd["leaflet"]), [1, 2, 2, 3])


@pytest.mark.parametrize("ext,binary_file", [(".ply", True), (".ply", False), (".stl", True),
                                             (".stl", False), (".obj", False)])
def test_meshio_written_files_read(tmp_path, ext, binary_file, binary):
    pts, tris = vtk_tetra_surface()
    src = tmp_path / f"m{ext}"
    mesh = meshio.Mesh(pts, [("triangle", tris)])
    if ext == ".obj":
        meshio.write(str(src), mesh)
    else:
        meshio.write(str(src), mesh, binary=binary_file)
    out = tmp_path / "back.vtk"
    run("convert", src, out)
    p, t, _, _ = read_vtk(out)
    assert p.shape == (4, 3)
    # STL is a triangle soup: after merging, vertices come in order of first use.
    np.testing.assert_allclose(np.array(sorted(map(tuple, p))), np.array(sorted(map(tuple, pts))), atol=1e-6)
    # STL stores a triangle soup; after merging, each triangle must have the same corners.
    corners = lambda P, T: {tuple(sorted(map(tuple, np.round(P[x], 6)))) for x in T}
    assert corners(p, t) == corners(pts, tris)
    info = run_json("info", src)
    assert info["triangles"] == 4 and info["vertices"] == 4
