//! Label selections, the per-label report, and the errors for bad input.

use std::collections::BTreeMap;

use vt_metrics::{agreement, agreement_report, surface_distances, LabelSelection, MetricsError};
use vt_volume::{Geometry, LabelVolume, Volume};

/// Three boxes labelled 1, 2, 3 along x; `shift` moves label 2 by voxels along x.
fn three_leaflets(geometry: &Geometry, shift: usize) -> LabelVolume {
    let mut v = Volume::filled(geometry.clone(), 0u16);
    for (label, x0) in [(1u16, 2usize), (2, 10 + shift), (3, 20)] {
        for k in 4..12 {
            for j in 4..12 {
                for i in x0..x0 + 5 {
                    *v.get_mut(i, j, k) = label;
                }
            }
        }
    }
    v
}

fn names() -> BTreeMap<String, u16> {
    [("L".to_string(), 1u16), ("R".to_string(), 2), ("N".to_string(), 3)].into_iter().collect()
}

#[test]
fn report_isolates_the_moved_leaflet() {
    let g = Geometry::new([32, 16, 16], [0.5, 0.5, 0.5], [0.0; 3]).unwrap();
    let a = three_leaflets(&g, 0);
    let b = three_leaflets(&g, 1);
    let report = agreement_report(&a, &b, &names()).unwrap();
    assert_eq!(report.per_label["L"].msd_mm, 0.0);
    assert_eq!(report.per_label["N"].dice, 1.0);
    // R moved by one voxel (0.5 mm) along x: 4 of 5 layers shared.
    let r = &report.per_label["R"];
    assert_eq!(r.dice, 0.8);
    assert!((r.hd_mm - 0.5).abs() < 1e-12, "hd {}", r.hd_mm);
    // All leaflets: 15 layers each side, 14 shared... as voxels: (2·(8·8·(5+4+5))) / (2·8·8·15).
    assert_eq!(report.all.dice, 28.0 / 30.0);
    let all_nonzero = agreement(&a, &b, LabelSelection::AllNonZero).unwrap();
    assert_eq!(all_nonzero, report.all);
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["per_label"]["R"]["dice"], 0.8);
    assert_eq!(json["all"]["voxels_both"], 8 * 8 * 14);
}

#[test]
fn missing_label_names_the_label_and_the_volume() {
    let g = Geometry::new([32, 16, 16], [0.5, 0.5, 0.5], [0.0; 3]).unwrap();
    let a = three_leaflets(&g, 0);
    let b = a.map(|&v| if v == 2 { 0 } else { v });
    let err = agreement_report(&a, &b, &names()).unwrap_err();
    assert!(matches!(err, MetricsError::EmptyLabel { side: vt_metrics::Side::B, .. }), "{err}");
    assert_eq!(err.to_string(), "label 2 (R) has no voxel in volume b; agreement needs the label in both volumes");
    let err = agreement(&a, &a, LabelSelection::Labels(vec![7])).unwrap_err();
    assert!(err.to_string().starts_with("label 7 has no voxel in both volumes a and b"), "{err}");
}

#[test]
fn different_grids_are_refused_with_both_grids_named() {
    let ga = Geometry::new([32, 16, 16], [0.5, 0.5, 0.5], [0.0; 3]).unwrap();
    let gb = Geometry::new([32, 16, 16], [0.5, 0.5, 0.5], [0.0, 0.0, 1.0]).unwrap();
    let a = three_leaflets(&ga, 0);
    let b = three_leaflets(&gb, 0);
    let err = agreement(&a, &b, LabelSelection::AllNonZero).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, MetricsError::GridMismatch { .. }));
    assert!(
        msg.contains("origin [0.0000, 0.0000, 0.0000]") && msg.contains("origin [0.0000, 0.0000, 1.0000]"),
        "{msg}"
    );
    // A difference below the tolerance (1e-3 mm) is the same grid.
    let gc = Geometry::new([32, 16, 16], [0.5, 0.5, 0.5], [0.0, 0.0, 1e-5]).unwrap();
    let c = three_leaflets(&gc, 0);
    assert_eq!(agreement(&a, &c, LabelSelection::AllNonZero).unwrap().msd_mm, 0.0);
}

#[test]
fn empty_masks_are_errors() {
    let g = Geometry::new([8, 8, 8], [1.0; 3], [0.0; 3]).unwrap();
    let empty = Volume::filled(g.clone(), 0u8);
    let mut one = Volume::filled(g, 0u8);
    *one.get_mut(3, 3, 3) = 1;
    assert!(matches!(surface_distances(&one, &empty), Err(MetricsError::EmptyMask(vt_metrics::Side::B))));
    assert!(matches!(surface_distances(&empty, &empty), Err(MetricsError::EmptyMask(vt_metrics::Side::Both))));
    assert!(matches!(
        agreement(&one.map(|&v| v as u16), &one.map(|&v| v as u16), LabelSelection::Labels(vec![])),
        Err(MetricsError::NoLabels)
    ));
}
