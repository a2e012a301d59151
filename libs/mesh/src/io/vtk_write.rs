//! Writer of VTK legacy 4.2 files: POLYDATA (surfaces: VTK, ParaView, 3D Slicer) or
//! UNSTRUCTURED_GRID of triangles (the legacy dataset meshio reads; ParaView too). Every array goes in a FIELD block of POINT_DATA or
//! CELL_DATA (any component count; read by VTK/ParaView and meshio); `leaflet` and
//! `boundary` as `int`, the rest as `double`. ASCII floats use Rust's shortest
//! round-trip form, so reading back gives the same bits.

use std::io::Write;

use super::assemble::arrays_for_writing;
use super::vtk_read::encode_name;
use crate::{DataArray, TriMesh};

pub(crate) fn serialise(mesh: &TriMesh, binary: bool, grid: bool) -> Vec<u8> {
    let mut out = Vec::new();
    let mode = if binary { "BINARY" } else { "ASCII" };
    let nv = mesh.vertices.len();
    let nt = mesh.triangles.len();
    let dataset = if grid { "UNSTRUCTURED_GRID" } else { "POLYDATA" };
    let _ = write!(out, "# vtk DataFile Version 4.2\nvalvetrack mesh\n{mode}\nDATASET {dataset}\nPOINTS {nv} double\n");
    let coords: Vec<f64> = mesh.vertices.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    put_doubles(&mut out, &coords, 3, binary);
    let _ = writeln!(out, "{} {nt} {}", if grid { "CELLS" } else { "POLYGONS" }, 4 * nt);
    let conn: Vec<i64> = mesh.triangles.iter().flat_map(|t| [3, t[0] as i64, t[1] as i64, t[2] as i64]).collect();
    put_ints(&mut out, &conn, 4, binary);
    if grid {
        const VTK_TRIANGLE: i64 = 5;
        let _ = writeln!(out, "CELL_TYPES {nt}");
        put_ints(&mut out, &vec![VTK_TRIANGLE; nt], 1, binary);
    }
    let (points, cells) = arrays_for_writing(mesh);
    put_field(&mut out, "CELL_DATA", nt, &cells, binary);
    put_field(&mut out, "POINT_DATA", nv, &points, binary);
    out
}

fn put_field(out: &mut Vec<u8>, section: &str, items: usize, arrays: &[DataArray], binary: bool) {
    let _ = write!(out, "{section} {items}\nFIELD FieldData {}\n", arrays.len());
    for (i, a) in arrays.iter().enumerate() {
        let name = encode_name(&a.name);
        if i == 0 {
            let _ = writeln!(out, "{name} {} {items} int", a.components);
            let ints: Vec<i64> = a.values.iter().map(|&v| v as i64).collect();
            put_ints(out, &ints, a.components, binary);
        } else {
            let _ = writeln!(out, "{name} {} {items} double", a.components);
            put_doubles(out, &a.values, a.components, binary);
        }
    }
}

fn put_doubles(out: &mut Vec<u8>, v: &[f64], per_line: usize, binary: bool) {
    if binary {
        for x in v {
            out.extend_from_slice(&x.to_be_bytes());
        }
        out.push(b'\n');
    } else {
        put_text(out, v.iter().map(|x| format!("{x:?}")), per_line);
    }
}

fn put_ints(out: &mut Vec<u8>, v: &[i64], per_line: usize, binary: bool) {
    if binary {
        for &x in v {
            out.extend_from_slice(&(x as i32).to_be_bytes());
        }
        out.push(b'\n');
    } else {
        put_text(out, v.iter().map(|x| x.to_string()), per_line);
    }
}

fn put_text(out: &mut Vec<u8>, items: impl Iterator<Item = String>, per_line: usize) {
    for (i, s) in items.enumerate() {
        if i % per_line.max(1) != 0 {
            out.push(b' ');
        } else if i > 0 {
            out.push(b'\n');
        }
        out.extend_from_slice(s.as_bytes());
    }
    out.push(b'\n');
}
