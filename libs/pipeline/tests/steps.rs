//! Single steps on a phantom: the imported medial surface, the annulus motion.

mod common;

use common::*;
use vt_case::Modality;
use vt_mesh::BoundaryTag;
use vt_phantom::{Age, ValveType};
use vt_pipeline::{medial_surface, mesh_msd, read_inputs, read_truth};

#[test]
fn a_medial_surface_given_in_the_manifest_is_imported_and_tagged() {
    let (_dir, case) = make_case(ValveType::Tav, Age::Adult, Modality::Tee, 1);
    let mut manifest = case.manifest.clone();
    manifest.medial_surface = Some("truth/open_midsurface.vtk".into());
    let case = vt_case::Case::new(&case.manifest_path, manifest).unwrap();
    let params = test_params();
    let inputs = read_inputs(&case, &params).unwrap();
    let labels: Vec<u16> = inputs.labels.values().copied().collect();
    let surface = case.medial_surface().unwrap();
    let medial =
        medial_surface(&inputs.open_segmentation, &labels, 1.2, Some(&surface), &params.medial, &vt_observe::Silent)
            .unwrap();
    let truth = read_truth(&case.dir).unwrap().unwrap();
    let distance = mesh_msd(&medial.mesh, &truth.open).unwrap();
    assert!(distance < 0.1, "imported surface {distance} mm from the truth");
    let mut ids = medial.mesh.leaflet_ids();
    ids.sort_unstable();
    assert_eq!(ids, [1, 2, 3]);
    assert!(medial.mesh.boundary.contains(&BoundaryTag::Attached));
    assert!(medial.mesh.boundary.contains(&BoundaryTag::FreeEdge));
}
