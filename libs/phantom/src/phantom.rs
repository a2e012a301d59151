//! A complete phantom: geometry, meshes of both states, motion, anatomy and ground truth.

use std::collections::BTreeMap;

use nalgebra::{Point3, Vector3};
use vt_mesh::TriMesh;

use crate::cusp::leaflet_labels;
use crate::leaflet::{ValveGeometry, ValveState};
use crate::leaflet_mesh::LeafletLayout;
use crate::motion::{Motion, MotionSpec};
use crate::params::{Age, ValveParams, ValveType};
use crate::state_anatomy::StateAnatomy;
use crate::truth::{strain_truth, StrainTruth};

/// Errors of phantom construction; each names the parameter or the part at fault.
#[derive(Debug, thiserror::Error)]
pub enum PhantomError {
    #[error("phantom parameter {name} = {value}: expected {expected}")]
    Parameter { name: &'static str, value: f64, expected: &'static str },
    #[error("phantom geometry: {0}")]
    Geometry(String),
    #[error(transparent)]
    Mesh(#[from] vt_mesh::MeshError),
}

/// What to build.
#[derive(Debug, Clone, PartialEq)]
pub struct PhantomSpec {
    pub params: ValveParams,
    /// Intervals along v (attachment → free edge); u follows (≈ 1.5× per 120°).
    /// 24 gives ≈ 0.7 mm edges on an adult valve.
    pub radial_intervals: usize,
    pub motion: MotionSpec,
}

impl PhantomSpec {
    pub fn new(valve_type: ValveType, age: Age) -> Self {
        PhantomSpec { params: ValveParams::new(valve_type, age), radial_intervals: 24, motion: MotionSpec::default() }
    }
}

/// A built phantom. Valve-frame meshes: z = 0 the nadir plane, +z toward the aorta (root
/// dilation applied to the open state if requested); world meshes: RAS mm after the pose
/// of the state. Both states have the same vertex and triangle order.
#[derive(Debug, Clone)]
pub struct Phantom {
    pub spec: PhantomSpec,
    pub geometry: ValveGeometry,
    pub layout: LeafletLayout,
    pub motion: Motion,
    pub open_valve_mesh: TriMesh,
    pub closed_valve_mesh: TriMesh,
    pub open_mesh: TriMesh,
    pub closed_mesh: TriMesh,
    /// Leaflet name → segmentation label (TAV {L:1,R:2,N:3}, BAV {LR:1,N:3}, UAV {U:1}).
    pub labels: BTreeMap<String, u16>,
    pub thickness_mm: f64,
    pub truth: StrainTruth,
}

impl Phantom {
    /// The annulus motion in the valve frame: closed − open position of every attached
    /// (hinge) vertex of the open valve mesh, zero elsewhere — the prescribed displacement
    /// for an FE closure of the open mid-surface.
    pub fn annulus_displacement(&self) -> Vec<Vector3<f64>> {
        let (open, closed) = (&self.open_valve_mesh, &self.closed_valve_mesh);
        open.vertices
            .iter()
            .zip(&closed.vertices)
            .zip(&open.boundary)
            .map(|((o, c), b)| if *b == vt_mesh::BoundaryTag::Attached { c - o } else { Vector3::zeros() })
            .collect()
    }

    pub fn build(spec: &PhantomSpec) -> Result<Self, PhantomError> {
        spec.params.validate()?;
        spec.motion.validate()?;
        let mut geometry = ValveGeometry::new(spec.params.clone());
        if let Some(d) = spec.motion.open_dilation {
            geometry.open_dilation = d;
        }
        let layout = LeafletLayout::new(&geometry, spec.radial_intervals)?;
        let open = layout.positions(&geometry, ValveState::Open);
        let closed = layout.positions(&geometry, ValveState::Closed);
        let truth = strain_truth(&geometry, &layout, &open, &closed)?;
        let p = &spec.params;
        let max_dilation = 1.0 + geometry.open_dilation.annulus.max(geometry.open_dilation.stj).max(0.0);
        let inner = p.max_sinus_radius() * max_dilation + p.wall_thickness + 1.0;
        let motion = Motion::draw(&spec.motion, (inner, inner + 8.0 * p.scale))?;
        let open_mesh = layout.mesh(&geometry, open.iter().map(|q| motion.open.valve_to_world(q)).collect())?;
        let closed_mesh = layout.mesh(&geometry, closed.iter().map(|q| motion.closed.valve_to_world(q)).collect())?;
        let open_valve_mesh = layout.mesh(&geometry, open)?;
        let closed_valve_mesh = layout.mesh(&geometry, closed)?;
        Ok(Phantom {
            spec: spec.clone(),
            labels: leaflet_labels(&geometry.cusps),
            thickness_mm: p.thickness,
            geometry,
            layout,
            motion,
            open_valve_mesh,
            closed_valve_mesh,
            open_mesh,
            closed_mesh,
            truth,
        })
    }

    /// Leaflet mesh of a state in world space.
    pub fn mesh(&self, state: ValveState) -> &TriMesh {
        match state {
            ValveState::Open => &self.open_mesh,
            ValveState::Closed => &self.closed_mesh,
        }
    }

    /// Leaflet mesh of a state in its valve frame.
    pub fn valve_mesh(&self, state: ValveState) -> &TriMesh {
        match state {
            ValveState::Open => &self.open_valve_mesh,
            ValveState::Closed => &self.closed_valve_mesh,
        }
    }

    /// The anatomy (tissue at world points) of a state.
    pub fn anatomy(&self, state: ValveState) -> Result<StateAnatomy, PhantomError> {
        StateAnatomy::new(
            state,
            &self.spec.params,
            &self.geometry.cusps,
            self.geometry.dilation(state),
            self.motion.state(state),
            self.valve_mesh(state),
        )
    }

    /// World-space box (min, max corners) holding the root with its wall and surrounding
    /// tissue from −lvot_length to sinus_height + aorta_length along the valve axis.
    pub fn world_bounds(&self, state: ValveState) -> (Point3<f64>, Point3<f64>) {
        let p = &self.spec.params;
        let d = self.geometry.dilation(state);
        let f = 1.0 + d.annulus.max(d.stj).max(0.0);
        let r = p.max_sinus_radius() * f + p.wall_thickness + p.myocardium_thickness;
        let corners: Vec<Point3<f64>> = [-1.0, 1.0]
            .iter()
            .flat_map(|&x| [-1.0, 1.0].map(move |y| (x, y)))
            .flat_map(|(x, y)| {
                [-p.lvot_length, p.sinus_height + p.aorta_length].map(move |z| Point3::new(x * r, y * r, z))
            })
            .collect();
        let pad = self.motion.spec.warp_amplitude_mm * (state == ValveState::Closed) as u8 as f64;
        self.box_of(state, &corners, pad)
    }

    /// World-space box of the leaflets of a state.
    pub fn leaflet_world_bounds(&self, state: ValveState) -> (Point3<f64>, Point3<f64>) {
        let m = self.mesh(state);
        m.bounding_box().unwrap_or((Point3::origin(), Point3::origin()))
    }

    fn box_of(&self, state: ValveState, valve_points: &[Point3<f64>], pad: f64) -> (Point3<f64>, Point3<f64>) {
        let pose = &self.motion.state(state).pose;
        let first = pose * valve_points[0];
        let (lo, hi) =
            valve_points.iter().map(|q| pose * q).fold((first, first), |(lo, hi), w| (lo.inf(&w), hi.sup(&w)));
        (lo - Vector3::repeat(pad), hi + Vector3::repeat(pad))
    }

    /// The case-manifest group: pediatric for any pediatric valve, else trileaflet for
    /// TAV and bicuspid for BAV and (the closest group) UAV.
    pub fn group(&self) -> vt_case::Group {
        match (self.spec.params.age, self.spec.params.valve_type) {
            (Age::Pediatric, _) => vt_case::Group::Pediatric,
            (Age::Adult, ValveType::Tav) => vt_case::Group::AdultTrileaflet,
            (Age::Adult, _) => vt_case::Group::AdultBicuspid,
        }
    }
}
