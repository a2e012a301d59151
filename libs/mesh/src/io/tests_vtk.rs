//! Tests of the VTK legacy and VTK XML readers on hand-written files.

use std::path::Path;

use nalgebra::Point3;

use super::tests::sample_mesh;
use super::*;
use crate::BoundaryTag;

fn p() -> &'static Path {
    Path::new("test.vtk")
}

pub(super) const VTK_ASCII: &str = "# vtk DataFile Version 3.0
hand written
ASCII
DATASET POLYDATA
POINTS 5 float
0 0 0  1 0 0  1 1 0
0 1 0  2 0.5 0
LINES 1 3
2 0 4
POLYGONS 2 9
4 0 1 2 3
3 1 4 2
CELL_DATA 3
SCALARS leaflet int 1
LOOKUP_TABLE default
9 2 3
FIELD FieldData 1
pressure 2 3 double
1.5 2.5 3.5 4.5 5.5 6.5
POINT_DATA 5
SCALARS boundary int
LOOKUP_TABLE default
1 1 2 2 0
VECTORS velocity float
1 2 3 4 5 6 7 8 9 10 11 12 13 14 15
";

#[test]
fn hand_written_vtk_ascii_with_a_quad_lines_scalars_vectors_and_field() {
    let m = vtk_read::parse(VTK_ASCII.as_bytes(), p()).unwrap();
    assert_eq!(m.vertices.len(), 5);
    // The quad becomes a fan of two triangles; the line is ignored.
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [1, 4, 2]]);
    // Cell data cover the line first: polygons take items 1 and 2.
    assert_eq!(m.leaflet, vec![2, 2, 3]);
    assert_eq!(m.cell_array("pressure").unwrap().values, vec![3.5, 4.5, 3.5, 4.5, 5.5, 6.5]);
    assert_eq!(m.boundary[0], BoundaryTag::Attached);
    assert_eq!(m.boundary[2], BoundaryTag::FreeEdge);
    assert_eq!(m.boundary[4], BoundaryTag::Interior);
    let v = m.point_array("velocity").unwrap();
    assert_eq!((v.components, v.values[14]), (3, 15.0));
}

#[test]
fn hand_written_vtk_5_offsets_layout_with_metadata() {
    let text = "# vtk DataFile Version 5.1
vtk output
ASCII
DATASET POLYDATA
POINTS 4 double
0 0 0 1 0 0 1 1 0 0 1 0
METADATA
INFORMATION 0

POLYGONS 3 6
OFFSETS vtktypeint64
0 3 6
CONNECTIVITY vtktypeint64
0 1 2 0 2 3
CELL_DATA 2
FIELD FieldData 1
leaflet 1 2 int
4 5
";
    let m = vtk_read::parse(text.as_bytes(), p()).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.leaflet, vec![4, 5]);
}

/// meshio writes .vtk as an unstructured grid (version 5.1 layout); vertex and line
/// cells are skipped, quads and pixels triangulated, cell data follow their cells.
#[test]
fn hand_written_unstructured_grid_of_surface_cells() {
    let text = "# vtk DataFile Version 5.1
written by hand like meshio
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 5 double
0 0 0 1 0 0 1 1 0 0 1 0 2 0 0
CELLS 5 10
OFFSETS vtktypeint64
0 1 4 8 10
CONNECTIVITY vtktypeint64
4 1 4 2 0 1 3 2 0 4
CELL_TYPES 4
1
5
8
3
CELL_DATA 4
FIELD FieldData 1
leaflet 1 4 int
9 2 3 9
";
    let m = vtk_read::parse(text.as_bytes(), p()).unwrap();
    // Pixel (0 1 3 2) is the quad 0 1 2 3.
    assert_eq!(m.triangles, vec![[1, 4, 2], [0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.leaflet, vec![2, 3, 3]);
}

/// A binary VTK made byte by byte: float points, a strip, a double FIELD array.
#[test]
fn hand_made_binary_vtk_with_a_triangle_strip() {
    let mut b = b"# vtk DataFile Version 4.2\nstrip\nBINARY\nDATASET POLYDATA\nPOINTS 4 float\n".to_vec();
    for x in [0f32, 0., 0., 1., 0., 0., 0., 1., 0., 1., 1., 0.] {
        b.extend_from_slice(&x.to_be_bytes());
    }
    b.extend_from_slice(b"\nTRIANGLE_STRIPS 1 5\n");
    for i in [4i32, 0, 1, 2, 3] {
        b.extend_from_slice(&i.to_be_bytes());
    }
    b.extend_from_slice(b"\nCELL_DATA 1\nFIELD FieldData 1\nw 1 1 double\n");
    b.extend_from_slice(&0.75f64.to_be_bytes());
    b.extend_from_slice(b"\n");
    let m = vtk_read::parse(&b, p()).unwrap();
    assert_eq!(m.vertices[3], Point3::new(1.0, 1.0, 0.0));
    // Strip (0 1 2 3) → (0 1 2), (2 1 3): both with normal +z.
    assert_eq!(m.triangles, vec![[0, 1, 2], [2, 1, 3]]);
    assert!(m.triangle_normals().iter().all(|n| n.z == 1.0));
    assert_eq!(m.cell_array("w").unwrap().values, vec![0.75, 0.75]);
}

fn vtk_error(text: &[u8]) -> String {
    vtk_read::parse(text, p()).unwrap_err().to_string()
}

#[test]
fn vtk_errors_name_the_file_line_and_expectation() {
    let truncated = b"# vtk DataFile Version 4.2\nx\nBINARY\nDATASET POLYDATA\nPOINTS 1000000000000 double\n\0\0\0\0";
    let e = vtk_error(truncated);
    assert!(e.contains("test.vtk") && e.contains("line 6") && e.contains("truncated"), "{e}");
    let e = vtk_error(VTK_ASCII.replace("3 1 4 2", "3 1 9 2").as_bytes());
    assert!(e.contains("refers to point 9") && e.contains("5 points"), "{e}");
    let e = vtk_error(VTK_ASCII.replace("POLYGONS 2 9", "POLYGONS 3 9").as_bytes());
    assert!(e.contains("header says 3 cells"), "{e}");
    let e = vtk_error(VTK_ASCII.replace("1 1 0\n0 1 0", "1 nan 0\n0 1 0").as_bytes());
    assert!(e.contains("non-finite"), "{e}");
    let e = vtk_error(VTK_ASCII.replace("VECTORS", "VECTRS").as_bytes());
    assert!(e.contains("unknown keyword 'VECTRS'") && e.contains("line 24"), "{e}");
    let e = vtk_error(VTK_ASCII.replace("9 2 3", "9 2.5 3").as_bytes());
    assert!(e.contains("'leaflet'") && e.contains("2.5"), "{e}");
    let e = vtk_error(VTK_ASCII.replace("1 1 2 2 0", "1 1 2 7 0").as_bytes());
    assert!(e.contains("'boundary'") && e.contains("0..=2"), "{e}");
    let e = vtk_error(VTK_ASCII.replace("CELL_DATA 3", "CELL_DATA 4").as_bytes());
    assert!(e.contains("line 17") && e.contains("value 3 is 'FIELD', expected a number"), "{e}");
    let e = vtk_error(b"# vtk DataFile Version 4.2\nx\nASCII\nDATASET STRUCTURED_POINTS\n");
    assert!(e.contains("expected POLYDATA or UNSTRUCTURED_GRID"), "{e}");
    let tet =
        "# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n\
               CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n";
    let e = vtk_error(tet.as_bytes());
    assert!(e.contains("cell 0 has VTK type 10"), "{e}");
    let e = vtk_error(b"hello");
    assert!(e.contains("line 1") && e.contains("# vtk DataFile Version"), "{e}");
}

const VTP_ASCII: &str = r#"<?xml version="1.0"?>
<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">
  <PolyData>
    <Piece NumberOfPoints="4" NumberOfVerts="1" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="1">
      <PointData Scalars="boundary">
        <DataArray type="UInt8" Name="boundary" format="ascii">1 1 2 0</DataArray>
      </PointData>
      <CellData>
        <DataArray type="Int32" Name="leaflet" format="ascii">0 3</DataArray>
        <DataArray type="Float32" Name="e" NumberOfComponents="2" format="ascii">9 9 0.5 0.25</DataArray>
      </CellData>
      <Points>
        <DataArray type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 1 1 0 0 1 0</DataArray>
      </Points>
      <Verts>
        <DataArray type="Int64" Name="connectivity" format="ascii">0</DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">1</DataArray>
      </Verts>
      <Polys>
        <DataArray type="Int64" Name="connectivity" format="ascii">0 1 2 3</DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">4</DataArray>
      </Polys>
    </Piece>
  </PolyData>
</VTKFile>
"#;

#[test]
fn hand_written_vtp_ascii_with_a_vert_and_a_quad() {
    let m = vtp_read::parse(VTP_ASCII.as_bytes(), Path::new("t.vtp")).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.leaflet, vec![3, 3]);
    assert_eq!(m.cell_array("e").unwrap().values, vec![0.5, 0.25, 0.5, 0.25]);
    assert_eq!(m.boundary[2], BoundaryTag::FreeEdge);
}

#[test]
fn vtp_binary_with_uint32_headers_encoded_separately_and_big_endian() {
    use base64::Engine;
    let enc = |b: &[u8]| base64::engine::general_purpose::STANDARD.encode(b);
    let points: Vec<u8> = [0f64, 0., 0., 2., 0., 0., 0., 2., 0.].iter().flat_map(|x| x.to_be_bytes()).collect();
    let conn: Vec<u8> = [0i32, 1, 2].iter().flat_map(|x| x.to_be_bytes()).collect();
    let offs: Vec<u8> = 3i32.to_be_bytes().to_vec();
    let block = |data: &[u8]| format!("{}{}", enc(&(data.len() as u32).to_be_bytes()), enc(data));
    let text = format!(
        r#"<VTKFile type="PolyData" byte_order="BigEndian" header_type="UInt32"><PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
<Points><DataArray type="Float64" NumberOfComponents="3" format="binary">{}</DataArray></Points>
<Polys><DataArray type="Int32" Name="connectivity" format="binary">{}</DataArray>
<DataArray type="Int32" Name="offsets" format="binary">{}</DataArray></Polys></Piece></PolyData></VTKFile>"#,
        block(&points),
        block(&conn),
        block(&offs)
    );
    let m = vtp_read::parse(text.as_bytes(), Path::new("t.vtp")).unwrap();
    assert_eq!(m.vertices[1], Point3::new(2.0, 0.0, 0.0));
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
    assert_eq!(m.total_area(), 2.0);
}

/// A file as ParaView saves by default: appended raw data, zlib-compressed, UInt64
/// headers; and the same arrays appended as base64 without compression.
#[test]
fn vtp_appended_raw_zlib_and_appended_base64() {
    use base64::Engine;
    use std::io::Write;
    let points: Vec<u8> = [0f32, 0., 0., 3., 0., 0., 0., 2., 0.].iter().flat_map(|x| x.to_le_bytes()).collect();
    let conn: Vec<u8> = [0i64, 1, 2].iter().flat_map(|x| x.to_le_bytes()).collect();
    let offs: Vec<u8> = 3i64.to_le_bytes().to_vec();
    let leaf: Vec<u8> = 6i32.to_le_bytes().to_vec();
    let arrays = [&points, &conn, &offs, &leaf];
    let xml = |compressor: &str, encoding: &str, offsets: &[usize]| {
        format!(
            r#"<?xml version="1.0"?>
<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64"{compressor}>
<PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
<CellData><DataArray type="Int32" Name="leaflet" format="appended" offset="{}"/></CellData>
<Points><DataArray type="Float32" NumberOfComponents="3" format="appended" offset="{}"/></Points>
<Polys><DataArray type="Int64" Name="connectivity" format="appended" offset="{}"/>
<DataArray type="Int64" Name="offsets" format="appended" offset="{}"/></Polys>
</Piece></PolyData>
<AppendedData encoding="{encoding}">
   _"#,
            offsets[3], offsets[0], offsets[1], offsets[2]
        )
        .into_bytes()
    };
    // Raw + zlib: per array [nblocks=1, block size, last size, compressed size] then data.
    let mut data = Vec::new();
    let mut offsets = Vec::new();
    for a in arrays {
        let mut enc = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(a).unwrap();
        let z = enc.finish().unwrap();
        offsets.push(data.len());
        for v in [1u64, a.len() as u64, a.len() as u64, z.len() as u64] {
            data.extend_from_slice(&v.to_le_bytes());
        }
        data.extend_from_slice(&z);
    }
    let mut file = xml(r#" compressor="vtkZLibDataCompressor""#, "raw", &offsets);
    let start = file.len();
    file.extend_from_slice(&data);
    file.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    let m = vtp_read::parse(&file, Path::new("z.vtp")).unwrap();
    assert_eq!(m.vertices[1], Point3::new(3.0, 0.0, 0.0));
    assert_eq!((m.triangles.clone(), m.leaflet.clone(), m.total_area()), (vec![[0, 1, 2]], vec![6], 3.0));
    // A truncated compressed block is an error, not a panic.
    for (cut, expected) in [
        (offsets[0] + 35, "truncated"),
        (offsets[0] + 20, "header runs past the end"),
        (offsets[0] + 5, "shorter than its header"),
    ] {
        let e = vtp_read::parse(&file[..start + cut], Path::new("z.vtp")).unwrap_err().to_string();
        assert!(e.contains("z.vtp") && e.contains("line 5") && e.contains(expected), "{e}");
    }

    // Base64, uncompressed: each array one stream of header + data, offsets in characters.
    let mut text = String::new();
    let mut offsets = Vec::new();
    for a in arrays {
        offsets.push(text.len());
        let mut block = (a.len() as u64).to_le_bytes().to_vec();
        block.extend_from_slice(a);
        text.push_str(&base64::engine::general_purpose::STANDARD.encode(&block));
    }
    let mut file = xml("", "base64", &offsets);
    file.extend_from_slice(text.as_bytes());
    file.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    let b = vtp_read::parse(&file, Path::new("b.vtp")).unwrap();
    assert_eq!(b, m);
}

#[test]
fn vtp_errors() {
    let path = Path::new("t.vtp");
    let e = vtp_read::parse(b"<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"1\"><Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"appended\" offset=\"0\"/></Points></Piece></PolyData><AppendedData encoding=\"raw\">_\x40\0\0\0xx</AppendedData></VTKFile>", path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("t.vtp") && e.contains("header says 64 bytes, only 2 are left"), "{e}");
    let e = vtp_read::parse(VTP_ASCII.replace("0 1 2 3</DataArray>", "0 1 2 8</DataArray>").as_bytes(), path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("refers to point 8"), "{e}");
    let e = vtp_read::parse(VTP_ASCII.replace(" 1 1 0 0 1 0</DataArray>", " 1 1 0</DataArray>").as_bytes(), path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 13") && e.contains("expected 4 × 3"), "{e}");
    let e = vtp_read::parse(VTP_ASCII.replace("</Piece>", "").as_bytes(), path).unwrap_err().to_string();
    assert!(e.contains("XML") || e.contains("truncated"), "{e}");
    // A compressor on an ascii file does not matter; an unsupported one on binary data does.
    assert!(vtp_read::parse(
        VTP_ASCII.replace("byte_order", "compressor=\"vtkZLibDataCompressor\" byte_order").as_bytes(),
        path
    )
    .is_ok());
    let lz4 = String::from_utf8(vtp_write::serialise(&sample_mesh(), true))
        .unwrap()
        .replace("header_type", "compressor=\"vtkLZ4DataCompressor\" header_type");
    let e = vtp_read::parse(lz4.as_bytes(), path).unwrap_err().to_string();
    assert!(e.contains("vtkLZ4DataCompressor is not supported"), "{e}");
}
