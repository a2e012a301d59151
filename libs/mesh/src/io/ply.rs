//! PLY reader (ascii, binary_little_endian, binary_big_endian), written here rather than
//! using ply-rs 0.1: that crate panics on some malformed headers (an `unwrap` on the
//! element count in its grammar, a `panic!` in its ascii reader), which a library that
//! must never panic on bad input cannot accept; the format is small enough to parse here.
//!
//! The `vertex` element gives points (x, y, z; its other scalar properties become point
//! arrays), the `face` element polygons (`vertex_indices` or `vertex_index`; its other
//! scalar properties become cell arrays). Other elements and list properties are skipped.

use std::path::Path;

use nalgebra::Point3;

use super::assemble::{FaceKind, RawMesh};
use super::cursor::Cursor;
use super::file_error;
use super::values::{to_index, Scalar};
use crate::{DataArray, MeshError, TriMesh};

#[derive(Debug, Clone, Copy)]
enum PropKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<(String, PropKind)>,
}

#[derive(Clone, Copy, PartialEq)]
enum Encoding {
    Ascii,
    Binary { big_endian: bool },
}

pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<TriMesh, MeshError> {
    let mut c = Cursor::new(bytes, path, "PLY");
    let (encoding, elements) = header(&mut c)?;
    let mut raw = RawMesh::default();
    let mut have_vertices = false;
    for e in &elements {
        match e.name.as_str() {
            "vertex" => {
                read_vertices(&mut c, e, encoding, &mut raw)?;
                have_vertices = true;
            }
            "face" => read_faces(&mut c, e, encoding, &mut raw)?,
            // An element without properties holds no bytes: its count bounds nothing, and
            // looping over a forged count of 10^13 empty items never ends (found by fuzzing).
            _ if e.props.is_empty() => {}
            _ => {
                for _ in 0..e.count {
                    for (name, kind) in &e.props {
                        read_prop(&mut c, *kind, encoding, &format!("{} '{name}'", e.name))?;
                    }
                }
            }
        }
    }
    if !have_vertices {
        return Err(file_error(path, "PLY: no 'vertex' element"));
    }
    raw.into_trimesh(path, "PLY")
}

fn header(c: &mut Cursor) -> Result<(Encoding, Vec<Element>), MeshError> {
    if c.rest_of_line().trim() != "ply" {
        return Err(c.error("expected the magic line 'ply'"));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if c.at_end() {
            return Err(c.error("file ends before 'end_header'"));
        }
        let line = c.rest_of_line();
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            [] => {}
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Binary { big_endian: false },
                    "binary_big_endian" => Encoding::Binary { big_endian: true },
                    other => return Err(c.error(format!("unknown PLY format '{other}'"))),
                })
            }
            ["element", name, count] => {
                let count =
                    count.parse().map_err(|_| c.error(format!("element '{name}' count '{count}' is not a count")))?;
                elements.push(Element { name: name.to_string(), count, props: Vec::new() });
            }
            ["property", "list", ct, it, name] => {
                let kind = PropKind::List { count: ply_type(c, ct)?, item: ply_type(c, it)? };
                add_prop(c, &mut elements, name, kind)?;
            }
            ["property", ty, name] => {
                let kind = PropKind::Scalar(ply_type(c, ty)?);
                add_prop(c, &mut elements, name, kind)?;
            }
            ["end_header"] => break,
            _ => return Err(c.error(format!("unexpected header line '{line}'"))),
        }
    }
    let encoding = encoding.ok_or_else(|| c.error("no 'format' line in the header"))?;
    check_counts(c, &elements, encoding)?;
    Ok((encoding, elements))
}

fn ply_type(c: &Cursor, name: &str) -> Result<Scalar, MeshError> {
    Scalar::from_ply(name).ok_or_else(|| c.error(format!("unknown PLY property type '{name}'")))
}

fn add_prop(c: &Cursor, elements: &mut [Element], name: &str, kind: PropKind) -> Result<(), MeshError> {
    let e = elements.last_mut().ok_or_else(|| c.error(format!("property '{name}' before any element")))?;
    e.props.push((name.to_string(), kind));
    Ok(())
}

/// Every item needs at least one byte per property (binary) or two (text): a count that
/// cannot fit in the bytes left is rejected before anything is allocated.
fn check_counts(c: &Cursor, elements: &[Element], encoding: Encoding) -> Result<(), MeshError> {
    let mut needed = 0usize;
    for e in elements {
        let per_item: usize = e
            .props
            .iter()
            .map(|(_, k)| match (k, encoding) {
                (_, Encoding::Ascii) => 2,
                (PropKind::Scalar(s), _) => s.size(),
                (PropKind::List { count, .. }, _) => count.size(),
            })
            .sum();
        needed = needed.saturating_add(e.count.saturating_mul(per_item));
    }
    if needed > c.remaining() + 1 {
        return Err(c.error(format!(
            "header promises at least {needed} bytes of data, the file has {} (truncated?)",
            c.remaining()
        )));
    }
    Ok(())
}

fn read_prop(c: &mut Cursor, kind: PropKind, enc: Encoding, what: &str) -> Result<Vec<f64>, MeshError> {
    let (binary, big) = match enc {
        Encoding::Ascii => (false, false),
        Encoding::Binary { big_endian } => (true, big_endian),
    };
    match kind {
        PropKind::Scalar(s) => c.values(1, s, binary, big, what),
        PropKind::List { count, item } => {
            let n = if binary { c.binary_value(count, big, what)? } else { c.values(1, count, false, false, what)?[0] };
            let n = to_index(n).ok_or_else(|| c.error(format!("{what}: list length {n} is not a count")))? as usize;
            c.values(n, item, binary, big, what)
        }
    }
}

fn read_vertices(c: &mut Cursor, e: &Element, enc: Encoding, raw: &mut RawMesh) -> Result<(), MeshError> {
    let find = |axis: &str| e.props.iter().position(|(n, k)| n == axis && matches!(k, PropKind::Scalar(_)));
    let (Some(ix), Some(iy), Some(iz)) = (find("x"), find("y"), find("z")) else {
        return Err(c.error("the vertex element lacks scalar properties x, y and z"));
    };
    let extra: Vec<usize> = (0..e.props.len())
        .filter(|&i| i != ix && i != iy && i != iz && matches!(e.props[i].1, PropKind::Scalar(_)))
        .collect();
    let mut arrays: Vec<Vec<f64>> = vec![Vec::new(); extra.len()];
    let mut values = vec![0.0; e.props.len()];
    for v in 0..e.count {
        for (i, (name, kind)) in e.props.iter().enumerate() {
            let got = read_prop(c, *kind, enc, &format!("vertex {v} '{name}'"))?;
            values[i] = got.first().copied().unwrap_or(0.0);
        }
        raw.vertices.push(Point3::new(values[ix], values[iy], values[iz]));
        for (slot, &i) in arrays.iter_mut().zip(&extra) {
            slot.push(values[i]);
        }
    }
    for (values, &i) in arrays.into_iter().zip(&extra) {
        raw.point_arrays.push(DataArray::new(e.props[i].0.clone(), 1, values));
    }
    Ok(())
}

fn read_faces(c: &mut Cursor, e: &Element, enc: Encoding, raw: &mut RawMesh) -> Result<(), MeshError> {
    let list = e
        .props
        .iter()
        .position(|(n, k)| (n == "vertex_indices" || n == "vertex_index") && matches!(k, PropKind::List { .. }))
        .ok_or_else(|| c.error("the face element lacks a list property vertex_indices"))?;
    let extra: Vec<usize> = (0..e.props.len()).filter(|&i| matches!(e.props[i].1, PropKind::Scalar(_))).collect();
    let mut arrays: Vec<Vec<f64>> = vec![Vec::new(); extra.len()];
    for f in 0..e.count {
        for (i, (name, kind)) in e.props.iter().enumerate() {
            let got = read_prop(c, *kind, enc, &format!("face {f} '{name}'"))?;
            if i == list {
                let ids: Result<Vec<u32>, MeshError> = got
                    .iter()
                    .map(|&v| to_index(v).ok_or_else(|| c.error(format!("face {f}: vertex index {v} is not an index"))))
                    .collect();
                raw.push_face(FaceKind::Polygon, ids?);
            } else if let Some(slot) = extra.iter().position(|&x| x == i) {
                arrays[slot].push(got.first().copied().unwrap_or(0.0));
            }
        }
    }
    for (values, &i) in arrays.into_iter().zip(&extra) {
        raw.cell_arrays.push(DataArray::new(e.props[i].0.clone(), 1, values));
    }
    Ok(())
}
