//! Checks of the valve geometry against PHANTOM §2.1/§2.3 ranges, and of motion,
//! anatomy and ground truth.

use nalgebra::{Point3, Vector3};
use vt_mesh::BoundaryTag;

use crate::anatomy::Anatomy;
use crate::derived::*;
use crate::intersect::self_intersections;
use crate::leaflet::{RadialDilation, ValveState};
use crate::params::{Age, ValveParams, ValveType};
use crate::phantom::{Phantom, PhantomSpec};

fn build(valve_type: ValveType, age: Age, radial: usize) -> Phantom {
    let mut spec = PhantomSpec::new(valve_type, age);
    spec.radial_intervals = radial;
    Phantom::build(&spec).unwrap()
}

fn within(name: &str, value: f64, lo: f64, hi: f64) {
    assert!((lo..=hi).contains(&value), "{name} = {value}, expected [{lo}, {hi}]");
}

#[test]
fn adult_tav_matches_the_reference_dimensions() {
    let ph = build(ValveType::Tav, Age::Adult, 16);
    let g = &ph.geometry;
    let area = orifice_area(g, ValveState::Open);
    within("open orifice area (mm²)", area, 300.0, 400.0);
    within("effective height", effective_height(g), 9.0, 10.0);
    for k in 0..3 {
        within("geometric height", geometric_height(g, k), 16.0, 21.0);
        within("free edge open", free_edge_length(g, ValveState::Open, k), 23.5, 24.5);
        within("free edge closed", free_edge_length(g, ValveState::Closed, k), 26.7, 27.7);
        let coaptation =
            coaptation_height(g, &ph.layout, &ph.closed_valve_mesh, k, 0.45, 1.15 * ph.thickness_mm).unwrap();
        within("coaptation height", coaptation, 4.0, 6.0);
    }
    // Prototype values (PHANTOM §2.3): 3.80 cm², geometric height 17.5 mm.
    within("orifice area vs prototype", area, 370.0, 390.0);
    within("geometric height vs prototype", geometric_height(g, 0), 17.0, 18.0);
    let (radial, circ, areal) = stretch_medians(g);
    within("median radial stretch", radial, 1.15, 1.21);
    within("median circumferential stretch", circ, 1.02, 1.08);
    within("median areal stretch", areal, 1.2, 1.4);
}

#[test]
fn leaflets_stay_inside_the_wall() {
    for valve_type in [ValveType::Tav, ValveType::Bav, ValveType::Uav] {
        for age in [Age::Adult, Age::Pediatric] {
            let ph = build(valve_type, age, 8);
            for state in [ValveState::Open, ValveState::Closed] {
                let (clearance, ratio) = wall_clearance(&ph.geometry, state, 0.15);
                assert!(ratio <= 1.0 + 1e-9, "{valve_type:?} {age:?} {state:?}: r/R_w = {ratio}");
                assert!(
                    clearance >= 0.5 * ph.thickness_mm,
                    "{valve_type:?} {age:?} {state:?}: clearance {clearance} < t/2"
                );
            }
        }
    }
}

#[test]
fn no_self_intersection_in_either_state() {
    for valve_type in [ValveType::Tav, ValveType::Bav, ValveType::Uav] {
        let ph = build(valve_type, Age::Adult, 16);
        for state in [ValveState::Open, ValveState::Closed] {
            let mesh = ph.valve_mesh(state);
            let hits = self_intersections(&mesh.vertices, &mesh.triangles, 1e-9);
            assert!(
                hits.is_empty(),
                "{valve_type:?} {state:?}: {} intersecting pairs, first {:?}",
                hits.len(),
                hits.first()
            );
        }
    }
}

#[test]
fn closed_neighbours_are_a_thickness_apart_except_at_commissures() {
    for valve_type in [ValveType::Tav, ValveType::Bav] {
        let ph = build(valve_type, Age::Adult, 16);
        let t = ph.thickness_mm;
        for k in 0..ph.geometry.cusps.len() {
            let centre = band_separation(&ph.geometry, &ph.layout, &ph.closed_valve_mesh, k, 0.3).unwrap();
            // Separation w·t with w = 1 − s² ≥ 0.91 for s ≤ 0.3 (PHANTOM §2.3).
            within("band separation / t, s ≤ 0.3", centre / t, 0.85, 1.05);
            let most = band_separation(&ph.geometry, &ph.layout, &ph.closed_valve_mesh, k, 0.8).unwrap();
            assert!(most > 0.3 * t, "{valve_type:?} cusp {k}: bands {most} mm apart for s ≤ 0.8");
        }
    }
}

#[test]
fn pediatric_tav_scales_by_s_with_unscaled_thickness() {
    let ph = build(ValveType::Tav, Age::Pediatric, 12);
    let s = ph.spec.params.scale;
    assert_eq!(s, 0.72);
    assert_eq!(ph.thickness_mm, 1.0);
    let g = &ph.geometry;
    within("pediatric orifice area / s²", orifice_area(g, ValveState::Open) / (s * s), 300.0, 400.0);
    within("pediatric effective height / s", effective_height(g) / s, 9.0, 10.0);
    within("pediatric geometric height / s", geometric_height(g, 1) / s, 16.0, 21.0);
    within("pediatric free edge open / s", free_edge_length(g, ValveState::Open, 2) / s, 23.5, 24.5);
    let d18 = ValveParams::pediatric(ValveType::Tav, 18.0).unwrap();
    assert!((d18.annulus_radius - 9.0).abs() < 1e-12);
    assert!(ValveParams::pediatric(ValveType::Tav, 40.0).is_err());
}

#[test]
fn bicuspid_has_a_fused_longer_cusp_with_a_raphe() {
    let ph = build(ValveType::Bav, Age::Adult, 16);
    let g = &ph.geometry;
    assert_eq!(ph.labels.get("LR"), Some(&1));
    assert_eq!(ph.labels.get("N"), Some(&3));
    assert_eq!(ph.labels.len(), 2);
    within("BAV open orifice (mm²)", orifice_area(g, ValveState::Open), 150.0, 300.0);
    within("BAV effective height", effective_height(g), 9.0, 10.0);
    let ratio = geometric_height(g, 0) / geometric_height(g, 1);
    within("fused / non-fused geometric height", ratio, 1.1, 1.2);
    // The raphe raises the fused cusp's attachment to h_r = 0.3 H_c at its centre.
    let raphe = g.attachment_height(&g.cusps[0], 0.5);
    within("raphe height / H_c", raphe / g.params.commissure_height, 0.29, 0.31);
    for k in 0..2 {
        let coaptation =
            coaptation_height(g, &ph.layout, &ph.closed_valve_mesh, k, 0.45, 1.15 * ph.thickness_mm).unwrap();
        within("BAV coaptation height", coaptation, 4.0, 6.0);
    }
    // Closure strain stays in the trileaflet's regime: radial ≫ circumferential.
    let (radial, circ, _) = stretch_medians(g);
    within("BAV median radial stretch", radial, 1.15, 1.35);
    within("BAV median circumferential stretch", circ, 0.95, 1.08);
    // Asymmetric variant: N cusp 150°.
    let mut spec = PhantomSpec::new(ValveType::Bav, Age::Adult);
    spec.params.bav_nonfused_angle_deg = 150.0;
    spec.radial_intervals = 12;
    let asym = Phantom::build(&spec).unwrap();
    for state in [ValveState::Open, ValveState::Closed] {
        let m = asym.valve_mesh(state);
        assert!(self_intersections(&m.vertices, &m.triangles, 1e-9).is_empty(), "asymmetric BAV {state:?}");
    }
    let sep = band_separation(&asym.geometry, &asym.layout, &asym.closed_valve_mesh, 1, 0.3).unwrap();
    within("asymmetric BAV band separation / t", sep / asym.thickness_mm, 0.85, 1.05);
}

#[test]
fn unicuspid_is_stenotic() {
    let ph = build(ValveType::Uav, Age::Adult, 16);
    let g = &ph.geometry;
    assert_eq!(ph.labels.get("U"), Some(&1));
    within("UAV open orifice (mm²)", orifice_area(g, ValveState::Open), 50.0, 150.0);
    within("UAV effective height", effective_height(g), 9.0, 10.0);
    // One full commissure (u = 0) and two vestigial raphes of ≈ 0.3 H_c.
    let h_c = g.params.commissure_height;
    within("commissure height", g.attachment_height(&g.cusps[0], 0.0) / h_c, 0.999, 1.001);
    for u in [1.0 / 3.0, 2.0 / 3.0] {
        let bump = g.attachment_height(&g.cusps[0], u) - h_c * (1.0 - (std::f64::consts::PI * u).sin());
        within("vestigial raphe / H_c", bump / h_c, 0.29, 0.31);
    }
    // Closing the ellipse to a slit shortens the free edge (38.2 → 33.8 mm) and the far-side
    // belly: circumferential compression, radial stretch as in the other valves.
    let (radial, circ, areal) = stretch_medians(g);
    within("UAV median radial stretch", radial, 1.1, 1.3);
    within("UAV median circumferential stretch", circ, 0.85, 0.95);
    within("UAV median areal stretch", areal, 0.95, 1.2);
    let ped = build(ValveType::Uav, Age::Pediatric, 8);
    let s = ped.spec.params.scale;
    within("pediatric UAV orifice / s²", orifice_area(&ped.geometry, ValveState::Open) / (s * s), 50.0, 150.0);
}

#[test]
fn mesh_tags_orientation_and_correspondence() {
    let ph = build(ValveType::Tav, Age::Adult, 8);
    let open = &ph.open_valve_mesh;
    let closed = &ph.closed_valve_mesh;
    assert_eq!(open.triangles, closed.triangles);
    assert_eq!(open.vertices.len(), closed.vertices.len());
    let u = open.point_array("u").unwrap();
    let v = open.point_array("v").unwrap();
    for (i, tag) in open.boundary.iter().enumerate() {
        let (uu, vv) = (u.values[i], v.values[i]);
        let expected = if vv == 0.0 || uu == 0.0 || uu == 1.0 {
            BoundaryTag::Attached
        } else if vv == 1.0 {
            BoundaryTag::FreeEdge
        } else {
            BoundaryTag::Interior
        };
        assert_eq!(*tag, expected, "vertex {i} at u = {uu}, v = {vv}");
    }
    assert_eq!(open.leaflet_ids(), vec![1, 2, 3]);
    // Aortic side: closed belly faces +z, open belly faces the sinus (outward).
    let (open_normals, closed_normals) = (open.triangle_normals(), closed.triangle_normals());
    let mut checked = 0;
    for t in 0..open.triangles.len() {
        let (uu, vv) = ph.layout.centroid_uv(t);
        if (0.4..0.6).contains(&uu) && vv < 0.4 {
            let c = open.corners(t);
            let centroid = (c[0].coords + c[1].coords + c[2].coords) / 3.0;
            let outward = Vector3::new(centroid.x, centroid.y, 0.0).normalize();
            assert!(open_normals[t].dot(&outward) > 0.5, "open triangle {t}");
            assert!(closed_normals[t].z > 0.5, "closed triangle {t}");
            checked += 1;
        }
    }
    assert!(checked > 10);
}

#[test]
fn truth_converges_under_refinement() {
    // Mean |E_mesh − E_exact| over the evaluated triangles falls like h: a linear triangle's
    // gradient is exact at its edge midpoints, O(h) away from the centroid. Triangles that
    // straddle the closed-state crease v = v_b(u) keep an O(1) error, but their share also
    // falls like h; the triangles inside one smooth piece are checked on their own.
    let (mut all, mut smooth) = (Vec::new(), Vec::new());
    for radial in [6, 12, 24] {
        let ph = build(ValveType::Tav, Age::Adult, radial);
        let (mut sum, mut weight, mut sum_s, mut weight_s) = (0.0, 0.0, 0.0, 0.0);
        for (t, tri) in ph.truth.triangles.iter().enumerate() {
            if let (Some(e), Some(m)) = (tri.exact, tri.mesh) {
                let area = ph.open_valve_mesh.triangle_area(t);
                let diff: f64 = (0..2)
                    .flat_map(|i| (0..2).map(move |j| (i, j)))
                    .map(|(i, j)| (e.green_lagrange_2d[i][j] - m.green_lagrange_2d[i][j]).powi(2))
                    .sum();
                sum += area * diff.sqrt();
                weight += area;
                let k = ph.layout.triangle_cusp[t];
                let regions: Vec<u8> = ph.layout.triangles[t]
                    .iter()
                    .map(|&i| {
                        let (_, u, v) = ph.layout.vertex_uv[i as usize];
                        let (u, v) = (u + 1e-6 * (tri.u - u), v + 1e-6 * (tri.v - v));
                        ph.geometry.region(ValveState::Closed, k, u, v)
                    })
                    .collect();
                if regions.iter().all(|&r| r == regions[0]) {
                    sum_s += area * diff.sqrt();
                    weight_s += area;
                }
            }
        }
        all.push(sum / weight);
        smooth.push(sum_s / weight_s);
    }
    assert!(all[1] < 0.7 * all[0] && all[2] < 0.7 * all[1], "mean |E_mesh − E_exact|: {all:?}");
    assert!(smooth[1] < 0.6 * smooth[0] && smooth[2] < 0.6 * smooth[1], "smooth triangles: {smooth:?}");
    assert!(all[2] < 0.03 && smooth[2] < 0.02, "{all:?} {smooth:?}");
}

#[test]
fn truth_statistics_and_file_layout() {
    let ph = build(ValveType::Tav, Age::Adult, 8);
    let json = serde_json::to_value(&ph.truth).unwrap();
    for key in ["all", "L", "R", "N"] {
        for measure in ["areal", "gl_magnitude", "effective"] {
            assert!(json["exact"][key][measure]["mean"].is_number(), "exact.{key}.{measure}");
            assert!(json["mesh"][key][measure]["max"].is_number(), "mesh.{key}.{measure}");
        }
    }
    let evaluated = ph.truth.triangles.iter().filter(|t| t.evaluated).count();
    assert!(evaluated > 0 && evaluated < ph.truth.triangles.len());
    assert!(ph.truth.triangles.iter().all(|t| t.evaluated == (0.1..=0.9).contains(&t.u)));
    // Areal strain: mean J − 1 ≈ 0.3 (prototype median J 1.31), positive: the leaflet grows.
    within("mean exact areal strain", ph.truth.exact["all"].areal.mean, 0.2, 0.5);
}

#[test]
fn motion_is_seeded_rigid_on_the_valve_and_invertible() {
    let mut spec = PhantomSpec::new(ValveType::Tav, Age::Adult);
    spec.radial_intervals = 6;
    spec.motion.seed = 7;
    spec.motion.warp_amplitude_mm = 1.5;
    let a = Phantom::build(&spec).unwrap();
    let b = Phantom::build(&spec).unwrap();
    assert_eq!(a.motion, b.motion);
    assert_eq!(a.closed_mesh.vertices, b.closed_mesh.vertices);
    within("axial shift", a.motion.axial_shift_mm, 3.0, 10.0);
    within("rotation", a.motion.rotation_deg, 2.0, 5.0);
    spec.motion.seed = 8;
    let c = Phantom::build(&spec).unwrap();
    assert_ne!(a.motion.axial_shift_mm, c.motion.axial_shift_mm);
    // The valve moves rigidly: distances between closed vertices are preserved in world.
    let (wv, vv) = (&a.closed_mesh.vertices, &a.closed_valve_mesh.vertices);
    for i in (0..wv.len()).step_by(17) {
        let j = (i * 7 + 3) % wv.len();
        assert!(((wv[i] - wv[j]).norm() - (vv[i] - vv[j]).norm()).abs() < 1e-9);
    }
    // Round trip through the warp, and the warp stays within its amplitude.
    let state = &a.motion.closed;
    let warp = state.warp.as_ref().unwrap();
    let mut largest: f64 = 0.0;
    for i in 0..200 {
        let q = Point3::new(-40.0 + 0.4 * i as f64, 25.0 - 0.3 * i as f64, -10.0 + 0.2 * i as f64);
        let back = state.world_to_valve(&state.valve_to_world(&q));
        assert!((back - q).norm() < 1e-8, "{q} → {back}");
        largest = largest.max(warp.displacement(&q).norm());
        if q.x.hypot(q.y) < warp.inner_radius {
            assert_eq!(warp.displacement(&q), Vector3::zeros());
        }
    }
    assert!(largest > 0.1 && largest <= 1.5 + 1e-12, "warp {largest}");
    let (lo, hi) = a.world_bounds(ValveState::Closed);
    for p in &a.closed_mesh.vertices {
        assert!((0..3).all(|k| p[k] > lo[k] && p[k] < hi[k]));
    }
}

#[test]
fn open_dilation_enlarges_the_open_root() {
    let mut spec = PhantomSpec::new(ValveType::Tav, Age::Adult);
    spec.radial_intervals = 6;
    spec.motion.open_dilation = Some(RadialDilation { annulus: 0.03, stj: 0.08 });
    let dilated = Phantom::build(&spec).unwrap();
    spec.motion.open_dilation = None;
    let plain = Phantom::build(&spec).unwrap();
    let z = plain.geometry.params.commissure_height;
    let f = 1.03 + 0.05 * z / plain.geometry.params.sinus_height;
    let commissure = |ph: &Phantom| ph.open_valve_mesh.vertices[0];
    assert!((commissure(&dilated).x - f * commissure(&plain).x).abs() < 1e-9);
    assert_eq!(dilated.closed_valve_mesh.vertices, plain.closed_valve_mesh.vertices);
    assert!(dilated.truth.exact["all"].areal.mean < plain.truth.exact["all"].areal.mean);
}

#[test]
fn anatomy_reports_leaflet_wall_and_myocardium() {
    let ph = build(ValveType::Tav, Age::Adult, 16);
    let t = ph.thickness_mm;
    for state in [ValveState::Open, ValveState::Closed] {
        let anatomy = ph.anatomy(state).unwrap();
        let motion = ph.motion.state(state);
        let valve = ph.valve_mesh(state);
        let normals = valve.triangle_normals();
        // A triangle centroid in the leaflet belly: leaflet 1 on the surface, ½ at t/2, 0 beyond.
        let tri = ph.layout.triangles.iter().enumerate().position(|(i, _)| {
            let (u, v) = ph.layout.centroid_uv(i);
            ph.layout.triangle_cusp[i] == 1 && (0.3..0.35).contains(&u) && (0.3..0.35).contains(&v)
        });
        let tri = tri.unwrap();
        let c = valve.corners(tri);
        let centroid = Point3::from((c[0].coords + c[1].coords + c[2].coords) / 3.0);
        let n = normals[tri];
        let at = |offset: f64, voxel: f64| anatomy.tissue_at(&motion.valve_to_world(&(centroid + n * offset)), voxel);
        let on = at(0.0, 0.5);
        assert_eq!(on.leaflet, 1.0);
        assert_eq!(on.leaflet_label, 2);
        let world_normal = on.leaflet_normal.unwrap();
        assert!((world_normal - motion.direction_to_world(&n)).norm() < 1e-12);
        within("leaflet fraction at t/2", at(0.5 * t, 0.5).leaflet as f64, 0.45, 0.55);
        assert_eq!(at(0.5 * t + 0.3, 0.5).leaflet, 0.0);
        // Wall and myocardium on a radial line at mid-sinus height through a sinus centre.
        let p = &ph.geometry.params;
        let (phi, z) = (1.0f64, 8.0);
        let (radius, _) = crate::wall::wall_radius(p, &ph.geometry.cusps, phi, z);
        let f = ph.geometry.dilation(state).factor(z, p.sinus_height);
        let radial = |r: f64| motion.valve_to_world(&Point3::new(r * phi.cos(), r * phi.sin(), z));
        let inside = anatomy.tissue_at(&radial(f * radius - 1.5), 0.5);
        assert_eq!((inside.wall, inside.myocardium), (0.0, 0.0));
        assert_eq!(anatomy.tissue_at(&radial(f * radius + 1.0), 0.5).wall, 1.0);
        let muscle = anatomy.tissue_at(&radial(f * radius + p.wall_thickness + 5.0), 0.5);
        assert_eq!((muscle.wall, muscle.myocardium), (0.0, 1.0));
        // Blood on the axis in the LVOT.
        let blood = anatomy.tissue_at(&motion.valve_to_world(&Point3::new(0.0, 0.0, -5.0)), 0.5);
        assert_eq!((blood.leaflet, blood.wall, blood.myocardium), (0.0, 0.0, 0.0));
        let (origin, axis) = anatomy.valve_axis();
        assert!((origin - motion.valve_to_world(&Point3::origin())).norm() < 1e-12);
        assert!((axis.norm() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn bad_parameters_are_named() {
    let mut spec = PhantomSpec::new(ValveType::Tav, Age::Adult);
    spec.params.coaptation_height = 12.0;
    let err = Phantom::build(&spec).unwrap_err().to_string();
    assert!(err.contains("coaptation_height"), "{err}");
    let mut spec = PhantomSpec::new(ValveType::Tav, Age::Adult);
    spec.params.thickness = f64::NAN;
    assert!(Phantom::build(&spec).unwrap_err().to_string().contains("thickness"));
    let mut spec = PhantomSpec::new(ValveType::Bav, Age::Adult);
    spec.params.bav_nonfused_angle_deg = 200.0;
    assert!(Phantom::build(&spec).unwrap_err().to_string().contains("bav_nonfused_angle_deg"));
    let mut spec = PhantomSpec::new(ValveType::Tav, Age::Adult);
    spec.motion.rotation_deg = [5.0, 2.0];
    assert!(Phantom::build(&spec).unwrap_err().to_string().contains("rotation_deg"));
    let mut spec = PhantomSpec::new(ValveType::Tav, Age::Adult);
    spec.radial_intervals = 1;
    assert!(Phantom::build(&spec).unwrap_err().to_string().contains("radial_intervals"));
}
