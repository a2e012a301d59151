//! Reader of VTK XML PolyData (.vtp) as VTK and ParaView write it: DataArrays inline
//! (ascii or base64 binary) or appended (raw or base64), uncompressed or zlib-compressed,
//! UInt32 or UInt64 headers, either byte order. LZ4/LZMA compression is rejected.
//! Every size read from a header is checked against the bytes present before use.

use std::path::Path;

use nalgebra::Point3;
use quick_xml::events::{BytesStart, Event};

use super::assemble::{FaceKind, RawMesh};
use super::cursor::parse_number;
use super::file_error;
use super::values::{to_index, Scalar};
use super::vtp_binary::{decode_appended, decode_binary, split_appended};
use crate::{DataArray, MeshError, TriMesh};

/// A minimal element tree; DataArray text can be large, everything else is small.
#[derive(Debug, Default)]
pub(super) struct Node {
    name: String,
    attrs: Vec<(String, String)>,
    pub text: String,
    children: Vec<Node>,
    pub line: usize,
}

impl Node {
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    fn child(&self, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == name)
    }

    fn arrays(&self) -> impl Iterator<Item = &Node> {
        self.children.iter().filter(|c| c.name == "DataArray")
    }
}

pub(super) struct Ctx<'a> {
    pub path: &'a Path,
    pub big_endian: bool,
    pub header: Scalar,
    /// The `compressor` attribute of the root, if any (only zlib can be read).
    pub compressor: Option<String>,
    pub appended: Option<Appended<'a>>,
}

/// The bytes after the `_` of `<AppendedData>`, up to its closing tag.
pub(super) struct Appended<'a> {
    pub base64: bool,
    pub data: &'a [u8],
}

impl Ctx<'_> {
    pub fn err(&self, line: usize, msg: impl AsRef<str>) -> MeshError {
        file_error(self.path, format!("VTP line {line}: {}", msg.as_ref()))
    }
}

pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<TriMesh, MeshError> {
    let (xml, appended) = split_appended(bytes, path)?;
    let text = std::str::from_utf8(xml).map_err(|e| file_error(path, format!("VTP: not UTF-8 text ({e})")))?;
    let root = parse_tree(text, path, appended.is_some())?;
    if root.name != "VTKFile" || root.attr("type") != Some("PolyData") {
        return Err(file_error(
            path,
            format!("VTP: root is <{} type={:?}>, expected <VTKFile type=\"PolyData\">", root.name, root.attr("type")),
        ));
    }
    let ctx = Ctx {
        path,
        big_endian: root.attr("byte_order") == Some("BigEndian"),
        header: match root.attr("header_type").unwrap_or("UInt32") {
            "UInt32" => Scalar::U32,
            "UInt64" => Scalar::U64,
            other => return Err(file_error(path, format!("VTP: header_type '{other}', expected UInt32 or UInt64"))),
        },
        compressor: root.attr("compressor").map(str::to_string),
        appended,
    };
    let poly = root.child("PolyData").ok_or_else(|| ctx.err(root.line, "no <PolyData> element"))?;
    let pieces: Vec<&Node> = poly.children.iter().filter(|c| c.name == "Piece").collect();
    if pieces.len() != 1 {
        return Err(ctx.err(poly.line, format!("{} <Piece> elements, expected exactly 1", pieces.len())));
    }
    read_piece(&ctx, pieces[0])?.into_trimesh(path, "VTP")
}

fn count(ctx: &Ctx, piece: &Node, key: &str) -> Result<usize, MeshError> {
    match piece.attr(key) {
        None => Ok(0),
        Some(v) => v.trim().parse().map_err(|_| ctx.err(piece.line, format!("{key}=\"{v}\", expected a count"))),
    }
}

fn read_piece(ctx: &Ctx, piece: &Node) -> Result<RawMesh, MeshError> {
    let np = count(ctx, piece, "NumberOfPoints")?;
    let nverts = count(ctx, piece, "NumberOfVerts")?;
    let nlines = count(ctx, piece, "NumberOfLines")?;
    let npolys = count(ctx, piece, "NumberOfPolys")?;
    let nstrips = count(ctx, piece, "NumberOfStrips")?;
    let points = piece.child("Points").ok_or_else(|| ctx.err(piece.line, "no <Points> element"))?;
    let pa = points.arrays().next().ok_or_else(|| ctx.err(points.line, "<Points> has no DataArray"))?;
    let (comps, coords) = read_array(ctx, pa)?;
    if comps != 3 || coords.len() != np.saturating_mul(3) {
        return Err(
            ctx.err(pa.line, format!("points: {} values in {comps} components, expected {np} × 3", coords.len()))
        );
    }
    let mut raw = RawMesh {
        vertices: coords.chunks_exact(3).map(|p| Point3::new(p[0], p[1], p[2])).collect(),
        ..RawMesh::default()
    };
    for (section, kind, n) in [("Polys", FaceKind::Polygon, npolys), ("Strips", FaceKind::Strip, nstrips)] {
        if n == 0 {
            continue;
        }
        let node = piece
            .child(section)
            .ok_or_else(|| ctx.err(piece.line, format!("{n} {section} but no <{section}> element")))?;
        for cell in read_cells(ctx, node, n)? {
            raw.push_face(kind, cell);
        }
    }
    let ncells = nverts.saturating_add(nlines).saturating_add(npolys).saturating_add(nstrips);
    for (node_name, items, is_cell) in [("PointData", np, false), ("CellData", ncells, true)] {
        let Some(node) = piece.child(node_name) else { continue };
        for a in node.arrays() {
            let name = a.attr("Name").unwrap_or("unnamed").to_string();
            let (comps, values) = read_array(ctx, a)?;
            if values.len() != items.saturating_mul(comps) {
                return Err(ctx.err(
                    a.line,
                    format!("{node_name} '{name}': {} values, expected {items} × {comps}", values.len()),
                ));
            }
            if is_cell {
                // Cells are numbered verts, lines, polys, strips; keep polys and strips.
                let skip = (nverts + nlines) * comps;
                raw.cell_arrays.push(DataArray::new(name, comps, values[skip..].to_vec()));
            } else {
                raw.point_arrays.push(DataArray::new(name, comps, values));
            }
        }
    }
    Ok(raw)
}

fn read_cells(ctx: &Ctx, node: &Node, n: usize) -> Result<Vec<Vec<u32>>, MeshError> {
    let find = |name: &str| {
        node.arrays()
            .find(|a| a.attr("Name") == Some(name))
            .ok_or_else(|| ctx.err(node.line, format!("<{}> has no DataArray Name=\"{name}\"", node.name)))
    };
    let (conn_node, off_node) = (find("connectivity")?, find("offsets")?);
    let (_, conn) = read_array(ctx, conn_node)?;
    let (_, offsets) = read_array(ctx, off_node)?;
    if offsets.len() != n {
        return Err(ctx.err(off_node.line, format!("{} offsets, expected {n}", offsets.len())));
    }
    let mut cells = Vec::with_capacity(n);
    let mut start = 0usize;
    for (i, &o) in offsets.iter().enumerate() {
        let end = to_index(o).map(|e| e as usize).filter(|&e| e >= start && e <= conn.len()).ok_or_else(|| {
            ctx.err(off_node.line, format!("offset {i} is {o}, expected a value in {start}..={}", conn.len()))
        })?;
        let ids: Result<Vec<u32>, MeshError> = conn[start..end]
            .iter()
            .map(|&v| {
                to_index(v).ok_or_else(|| ctx.err(conn_node.line, format!("connectivity value {v} is not an index")))
            })
            .collect();
        cells.push(ids?);
        start = end;
    }
    Ok(cells)
}

/// (components, values) of one DataArray.
fn read_array(ctx: &Ctx, a: &Node) -> Result<(usize, Vec<f64>), MeshError> {
    let ty_name = a.attr("type").unwrap_or("");
    let ty = Scalar::from_vtk_xml(ty_name)
        .ok_or_else(|| ctx.err(a.line, format!("DataArray type '{ty_name}' is not supported")))?;
    let comps: usize = match a.attr("NumberOfComponents") {
        None => 1,
        Some(c) => c
            .trim()
            .parse()
            .ok()
            .filter(|&c| c > 0)
            .ok_or_else(|| ctx.err(a.line, format!("NumberOfComponents=\"{c}\"")))?,
    };
    let values = match a.attr("format").unwrap_or("ascii") {
        "ascii" => a
            .text
            .split_ascii_whitespace()
            .enumerate()
            .map(|(i, t)| {
                parse_number(t, ty).ok_or_else(|| ctx.err(a.line, format!("value {i} is '{t}', expected a number")))
            })
            .collect::<Result<Vec<f64>, MeshError>>()?,
        "binary" => decode_binary(ctx, a, ty)?,
        "appended" => decode_appended(ctx, a, ty)?,
        other => return Err(ctx.err(a.line, format!("DataArray format '{other}', expected ascii or binary"))),
    };
    Ok((comps, values))
}

fn line_of(text: &str, offset: usize) -> usize {
    1 + text.as_bytes()[..offset.min(text.len())].iter().filter(|&&b| b == b'\n').count()
}

fn element(text: &str, e: &BytesStart, offset: usize, path: &Path) -> Result<Node, MeshError> {
    let line = line_of(text, offset);
    let mut attrs = Vec::new();
    for attr in e.attributes() {
        let attr = attr.map_err(|err| file_error(path, format!("VTP line {line}: bad attribute: {err}")))?;
        let key = String::from_utf8_lossy(attr.key.as_ref()).into_owned();
        let value = attr.unescape_value().map_err(|err| file_error(path, format!("VTP line {line}: {err}")))?;
        attrs.push((key, value.into_owned()));
    }
    Ok(Node { name: String::from_utf8_lossy(e.name().as_ref()).into_owned(), attrs, line, ..Node::default() })
}

/// The element tree; `open_ok` accepts elements left open at the end (the XML part of
/// a file with appended data stops inside <VTKFile>).
fn parse_tree(text: &str, path: &Path, open_ok: bool) -> Result<Node, MeshError> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<Node> = vec![Node::default()];
    loop {
        let offset = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| {
            file_error(path, format!("VTP line {}: XML error: {e}", line_of(text, reader.buffer_position() as usize)))
        })?;
        match event {
            Event::Start(e) => stack.push(element(text, &e, offset, path)?),
            Event::Empty(e) => {
                let node = element(text, &e, offset, path)?;
                if let Some(top) = stack.last_mut() {
                    top.children.push(node);
                }
            }
            Event::Text(t) => {
                let s =
                    t.unescape().map_err(|e| file_error(path, format!("VTP line {}: {e}", line_of(text, offset))))?;
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(&s);
                }
            }
            Event::CData(t) => {
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(&String::from_utf8_lossy(&t));
                }
            }
            Event::End(_) => {
                if stack.len() < 2 {
                    return Err(file_error(path, format!("VTP line {}: unmatched closing tag", line_of(text, offset))));
                }
                if let Some(node) = stack.pop() {
                    if let Some(top) = stack.last_mut() {
                        top.children.push(node);
                    }
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if stack.len() != 1 && !open_ok {
        return Err(file_error(path, "VTP: file ends inside an element (truncated?)"));
    }
    while stack.len() > 1 {
        if let Some(node) = stack.pop() {
            if let Some(top) = stack.last_mut() {
                top.children.push(node);
            }
        }
    }
    stack.pop().and_then(|doc| doc.children.into_iter().next()).ok_or_else(|| file_error(path, "VTP: no root element"))
}
