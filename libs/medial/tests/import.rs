//! Importing a medial surface made elsewhere: the phantom's true open mid-surface as VTK
//! and as a triangle-soup STL is cleaned, remeshed and tagged like an extracted one.

mod common;

use std::io::Write;
use std::sync::OnceLock;

use common::*;
use vt_case::Modality;
use vt_medial::{import_medial_surface, MedialParams};
use vt_phantom::{Age, ValveType};

fn case() -> &'static PhantomCase {
    static CASE: OnceLock<PhantomCase> = OnceLock::new();
    CASE.get_or_init(|| make_case(ValveType::Tav, Age::Adult, Modality::Ct))
}

/// ASCII STL of a mesh with the orientation reversed (every triangle its own vertices).
fn write_reversed_stl(mesh: &vt_mesh::TriMesh, path: &std::path::Path) {
    let mut f = std::fs::File::create(path).unwrap();
    writeln!(f, "solid medial").unwrap();
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t);
        writeln!(f, "facet normal 0 0 0\nouter loop").unwrap();
        for p in [a, c, b] {
            writeln!(f, "vertex {} {} {}", p.x, p.y, p.z).unwrap();
        }
        writeln!(f, "endloop\nendfacet").unwrap();
    }
    writeln!(f, "endsolid medial").unwrap();
}

#[test]
fn imported_surfaces_are_remeshed_and_tagged() {
    let case = case();
    let params = MedialParams::default();
    let stl = case.dir.path().join("medial.stl");
    write_reversed_stl(&case.truth, &stl);
    let vtk = case.dir.path().join("truth/open_midsurface.vtk");
    for path in [vtk, stl] {
        let medial =
            import_medial_surface(&path, &case.seg, &case.labels, case.thickness, &params, &vt_observe::Silent)
                .unwrap();
        let report = evaluate(&medial.mesh, &case.truth, &case.seg, case.thickness, params.edge_mm);
        eprintln!("{}: {report:?}", path.display());
        let failures = report.failures(case.labels.len());
        assert!(failures.is_empty(), "{}: {failures:?}", path.display());
    }
}
