//! Mesh files: the .obj reader (every reader ends in `TriMesh::validate`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = vt_mesh::read_mesh_bytes(data, "fuzz.obj") {
        mesh.validate().expect("a mesh that was read is valid");
    }
});
