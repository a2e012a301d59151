//! Writer of VTK XML PolyData (.vtp), version 1.0, little-endian. Binary arrays are
//! inline base64: one stream per array of a UInt64 byte count then the data
//! (`header_type="UInt64"`, uncompressed), as VTK itself writes them. Points Float64,
//! connectivity/offsets Int64, `leaflet`/`boundary` Int32, other arrays Float64.

use std::fmt::Write;

use base64::Engine;

use super::assemble::arrays_for_writing;
use crate::{DataArray, TriMesh};

enum Values<'a> {
    F64(&'a [f64]),
    I64(Vec<i64>),
    I32(Vec<i32>),
}

pub(crate) fn serialise(mesh: &TriMesh, binary: bool) -> Vec<u8> {
    let (nv, nt) = (mesh.vertices.len(), mesh.triangles.len());
    let mut s = String::new();
    let _ = write!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
         <PolyData>\n<Piece NumberOfPoints=\"{nv}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{nt}\">\n"
    );
    let (points, cells) = arrays_for_writing(mesh);
    put_arrays(&mut s, "PointData", &points, binary);
    put_arrays(&mut s, "CellData", &cells, binary);
    let coords: Vec<f64> = mesh.vertices.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    s.push_str("<Points>\n");
    put_array(&mut s, None, 3, Values::F64(&coords), binary);
    s.push_str("</Points>\n<Polys>\n");
    let conn: Vec<i64> = mesh.triangles.iter().flat_map(|t| t.map(|v| v as i64)).collect();
    put_array(&mut s, Some("connectivity"), 1, Values::I64(conn), binary);
    let offsets: Vec<i64> = (1..=nt as i64).map(|i| 3 * i).collect();
    put_array(&mut s, Some("offsets"), 1, Values::I64(offsets), binary);
    s.push_str("</Polys>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    s.into_bytes()
}

fn put_arrays(s: &mut String, section: &str, arrays: &[DataArray], binary: bool) {
    let _ = writeln!(s, "<{section}>");
    for (i, a) in arrays.iter().enumerate() {
        let values =
            if i == 0 { Values::I32(a.values.iter().map(|&v| v as i32).collect()) } else { Values::F64(&a.values) };
        put_array(s, Some(&a.name), a.components, values, binary);
    }
    let _ = writeln!(s, "</{section}>");
}

fn put_array(s: &mut String, name: Option<&str>, comps: usize, values: Values, binary: bool) {
    let ty = match values {
        Values::F64(_) => "Float64",
        Values::I64(_) => "Int64",
        Values::I32(_) => "Int32",
    };
    let name_attr = name.map(|n| format!(" Name=\"{}\"", escape(n))).unwrap_or_default();
    let format = if binary { "binary" } else { "ascii" };
    let _ = writeln!(s, "<DataArray type=\"{ty}\"{name_attr} NumberOfComponents=\"{comps}\" format=\"{format}\">");
    if binary {
        let mut bytes = Vec::new();
        match &values {
            Values::F64(v) => v.iter().for_each(|x| bytes.extend_from_slice(&x.to_le_bytes())),
            Values::I64(v) => v.iter().for_each(|x| bytes.extend_from_slice(&x.to_le_bytes())),
            Values::I32(v) => v.iter().for_each(|x| bytes.extend_from_slice(&x.to_le_bytes())),
        }
        let mut block = (bytes.len() as u64).to_le_bytes().to_vec();
        block.extend_from_slice(&bytes);
        s.push_str(&base64::engine::general_purpose::STANDARD.encode(&block));
        s.push('\n');
    } else {
        let per_line = comps.max(1);
        let texts: Vec<String> = match &values {
            Values::F64(v) => v.iter().map(|x| format!("{x:?}")).collect(),
            Values::I64(v) => v.iter().map(|x| x.to_string()).collect(),
            Values::I32(v) => v.iter().map(|x| x.to_string()).collect(),
        };
        for line in texts.chunks(per_line) {
            s.push_str(&line.join(" "));
            s.push('\n');
        }
    }
    s.push_str("</DataArray>\n");
}

fn escape(name: &str) -> String {
    name.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}
