//! Every conversion round-trips bit for bit through its message and CDR; malformed
//! messages give an error naming the message type and field.

use std::collections::BTreeMap;
use std::sync::Arc;

use nalgebra::{Matrix3, Matrix4, Point3, Rotation3, Unit, Vector3};
use vt_medial::{MedialSurface, ValveAxis};
use vt_mesh::{BoundaryTag, DataArray, TriMesh};
use vt_msgs::{CaseMessage, RosMessage};
use vt_pipeline::{FeClosure, FeFrame, PriorMap, Registration, StrainArrays, StrainResult, Tracking};
use vt_report::{
    CaseReport, FeSummary, SegmentationEvaluation, SegmentationScores, Statistic, StepError, StrainReport,
    StrainSummary,
};
use vt_transform::{Affine, DisplacementField};
use vt_volume::{Geometry, Volume};

use crate::convert::*;
use crate::GraphError;

/// A rotated, anisotropic 3 × 4 × 5 grid.
fn grid() -> Geometry {
    let rotation = Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
    Geometry::with_direction([3, 4, 5], [0.6, 0.45, 1.3], [-12.25, 3.1, 40.0 / 3.0], rotation).unwrap()
}

/// Values that are hard to keep: thirds, tiny and huge magnitudes, negative zero.
fn awkward(n: usize, k: usize) -> f64 {
    match n % 5 {
        0 => (n as f64 + k as f64) / 3.0,
        1 => -1e-300 * n as f64,
        2 => -0.0,
        3 => 1e300 / (k as f64 + 7.0),
        _ => std::f64::consts::PI * n as f64,
    }
}

/// CDR through the wire and back, as DDS does.
fn wire<T: RosMessage>(m: &T) -> T {
    vt_msgs::decode(&vt_msgs::encode(m).unwrap()).unwrap()
}

fn cdr<T: RosMessage>(m: &T) -> Vec<u8> {
    vt_msgs::encode(m).unwrap()
}

fn field(seed: usize) -> DisplacementField {
    let g = grid();
    let data =
        (0..g.len()).map(|n| Vector3::new(awkward(n, seed), awkward(n + 1, seed), awkward(n + 2, seed))).collect();
    DisplacementField::from_vec(g, data).unwrap()
}

fn registration(seed: usize) -> Registration {
    let linear = Matrix3::new(1.1, 0.2, -0.05, 0.01, 0.97, 1.0 / 3.0, -0.2, 0.1, 1.02);
    let affine = Affine::from_parts(&linear, &Vector3::new(seed as f64 / 7.0, -2.5, 1e-17));
    Registration { affine, warp: Arc::new(field(seed)), inverse_warp: Arc::new(field(seed + 1)) }
}

fn same_registration(a: &Registration, b: &Registration) {
    assert_eq!(a.affine, b.affine);
    assert_eq!(a.warp, b.warp);
    assert_eq!(a.inverse_warp, b.inverse_warp);
}

/// Two leaflets, every boundary code, a point and a cell array.
fn mesh(shift: f64) -> TriMesh {
    let vertices = vec![
        Point3::new(0.0, 0.0, shift),
        Point3::new(1.0 / 3.0, 0.0, 0.1),
        Point3::new(0.0, 2.0, -1e-12),
        Point3::new(1.5, 1.5, 0.7),
    ];
    let mut m = TriMesh::new(vertices, vec![[0, 1, 2], [1, 3, 2]], 1).unwrap();
    m.leaflet[1] = 3;
    m.boundary = vec![BoundaryTag::Attached, BoundaryTag::FreeEdge, BoundaryTag::Interior, BoundaryTag::Attached];
    m.point_data.push(DataArray::new("commissure", 1, vec![1.0, 0.0, 0.0, 1.0]));
    m.cell_data.push(DataArray::new("deformation_gradient", 9, (0..18).map(|k| awkward(k, 3)).collect()));
    m
}

#[test]
fn volumes_round_trip_bit_exactly_in_each_encoding() {
    let g = grid();
    let gray_data: Vec<f32> = (0..g.len()).map(|n| awkward(n, 1) as f32 * 1e-10 + n as f32 / 7.0).collect();
    let gray = Volume::from_vec(g.clone(), gray_data).unwrap();
    let back = gray_from_msg(&wire(&gray_to_msg(&gray, "open_frame").unwrap())).unwrap();
    assert_eq!(back.geometry(), gray.geometry());
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(back.data()), bits(gray.data()));
    let labels = Volume::from_vec(g.clone(), (0..g.len()).map(|n| (n * 1093 % 65536) as u16).collect()).unwrap();
    let m = label_to_msg(&labels, "open_segmentation").unwrap();
    assert_eq!(m.encoding, vt_msgs::Volume::ENCODING_LABEL_U16);
    assert_eq!(m.data.len(), 2 * g.len());
    assert_eq!(u16::from_le_bytes([m.data[2], m.data[3]]), labels.data()[1], "little-endian, x fastest");
    assert_eq!(label_from_msg(&wire(&m)).unwrap(), labels);
    let binary = Volume::from_vec(g.clone(), (0..g.len()).map(|n| (n % 3 == 0) as u8).collect()).unwrap();
    assert_eq!(binary_from_msg(&wire(&binary_to_msg(&binary, "mask").unwrap())).unwrap(), binary);
    let frame = binary.map(|&v| v as f32);
    let m = binary_gray_to_msg(&frame, "binary_frame").unwrap();
    assert_eq!(m.data.len(), g.len(), "one byte per voxel");
    assert_eq!(binary_gray_from_msg(&wire(&m)).unwrap(), frame);
    assert!(binary_gray_to_msg(&gray, "binary_frame").is_err(), "a non-binary image is not sent as a mask");
}

#[test]
fn fields_affines_and_registrations_round_trip_bit_exactly() {
    let f = field(2);
    let m = field_to_msg(&f, "direct_warp").unwrap();
    assert_eq!(m.data[3..6], [f.data()[1].x, f.data()[1].y, f.data()[1].z]);
    let back = field_from_msg(&wire(&m)).unwrap();
    assert_eq!(cdr(&field_to_msg(&back, "direct_warp").unwrap()), cdr(&m));
    let r = registration(4);
    let m = registration_to_msg(&r, "phi2").unwrap();
    assert_eq!(
        (m.affine.name.as_str(), m.warp.name.as_str(), m.inverse_warp.name.as_str()),
        ("phi2", "phi2_warp", "phi2_warp_inv")
    );
    assert_eq!(m.affine.matrix[1], r.affine.matrix[(0, 1)], "row-major");
    assert_eq!(m.affine.matrix[3], r.affine.matrix[(0, 3)], "translation in the last column");
    let back = registration_from_msg(&wire(&m)).unwrap();
    same_registration(&back, &r);
    assert_eq!(cdr(&registration_to_msg(&back, "phi2").unwrap()), cdr(&m));
}

#[test]
fn meshes_and_medial_models_round_trip_with_codes_and_arrays() {
    let m = mesh(0.25);
    let msg = mesh_to_msg(&m, "open_medial").unwrap();
    assert_eq!(msg.boundary, [1, 2, 0, 1]);
    assert_eq!(msg.triangles, [0, 1, 2, 1, 3, 2]);
    let back = mesh_from_msg(&wire(&msg)).unwrap();
    assert_eq!(back, m);
    assert_eq!(cdr(&mesh_to_msg(&back, "open_medial").unwrap()), cdr(&msg), "bit for bit (−0.0 too)");
    let axis = ValveAxis {
        centre: Point3::new(1.0 / 3.0, -2.0, 5.5),
        direction: Unit::new_normalize(Vector3::new(0.1, 0.2, 0.97)),
    };
    let surface = MedialSurface { mesh: m, axis };
    let back = medial_from_msg(&wire(&medial_to_msg(&surface).unwrap())).unwrap();
    assert_eq!(back.mesh, surface.mesh);
    assert_eq!(back.axis, surface.axis);
}

fn summary() -> FeSummary {
    FeSummary {
        converged: true,
        steps: 41,
        newton_iterations: 187,
        min_gap_mm: 0.123456789,
        triangles: 2,
        simulated_time_s: 0.08,
    }
}

#[test]
fn fe_closures_round_trip_with_frames_and_summary() {
    let fe = FeClosure {
        frames: (0..3).map(|k| FeFrame { time_s: k as f64 * 0.04 / 3.0, mesh: mesh(k as f64 / 3.0) }).collect(),
        summary: summary(),
    };
    let m = fe_to_msg(&fe).unwrap();
    assert_eq!(m.frames.iter().map(|f| (f.index, f.count)).collect::<Vec<_>>(), [(0, 3), (1, 3), (2, 3)]);
    let back = fe_from_msg(&wire(&m)).unwrap();
    assert_eq!(back.summary, fe.summary);
    for (a, b) in back.frames.iter().zip(&fe.frames) {
        assert_eq!((a.time_s.to_bits(), &a.mesh), (b.time_s.to_bits(), &b.mesh));
    }
}

fn tracking(prior: PriorMap) -> Tracking {
    let g = grid();
    let synthetic = Volume::from_vec(g.clone(), (0..g.len()).map(|n| n as f32 / 3.0).collect()).unwrap();
    let proposed = Volume::from_vec(g.clone(), (0..g.len()).map(|n| (n % 4) as u16).collect()).unwrap();
    Tracking { prior, synthetic, phi3: registration(9), proposed, tracked: mesh(-0.5) }
}

fn same_tracking(a: &Tracking, b: &Tracking) {
    match (&a.prior, &b.prior) {
        (PriorMap::Registration { binaries: ba, steps: sa }, PriorMap::Registration { binaries: bb, steps: sb }) => {
            assert_eq!(ba, bb);
            assert_eq!(sa.len(), sb.len());
            sa.iter().zip(sb).for_each(|(x, y)| same_registration(x, y));
        }
        (PriorMap::Extension(x), PriorMap::Extension(y)) => assert_eq!(x, y),
        _ => panic!("prior kinds differ"),
    }
    assert_eq!(a.synthetic, b.synthetic);
    same_registration(&a.phi3, &b.phi3);
    assert_eq!(a.proposed, b.proposed);
    assert_eq!(a.tracked, b.tracked);
}

#[test]
fn trackings_round_trip_with_either_prior() {
    let g = grid();
    let binaries: Vec<_> = (0..3)
        .map(|k| Volume::from_vec(g.clone(), (0..g.len()).map(|n| ((n + k) % 2) as f32).collect()).unwrap())
        .collect();
    let registration_prior = PriorMap::Registration { binaries, steps: vec![registration(1), registration(2)] };
    for prior in [registration_prior, PriorMap::Extension(Arc::new(field(5)))] {
        let t = tracking(prior);
        let m = tracking_to_msg(&t).unwrap();
        let back = tracking_from_msg(&wire(&m)).unwrap();
        same_tracking(&back, &t);
        assert_eq!(cdr(&tracking_to_msg(&back).unwrap()), cdr(&m));
    }
}

fn statistic(seed: f64) -> Statistic {
    Statistic { mean: seed / 3.0, min: -seed / 7.0, max: seed * 1.1 }
}

fn strain_summary(seed: f64) -> StrainSummary {
    StrainSummary { areal: statistic(seed), gl_magnitude: statistic(seed + 1.0), effective: statistic(seed + 2.0) }
}

fn strain_result() -> StrainResult {
    let arrays =
        |s: f64| StrainArrays { areal: vec![s / 3.0, -s], gl_magnitude: vec![s, 0.1], effective: vec![1e-9, s / 11.0] };
    let table =
        |s: f64| BTreeMap::from([("L".to_string(), strain_summary(s)), ("all".to_string(), strain_summary(s + 0.5))]);
    StrainResult {
        exact: arrays(0.2),
        paper: arrays(0.3),
        reference_areas: vec![0.5 / 3.0, 0.75],
        report: StrainReport { exact: table(0.1), paper: table(0.7) },
    }
}

#[test]
fn strain_results_round_trip_with_leaflet_statistics() {
    let s = strain_result();
    let m = strain_to_msg(&s);
    let keys: Vec<_> = m.statistics.iter().map(|x| (x.mode.as_str(), x.leaflet.as_str())).collect();
    assert_eq!(keys, [("exact", "L"), ("exact", "all"), ("paper", "L"), ("paper", "all")]);
    assert_eq!(strain_from_msg(&wire(&m)).unwrap(), s);
}

fn case_report() -> CaseReport {
    let scores = |m: f64| SegmentationScores { msd_mm: m / 3.0, hd95_mm: m, dice: 0.7 + m / 100.0 };
    CaseReport {
        case_id: "TAV-A".into(),
        group: "adult_tav".into(),
        modality: "tee".into(),
        valvetrack_version: "0.1.0".into(),
        parameters_hash: "ab".repeat(32),
        segmentation: Some(SegmentationEvaluation::new(scores(2.9), scores(1.3))),
        direct_segmentation: None,
        strain: Some(strain_result().report),
        fe: Some(summary()),
        timings_s: BTreeMap::from([("fe".to_string(), 1.0 / 3.0), ("total".to_string(), 7.25)]),
        truth: None,
        errors: vec![StepError { step: "truth".into(), message: "truth/open_midsurface.vtk: unreadable".into() }],
    }
}

#[test]
fn case_reports_round_trip_with_their_headline_numbers() {
    let r = case_report();
    let m = report_to_msg(&r, "/out/TAV-A").unwrap();
    let s = r.segmentation.unwrap();
    assert_eq!(
        (m.msd_direct_mm, m.msd_proposed_mm, m.dice_proposed),
        (s.direct.msd_mm, s.proposed.msd_mm, s.proposed.dice)
    );
    assert_eq!(m.errors, ["truth: truth/open_midsurface.vtk: unreadable"]);
    assert!(!m.complete);
    assert_eq!(report_from_msg(&wire(&m)).unwrap(), r);
    let direct_only = CaseReport { segmentation: None, direct_segmentation: Some(s.direct), errors: vec![], ..r };
    let m = report_to_msg(&direct_only, "/out").unwrap();
    assert!(m.complete && m.msd_proposed_mm.is_nan() && m.msd_direct_mm == s.direct.msd_mm);
    assert_eq!(report_from_msg(&wire(&m)).unwrap(), direct_only);
}

/// The type and field of a malformed-message error.
fn malformed(e: GraphError) -> (&'static str, String, String) {
    match e {
        GraphError::Malformed { message_type, field, problem } => (message_type, field, problem),
        other => panic!("expected a malformed-message error, got {other}"),
    }
}

#[test]
fn malformed_volumes_and_fields_name_the_field() {
    let labels = Volume::from_vec(grid(), vec![1u16; 60]).unwrap();
    let good = label_to_msg(&labels, "open_segmentation").unwrap();
    let mut short = good.clone();
    short.data.pop();
    let (t, f, p) = malformed(label_from_msg(&short).unwrap_err());
    assert_eq!((t, f.as_str()), ("valvetrack_msgs/msg/Volume", "data"));
    assert!(p.contains("119 bytes") && p.contains("expected 120"), "{p}");
    let mut unknown = good.clone();
    unknown.encoding = 7;
    assert_eq!(malformed(label_from_msg(&unknown).unwrap_err()).1, "encoding");
    let (_, f, p) = malformed(gray_from_msg(&good).unwrap_err());
    assert_eq!(f, "encoding");
    assert!(p.contains("label u16") && p.contains("gray f32"), "{p}");
    let mut skewed = good.clone();
    skewed.geometry.direction[0] = 2.0;
    assert_eq!(malformed(label_from_msg(&skewed).unwrap_err()).1, "geometry");
    let mut empty = good.clone();
    empty.geometry.dims[1] = 0;
    assert_eq!(malformed(label_from_msg(&empty).unwrap_err()).1, "geometry");
    let mut huge = good;
    huge.geometry.dims = [u32::MAX; 3];
    assert_eq!(malformed(label_from_msg(&huge).unwrap_err()).1, "geometry.dims");
    let mut mask = binary_to_msg(&labels.map(|_| 1u8), "mask").unwrap();
    mask.data[5] = 2;
    let (_, f, p) = malformed(binary_from_msg(&mask).unwrap_err());
    assert!(f == "data" && p.contains("voxel 5"), "{f}: {p}");
    let mut warp = field_to_msg(&field(1), "direct_warp").unwrap();
    warp.data.truncate(100);
    let (t, f, _) = malformed(field_from_msg(&warp).unwrap_err());
    assert_eq!((t, f.as_str()), ("valvetrack_msgs/msg/DisplacementField", "data"));
    let mut r = registration_to_msg(&registration(1), "direct").unwrap();
    r.affine.matrix[12] = 0.5;
    let (t, f, _) = malformed(registration_from_msg(&r).unwrap_err());
    assert_eq!((t, f.as_str()), ("valvetrack_msgs/msg/Registration", "affine.matrix"));
}

#[test]
fn malformed_meshes_name_the_field_also_when_nested() {
    let good = mesh_to_msg(&mesh(0.0), "open_medial").unwrap();
    let mut out_of_range = good.clone();
    out_of_range.triangles[4] = 4;
    let (t, f, p) = malformed(mesh_from_msg(&out_of_range).unwrap_err());
    assert_eq!((t, f.as_str()), ("valvetrack_msgs/msg/TriangleMesh", "triangles"));
    assert!(p.contains("triangle 1 refers to vertex 4") && p.contains("4 vertices"), "{p}");
    let mut code = good.clone();
    code.boundary[2] = 9;
    assert_eq!(malformed(mesh_from_msg(&code).unwrap_err()).1, "boundary");
    let mut ids = good.clone();
    ids.leaflet.pop();
    assert_eq!(malformed(mesh_from_msg(&ids).unwrap_err()).1, "leaflet");
    let mut array = good.clone();
    array.cell_data[0].values.pop();
    assert_eq!(malformed(mesh_from_msg(&array).unwrap_err()).1, "cell_data[0]");
    let mut ragged = good.clone();
    ragged.vertices.pop();
    assert_eq!(malformed(mesh_from_msg(&ragged).unwrap_err()).1, "vertices");
    let surface =
        MedialSurface { mesh: mesh(0.0), axis: ValveAxis { centre: Point3::origin(), direction: Vector3::z_axis() } };
    let mut model = medial_to_msg(&surface).unwrap();
    model.mesh = out_of_range;
    let (t, f, _) = malformed(medial_from_msg(&model).unwrap_err());
    assert_eq!((t, f.as_str()), ("valvetrack_msgs/msg/MedialModel", "mesh.triangles"));
    let mut tilted = medial_to_msg(&surface).unwrap();
    tilted.axis.direction.x = 0.5;
    assert_eq!(malformed(medial_from_msg(&tilted).unwrap_err()).1, "axis.direction");
}

#[test]
fn malformed_results_name_the_field() {
    let fe = FeClosure { frames: vec![FeFrame { time_s: 0.0, mesh: mesh(0.0) }; 2], summary: summary() };
    let mut m = fe_to_msg(&fe).unwrap();
    m.frames.pop();
    assert_eq!(malformed(fe_from_msg(&m).unwrap_err()).1, "frames");
    let mut m = fe_to_msg(&fe).unwrap();
    m.frames[1].mesh.triangles[0] = 3;
    assert_eq!(malformed(fe_from_msg(&m).unwrap_err()).1, "frames[1].mesh");
    let mut m = tracking_to_msg(&tracking(PriorMap::Extension(Arc::new(field(1))))).unwrap();
    m.prior_extension.push(m.prior_extension[0].clone());
    assert_eq!(malformed(tracking_from_msg(&m).unwrap_err()).1, "prior_extension");
    let mut m = tracking_to_msg(&tracking(PriorMap::Extension(Arc::new(field(1))))).unwrap();
    m.proposed.data.push(0);
    assert_eq!(malformed(tracking_from_msg(&m).unwrap_err()).1, "proposed.data");
    let mut m = strain_to_msg(&strain_result());
    m.paper.effective.push(0.0);
    assert_eq!(malformed(strain_from_msg(&m).unwrap_err()).1, "paper.effective");
    let mut m = strain_to_msg(&strain_result());
    m.statistics[3].mode = "other".into();
    assert_eq!(malformed(strain_from_msg(&m).unwrap_err()).1, "statistics[3].mode");
    let mut m = report_to_msg(&case_report(), "/out").unwrap();
    m.errors.clear();
    assert_eq!(malformed(report_from_msg(&m).unwrap_err()).1, "errors");
    m.report_json = "{\"case_id\": 3".into();
    assert_eq!(malformed(report_from_msg(&m).unwrap_err()).1, "report_json");
}

#[test]
fn case_info_parameters_must_be_canonical_and_match_their_hash() {
    let params = vt_pipeline::PipelineParams::default();
    let mut info = vt_msgs::CaseInfo {
        leaflet_names: vec!["L".into(), "N".into(), "R".into()],
        leaflet_labels: vec![1, 3, 2],
        parameters_json: params.canonical_json().unwrap(),
        ..Default::default()
    };
    info.case_header_mut().provenance.parameters_hash = params.hash().unwrap();
    let meta = crate::CaseMeta::from_msg(&info).unwrap();
    assert_eq!(meta.params, params);
    assert_eq!(meta.labels["N"], 3);
    let mut other = info.clone();
    other.header.provenance.parameters_hash = "00".repeat(32);
    assert_eq!(malformed(crate::CaseMeta::from_msg(&other).unwrap_err()).1, "header.provenance.parameters_hash");
    let mut spaced = info.clone();
    spaced.parameters_json = serde_json::to_string_pretty(&params).unwrap();
    assert_eq!(malformed(crate::CaseMeta::from_msg(&spaced).unwrap_err()).1, "parameters_json");
    let mut invalid = info.clone();
    let mut bad = params.clone();
    bad.fe.frames = 1;
    invalid.parameters_json = bad.canonical_json().unwrap();
    let (_, f, p) = malformed(crate::CaseMeta::from_msg(&invalid).unwrap_err());
    assert!(f == "parameters_json" && p.contains("fe.frames"), "{f}: {p}");
    let mut labels = info;
    labels.leaflet_labels.pop();
    assert_eq!(malformed(crate::CaseMeta::from_msg(&labels).unwrap_err()).1, "leaflet_labels");
}

#[test]
fn matrices_are_row_major() {
    let a = Affine {
        matrix: Matrix4::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 0.0, 0.0, 0.0, 1.0),
    };
    assert_eq!(
        affine_to_msg(&a, "x").matrix,
        [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 0.0, 0.0, 0.0, 1.0]
    );
    let g = grid();
    let m = geometry_to_msg(&g).unwrap();
    assert_eq!(m.direction[1], g.direction[(0, 1)]);
    assert_eq!(m.dims, [3, 4, 5]);
}
