//! Reader of VTK legacy files (ASCII and BINARY; cell layout of versions ≤ 4.2 and the
//! OFFSETS/CONNECTIVITY layout of 5.x): POLYDATA, and UNSTRUCTURED_GRID made of surface
//! cells (what meshio writes for .vtk): triangles, quads, pixels, polygons, strips;
//! vertex and line cells are skipped, volume cells are an error.

use std::path::Path;

use nalgebra::Point3;

use super::assemble::{FaceKind, RawMesh};
use super::cursor::Cursor;
use super::values::{to_index, Scalar};
use crate::{DataArray, MeshError, TriMesh};

/// Cells as read. PolyData numbers its cells verts, lines, polys, strips (whatever the
/// order of sections in the file); an unstructured grid in file order with CELL_TYPES.
#[derive(Default)]
struct Sections {
    counts: [usize; 4],
    polys: Vec<Vec<u32>>,
    strips: Vec<Vec<u32>>,
    grid_cells: Vec<Vec<u32>>,
    grid_types: Option<Vec<f64>>,
}

#[derive(Clone, Copy)]
enum Target {
    Dataset,
    Points(usize),
    Cells(usize),
}

struct Reader<'a> {
    c: Cursor<'a>,
    binary: bool,
    version_major: u32,
    unstructured: bool,
    target: Target,
    vertices: Option<Vec<Point3<f64>>>,
    sections: Sections,
    point_arrays: Vec<DataArray>,
    cell_arrays: Vec<DataArray>,
}

pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<TriMesh, MeshError> {
    let mut c = Cursor::new(bytes, path, "VTK");
    let first = c.rest_of_line();
    let version = first
        .strip_prefix("# vtk DataFile Version")
        .ok_or_else(|| c.error(format!("expected '# vtk DataFile Version x.y' as the first line, found '{first}'")))?;
    let version_major = version.trim().split('.').next().and_then(|v| v.parse::<u32>().ok()).unwrap_or(3);
    let _title = c.rest_of_line();
    let binary = match c.expect_token("ASCII or BINARY")?.to_ascii_uppercase().as_str() {
        "ASCII" => false,
        "BINARY" => true,
        other => return Err(c.error(format!("expected ASCII or BINARY, found '{other}'"))),
    };
    let kw = c.expect_token("DATASET")?;
    if !kw.eq_ignore_ascii_case("DATASET") {
        return Err(c.error(format!("expected 'DATASET POLYDATA', found '{kw}'")));
    }
    let kind = c.expect_token("a dataset type")?.to_ascii_uppercase();
    if kind != "POLYDATA" && kind != "UNSTRUCTURED_GRID" {
        return Err(c.error(format!("dataset type is {kind}, expected POLYDATA or UNSTRUCTURED_GRID")));
    }
    c.rest_of_line();
    let mut r = Reader {
        c,
        binary,
        version_major,
        unstructured: kind == "UNSTRUCTURED_GRID",
        target: Target::Dataset,
        vertices: None,
        sections: Sections::default(),
        point_arrays: Vec::new(),
        cell_arrays: Vec::new(),
    };
    while let Some(kw) = r.c.token()? {
        r.section(&kw.to_ascii_uppercase())?;
    }
    r.finish(path)
}

impl<'a> Reader<'a> {
    fn args(&mut self) -> Vec<&'a str> {
        self.c.rest_of_line().split_whitespace().collect()
    }

    fn arg<T: std::str::FromStr>(&self, args: &[&str], i: usize, keyword: &str, what: &str) -> Result<T, MeshError> {
        let a = args.get(i).ok_or_else(|| self.c.error(format!("{keyword}: missing {what}")))?;
        a.parse::<T>().map_err(|_| self.c.error(format!("{keyword}: expected {what}, found '{a}'")))
    }

    fn scalar(&self, args: &[&str], i: usize, keyword: &str) -> Result<Scalar, MeshError> {
        let name = args.get(i).ok_or_else(|| self.c.error(format!("{keyword}: missing the data type")))?;
        Scalar::from_vtk_legacy(name)
            .ok_or_else(|| self.c.error(format!("{keyword}: unknown or unsupported data type '{name}'")))
    }

    fn values(&mut self, n: usize, ty: Scalar, what: &str) -> Result<Vec<f64>, MeshError> {
        self.c.values(n, ty, self.binary, true, what)
    }

    fn section(&mut self, kw: &str) -> Result<(), MeshError> {
        match kw {
            "POINTS" => self.points(),
            "VERTICES" => self.cells(0, kw),
            "LINES" => self.cells(1, kw),
            "POLYGONS" => self.cells(2, kw),
            "TRIANGLE_STRIPS" => self.cells(3, kw),
            "CELLS" if self.unstructured => self.cells(4, kw),
            "CELL_TYPES" if self.unstructured => {
                let args = self.args();
                let n: usize = self.arg(&args, 0, kw, "a cell count")?;
                self.sections.grid_types = Some(self.values(n, Scalar::I32, kw)?);
                Ok(())
            }
            "POINT_DATA" | "CELL_DATA" => {
                let args = self.args();
                let n: usize = self.arg(&args, 0, kw, "a count")?;
                self.target = if kw == "POINT_DATA" { Target::Points(n) } else { Target::Cells(n) };
                Ok(())
            }
            "SCALARS" => self.scalars(),
            "COLOR_SCALARS" => {
                let args = self.args();
                let comps: usize = self.arg(&args, 1, kw, "a component count")?;
                let ty = if self.binary { Scalar::U8 } else { Scalar::F32 };
                let scale = if self.binary { 1.0 / 255.0 } else { 1.0 };
                self.attribute(args.first().copied(), comps, ty, kw, scale)
            }
            "VECTORS" | "NORMALS" | "TENSORS" | "TENSORS6" | "GLOBAL_IDS" | "PEDIGREE_IDS" => {
                let args = self.args();
                let comps = match kw {
                    "VECTORS" | "NORMALS" => 3,
                    "TENSORS" => 9,
                    "TENSORS6" => 6,
                    _ => 1,
                };
                let ty = self.scalar(&args, 1, kw)?;
                self.attribute(args.first().copied(), comps, ty, kw, 1.0)
            }
            "TEXTURE_COORDINATES" => {
                let args = self.args();
                let comps: usize = self.arg(&args, 1, kw, "a dimension")?;
                let ty = self.scalar(&args, 2, kw)?;
                self.attribute(args.first().copied(), comps, ty, kw, 1.0)
            }
            "LOOKUP_TABLE" => {
                let args = self.args();
                let size: usize = self.arg(&args, 1, kw, "a table size")?;
                let n = size.checked_mul(4).ok_or_else(|| self.c.error("LOOKUP_TABLE: size too large"))?;
                let ty = if self.binary { Scalar::U8 } else { Scalar::F32 };
                self.values(n, ty, "LOOKUP_TABLE").map(|_| ())
            }
            "FIELD" => self.field(),
            "METADATA" => {
                self.c.rest_of_line();
                while !self.c.at_end() && !self.c.rest_of_line().trim().is_empty() {}
                Ok(())
            }
            other => Err(self.c.error(format!(
                "unknown keyword '{other}', expected POINTS, VERTICES, LINES, POLYGONS, TRIANGLE_STRIPS, \
                 POINT_DATA, CELL_DATA, SCALARS, VECTORS, NORMALS, FIELD, ..."
            ))),
        }
    }

    fn points(&mut self) -> Result<(), MeshError> {
        let args = self.args();
        let n: usize = self.arg(&args, 0, "POINTS", "a point count")?;
        let ty = self.scalar(&args, 1, "POINTS")?;
        let n3 = n.checked_mul(3).ok_or_else(|| self.c.error("POINTS: count too large"))?;
        let v = self.values(n3, ty, "POINTS")?;
        self.vertices = Some(v.chunks_exact(3).map(|p| Point3::new(p[0], p[1], p[2])).collect());
        Ok(())
    }

    fn cells(&mut self, slot: usize, kw: &str) -> Result<(), MeshError> {
        let args = self.args();
        let a: usize = self.arg(&args, 0, kw, "a cell count")?;
        let b: usize = self.arg(&args, 1, kw, "a size")?;
        let lists = if self.version_major >= 5 { self.cells_offsets(a, b, kw)? } else { self.cells_legacy(a, b, kw)? };
        match slot {
            0 | 1 => self.sections.counts[slot] = lists.len(),
            2 => self.sections.polys = lists,
            3 => self.sections.strips = lists,
            _ => self.sections.grid_cells = lists,
        }
        Ok(())
    }

    /// `n size` then `size` ints: for each cell its vertex count then the vertices.
    fn cells_legacy(&mut self, n: usize, size: usize, kw: &str) -> Result<Vec<Vec<u32>>, MeshError> {
        let raw = self.values(size, Scalar::I32, kw)?;
        let mut lists = Vec::new();
        let mut i = 0;
        while i < raw.len() {
            let k = to_index(raw[i])
                .ok_or_else(|| self.c.error(format!("{kw}: cell {} has vertex count {}", lists.len(), raw[i])))?
                as usize;
            if i + 1 + k > raw.len() {
                return Err(self.c.error(format!(
                    "{kw}: cell {} needs {k} vertices but the section holds only {} more values (size {size})",
                    lists.len(),
                    raw.len() - i - 1
                )));
            }
            lists.push(self.indices(&raw[i + 1..i + 1 + k], kw)?);
            i += 1 + k;
        }
        if lists.len() != n {
            return Err(self.c.error(format!("{kw}: header says {n} cells, the data hold {}", lists.len())));
        }
        Ok(lists)
    }

    /// VTK 5: `n_offsets n_conn`, then `OFFSETS type` and `CONNECTIVITY type` arrays.
    fn cells_offsets(&mut self, n_offsets: usize, n_conn: usize, kw: &str) -> Result<Vec<Vec<u32>>, MeshError> {
        let block = |r: &mut Self, name: &str, n: usize| -> Result<Vec<f64>, MeshError> {
            let t = r.c.expect_token(name)?;
            if !t.eq_ignore_ascii_case(name) {
                return Err(r.c.error(format!("{kw}: expected {name}, found '{t}'")));
            }
            let args = r.args();
            let ty = r.scalar(&args, 0, name)?;
            r.values(n, ty, name)
        };
        let offsets = block(self, "OFFSETS", n_offsets)?;
        let conn = block(self, "CONNECTIVITY", n_conn)?;
        let mut lists = Vec::new();
        for w in offsets.windows(2) {
            let (s, e) = (to_index(w[0]), to_index(w[1]));
            match (s, e) {
                (Some(s), Some(e)) if s <= e && e as usize <= conn.len() => {
                    lists.push(self.indices(&conn[s as usize..e as usize], kw)?)
                }
                _ => {
                    return Err(self.c.error(format!(
                        "{kw}: offsets {} .. {} are not within 0..={}",
                        w[0],
                        w[1],
                        conn.len()
                    )))
                }
            }
        }
        Ok(lists)
    }

    fn indices(&self, raw: &[f64], kw: &str) -> Result<Vec<u32>, MeshError> {
        raw.iter()
            .map(|&v| to_index(v).ok_or_else(|| self.c.error(format!("{kw}: vertex index {v} is not a valid index"))))
            .collect()
    }

    fn scalars(&mut self) -> Result<(), MeshError> {
        let args = self.args();
        let ty = self.scalar(&args, 1, "SCALARS")?;
        let comps = if args.len() > 2 { self.arg(&args, 2, "SCALARS", "a component count")? } else { 1 };
        if self.c.peek_keyword("LOOKUP_TABLE") {
            self.c.rest_of_line();
        }
        self.attribute(args.first().copied(), comps, ty, "SCALARS", 1.0)
    }

    fn items(&self) -> Option<usize> {
        match self.target {
            Target::Dataset => None,
            Target::Points(n) | Target::Cells(n) => Some(n),
        }
    }

    fn attribute(
        &mut self,
        name: Option<&str>,
        comps: usize,
        ty: Scalar,
        kw: &str,
        scale: f64,
    ) -> Result<(), MeshError> {
        let name = name.ok_or_else(|| self.c.error(format!("{kw}: missing the array name")))?;
        let n = self.items().ok_or_else(|| self.c.error(format!("{kw} before POINT_DATA or CELL_DATA")))?;
        if comps == 0 {
            return Err(self.c.error(format!("{kw} '{name}': zero components")));
        }
        let total = n.checked_mul(comps).ok_or_else(|| self.c.error(format!("{kw}: count too large")))?;
        let values = self.values(total, ty, &format!("{kw} '{name}'"))?;
        self.push_array(DataArray::new(decode_name(name), comps, values.into_iter().map(|v| v * scale).collect()));
        Ok(())
    }

    fn push_array(&mut self, a: DataArray) {
        match self.target {
            Target::Points(_) => self.point_arrays.push(a),
            Target::Cells(_) => self.cell_arrays.push(a),
            Target::Dataset => {}
        }
    }

    /// `FIELD name k`, then per array `name comps tuples type` and its values. At dataset
    /// level (before POINT_DATA/CELL_DATA) the arrays are read and dropped.
    fn field(&mut self) -> Result<(), MeshError> {
        let args = self.args();
        let k: usize = self.arg(&args, 1, "FIELD", "an array count")?;
        for _ in 0..k {
            let name = self.c.expect_token("a FIELD array name")?;
            if name == "NULL_ARRAY" {
                continue;
            }
            let args = self.args();
            let comps: usize = self.arg(&args, 0, "FIELD array", "a component count")?;
            let tuples: usize = self.arg(&args, 1, "FIELD array", "a tuple count")?;
            let ty = self.scalar(&args, 2, "FIELD array")?;
            if let Some(n) = self.items() {
                if tuples != n {
                    return Err(self.c.error(format!("FIELD array '{name}' has {tuples} tuples, expected {n}")));
                }
            }
            if comps == 0 {
                return Err(self.c.error(format!("FIELD array '{name}': zero components")));
            }
            let total = tuples.checked_mul(comps).ok_or_else(|| self.c.error("FIELD array: count too large"))?;
            let values = self.values(total, ty, &format!("FIELD array '{name}'"))?;
            self.push_array(DataArray::new(decode_name(name), comps, values));
        }
        Ok(())
    }

    fn finish(self, path: &Path) -> Result<TriMesh, MeshError> {
        let vertices = self.vertices.ok_or_else(|| super::file_error(path, "VTK: no POINTS section"))?;
        let (faces, total) =
            if self.unstructured { grid_faces(self.sections, path)? } else { poly_faces(self.sections) };
        let mut raw = RawMesh { vertices, point_arrays: self.point_arrays, ..RawMesh::default() };
        for a in self.cell_arrays {
            if a.values.len() != total * a.components {
                return Err(super::file_error(
                    path,
                    format!("VTK: cell array '{}' has {} tuples, but the file has {total} cells", a.name, a.items()),
                ));
            }
            let mut values = Vec::with_capacity(faces.len() * a.components);
            for &(_, _, cell) in &faces {
                values.extend_from_slice(&a.values[cell * a.components..(cell + 1) * a.components]);
            }
            raw.cell_arrays.push(DataArray::new(a.name, a.components, values));
        }
        for (kind, ids, _) in faces {
            raw.push_face(kind, ids);
        }
        raw.into_trimesh(path, "VTK")
    }
}

/// A face to keep: how to triangulate, its vertices, its VTK cell id.
type Face = (FaceKind, Vec<u32>, usize);

fn poly_faces(s: Sections) -> (Vec<Face>, usize) {
    let skip = s.counts[0] + s.counts[1];
    let npolys = s.polys.len();
    let total = skip + npolys + s.strips.len();
    let polys = s.polys.into_iter().enumerate().map(|(i, p)| (FaceKind::Polygon, p, skip + i));
    let strips = s.strips.into_iter().enumerate().map(|(i, p)| (FaceKind::Strip, p, skip + npolys + i));
    (polys.chain(strips).collect(), total)
}

/// Surface cells of an unstructured grid by VTK cell type.
fn grid_faces(s: Sections, path: &Path) -> Result<(Vec<Face>, usize), MeshError> {
    let types = s.grid_types.ok_or_else(|| super::file_error(path, "VTK: UNSTRUCTURED_GRID without CELL_TYPES"))?;
    if types.len() != s.grid_cells.len() {
        return Err(super::file_error(
            path,
            format!("VTK: {} CELL_TYPES for {} CELLS", types.len(), s.grid_cells.len()),
        ));
    }
    let total = types.len();
    let mut faces = Vec::new();
    for (i, (ids, &ty)) in s.grid_cells.into_iter().zip(&types).enumerate() {
        match ty as i64 {
            1..=4 => {}
            5 | 7 | 9 => faces.push((FaceKind::Polygon, ids, i)),
            6 => faces.push((FaceKind::Strip, ids, i)),
            8 if ids.len() == 4 => faces.push((FaceKind::Polygon, vec![ids[0], ids[1], ids[3], ids[2]], i)),
            other => {
                return Err(super::file_error(
                    path,
                    format!("VTK: cell {i} has VTK type {other}; a surface mesh needs triangles, quads or polygons"),
                ))
            }
        }
    }
    Ok((faces, total))
}

/// VTK legacy names encode spaces and other unsafe bytes as %XX.
fn decode_name(name: &str) -> String {
    let b = name.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = |c: u8| (c as char).to_digit(16);
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The inverse of [`decode_name`] for writers.
pub(crate) fn encode_name(name: &str) -> String {
    let mut out = String::new();
    for &b in name.as_bytes() {
        if b <= b' ' || b == b'%' || b >= 0x7f {
            out.push_str(&format!("%{b:02X}"));
        } else {
            out.push(b as char);
        }
    }
    if out.is_empty() {
        out.push_str("unnamed");
    }
    out
}
