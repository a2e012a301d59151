//! Mesh files. Readers for VTK legacy (.vtk, ASCII and BINARY, versions ≤ 4.2 and 5.x),
//! VTK XML PolyData (.vtp, ascii and inline base64 binary), PLY (ascii and binary, own
//! parser), STL (ascii and binary, via stl_io) and OBJ (via tobj); writers for .vtk and .vtp.
//!
//! Reserved arrays: the cell array `leaflet` (integer label; 1 when absent) and the point
//! array `boundary` (0 interior, 1 attached, 2 free edge; interior when absent) become
//! [`TriMesh::leaflet`] and [`TriMesh::boundary`]; every other array is kept in
//! `point_data` / `cell_data`. Polygons are triangulated as fans, triangle strips into
//! their triangles (cell arrays repeat per triangle); vertices and lines are ignored.

mod assemble;
mod cursor;
mod obj;
mod ply;
mod stl;
mod values;
mod vtk_read;
mod vtk_write;
mod vtp_binary;
mod vtp_read;
mod vtp_write;

use std::path::Path;

use crate::{MeshError, TriMesh};

/// Output encodings of [`write_mesh`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// VTK legacy 4.2 PolyData, ASCII; floats in shortest round-trip form (bit-exact).
    VtkAscii,
    /// VTK legacy 4.2 PolyData, BINARY (big-endian, as VTK requires).
    VtkBinary,
    /// VTK legacy 4.2 UNSTRUCTURED_GRID of triangles, ASCII: for meshio, which reads
    /// no legacy POLYDATA (ParaView reads both).
    VtkGridAscii,
    /// As [`MeshFormat::VtkGridAscii`], BINARY.
    VtkGridBinary,
    /// VTK XML PolyData with every DataArray as inline ascii.
    VtpAscii,
    /// VTK XML PolyData with inline base64 binary DataArrays: one base64 stream per
    /// array holding a UInt64 little-endian byte count followed by the little-endian data
    /// (`header_type="UInt64"`, no compression), as VTK writes it.
    VtpBinary,
}

/// Reads a mesh, choosing the format by extension: .vtk .vtp .ply .stl .obj (any case).
pub fn read_mesh(path: impl AsRef<Path>) -> Result<TriMesh, MeshError> {
    let path = path.as_ref();
    if !["vtk", "vtp", "ply", "stl", "obj"].contains(&extension(path).as_str()) {
        // The unknown-extension error, before touching the file.
        return read_mesh_bytes(&[], path);
    }
    let bytes = std::fs::read(path).map_err(|source| MeshError::Io { path: path.to_path_buf(), source })?;
    read_mesh_bytes(&bytes, path)
}

/// [`read_mesh`] of a file held in memory: the format is chosen by the extension of `name`,
/// which is also what error messages name.
pub fn read_mesh_bytes(bytes: &[u8], name: impl AsRef<Path>) -> Result<TriMesh, MeshError> {
    let path = name.as_ref();
    let ext = extension(path);
    let parse: fn(&[u8], &Path) -> Result<TriMesh, MeshError> = match ext.as_str() {
        "vtk" => vtk_read::parse,
        "vtp" => vtp_read::parse,
        "ply" => ply::parse,
        "stl" => stl::parse,
        "obj" => obj::parse,
        _ => {
            return Err(file_error(
                path,
                format!("unknown mesh extension '.{ext}', expected .vtk, .vtp, .ply, .stl or .obj"),
            ))
        }
    };
    parse(bytes, path)
}

/// Writes `mesh` in `format` atomically (vt-atomic-file: temporary file, then rename).
pub fn write_mesh(path: impl AsRef<Path>, mesh: &TriMesh, format: MeshFormat) -> Result<(), MeshError> {
    let path = path.as_ref();
    mesh.validate()?;
    let bytes = match format {
        MeshFormat::VtkAscii => vtk_write::serialise(mesh, false, false),
        MeshFormat::VtkBinary => vtk_write::serialise(mesh, true, false),
        MeshFormat::VtkGridAscii => vtk_write::serialise(mesh, false, true),
        MeshFormat::VtkGridBinary => vtk_write::serialise(mesh, true, true),
        MeshFormat::VtpAscii => vtp_write::serialise(mesh, false),
        MeshFormat::VtpBinary => vtp_write::serialise(mesh, true),
    };
    write_atomic(path, &bytes)
}

/// Writes by extension: .vtk as [`MeshFormat::VtkBinary`], .vtp as [`MeshFormat::VtpBinary`].
pub fn write_mesh_auto(path: impl AsRef<Path>, mesh: &TriMesh) -> Result<(), MeshError> {
    let path = path.as_ref();
    match extension(path).as_str() {
        "vtk" => write_mesh(path, mesh, MeshFormat::VtkBinary),
        "vtp" => write_mesh(path, mesh, MeshFormat::VtpBinary),
        other => Err(file_error(path, format!("cannot write meshes as '.{other}', expected .vtk or .vtp"))),
    }
}

fn extension(path: &Path) -> String {
    path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
}

pub(crate) fn file_error(path: &Path, message: impl Into<String>) -> MeshError {
    MeshError::File { path: path.to_path_buf(), message: message.into() }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), MeshError> {
    vt_atomic_file::write_bytes(path, bytes).map_err(|source| MeshError::Io { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod fuzz_regressions;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_vtk;
