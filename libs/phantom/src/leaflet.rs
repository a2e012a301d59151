//! The leaflet surfaces x(k, u, v) in the open and closed states (PHANTOM §2.2–2.3), in
//! the valve frame of each state: z = 0 the nadir plane, +z toward the aorta.
//!
//! Point (k, u, v) is the same material point in both states. The closed map has two
//! creases: the kink at the cusp centre u = 0.5 (the free edge turns from one commissure
//! plane to the other) and the belly/band edge v = v_b(u) (the coaptation line);
//! [`ValveGeometry::region`] tells on which side of them a point lies, so derivatives are
//! never taken across them.
//!
//! Orientation: x_u × x_v points to the aortic side in both states (closed: up, out of
//! the cup; open: toward the sinus wall), so triangles (i,j),(i+1,j),(i+1,j+1) face the aorta.

use std::f64::consts::PI;

use nalgebra::{Point3, Vector3};
use serde::Serialize;

use crate::bezier::QuadraticBezier;
use crate::cusp::{cusp_layout, ClosedShape, Cusp, OpenShape};
use crate::params::ValveParams;

/// The two cardiac states of the phantom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ValveState {
    /// Mid-systole (the reference configuration of the strain).
    Open,
    /// Mid-diastole.
    Closed,
}

/// Radial dilation of the root in one state: x, y scaled by
/// f(z) = 1 + annulus + (stj − annulus)·clamp(z / H_stj, 0, 1) (PHANTOM §2.5).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct RadialDilation {
    /// Relative enlargement at the annulus (0.0–0.05 in systole).
    pub annulus: f64,
    /// Relative enlargement at the STJ (0.05–0.10 in systole).
    pub stj: f64,
}

impl RadialDilation {
    pub fn factor(&self, z: f64, sinus_height: f64) -> f64 {
        1.0 + self.annulus + (self.stj - self.annulus) * (z / sinus_height).clamp(0.0, 1.0)
    }
}

/// The parametric valve: parameters, cusps and the per-state root dilation.
#[derive(Debug, Clone, PartialEq)]
pub struct ValveGeometry {
    pub params: ValveParams,
    pub cusps: Vec<Cusp>,
    pub open_dilation: RadialDilation,
    pub closed_dilation: RadialDilation,
}

/// The closed-state construction points of one u (PHANTOM §2.3).
struct ClosedSection {
    belly: QuadraticBezier,
    band_bottom: Point3<f64>,
    band_top: Point3<f64>,
    belly_fraction: f64,
}

fn radial(phi: f64) -> Vector3<f64> {
    Vector3::new(phi.cos(), phi.sin(), 0.0)
}

fn tangential(phi: f64) -> Vector3<f64> {
    Vector3::new(-phi.sin(), phi.cos(), 0.0)
}

impl ValveGeometry {
    /// The valve of `params` without dilation.
    pub fn new(params: ValveParams) -> Self {
        let cusps = cusp_layout(&params);
        ValveGeometry {
            params,
            cusps,
            open_dilation: RadialDilation::default(),
            closed_dilation: RadialDilation::default(),
        }
    }

    pub fn dilation(&self, state: ValveState) -> RadialDilation {
        match state {
            ValveState::Open => self.open_dilation,
            ValveState::Closed => self.closed_dilation,
        }
    }

    /// Attachment height z_a(u) including raphe ridges.
    pub fn attachment_height(&self, cusp: &Cusp, u: f64) -> f64 {
        let phi = cusp.angle_at(u);
        let base = self.params.commissure_height * (1.0 - (PI * u).sin());
        base + cusp.raphes.iter().map(|r| r.height * (-((phi - r.angle) / r.width).powi(2)).exp()).sum::<f64>()
    }

    /// Attachment point A(u) on the frustum (undilated).
    pub fn attachment(&self, cusp: &Cusp, u: f64) -> Point3<f64> {
        let p = &self.params;
        let z = self.attachment_height(cusp, u);
        let r = p.annulus_radius + (p.commissure_radius - p.annulus_radius) * z / p.commissure_height;
        Point3::from(radial(cusp.angle_at(u)) * r + Vector3::z() * z)
    }

    /// x(k, u, v) in the valve frame of `state` (dilation applied).
    pub fn point(&self, state: ValveState, k: usize, u: f64, v: f64) -> Point3<f64> {
        let cusp = &self.cusps[k];
        let u = u.clamp(0.0, 1.0);
        let v = v.clamp(0.0, 1.0);
        let x = match state {
            ValveState::Open => self.open_point(cusp, u, v),
            ValveState::Closed => self.closed_point(cusp, u, v),
        };
        let f = self.dilation(state).factor(x.z, self.params.sinus_height);
        Point3::new(f * x.x, f * x.y, x.z)
    }

    /// Which smooth piece of the map (k, u, v) lies in: points with the same region can be
    /// differenced. Open maps are smooth: always 0.
    pub fn region(&self, state: ValveState, k: usize, u: f64, v: f64) -> u8 {
        match state {
            ValveState::Open => 0,
            ValveState::Closed => {
                let section = self.closed_section(&self.cusps[k], u.clamp(0.0, 1.0));
                (u < 0.5) as u8 * 2 + (v < section.belly_fraction) as u8
            }
        }
    }

    /// Belly fraction v_b(u) of the closed state (PHANTOM §2.3).
    pub fn belly_fraction(&self, k: usize, u: f64) -> f64 {
        self.closed_section(&self.cusps[k], u.clamp(0.0, 1.0)).belly_fraction
    }

    /// The closed free-edge point F_c(u).
    /// s(u): 1 at the commissure, 0 where the free edge meets its partner at the centre.
    /// Sector cusps: |1 − 2u| (§2.3). The UAV slit uses 1 − (arclength fraction of the open
    /// free edge from the commissure to u, per half): the closed free edge then advances
    /// along the slit as the open one does around its ellipse, so closure does not
    /// compress the leaflet circumferentially in one place and stretch it in another
    /// (a linear s compresses the mid-belly by ~20 %, cos²πu folds the slit end to a point).
    fn closure_s(&self, cusp: &Cusp, u: f64) -> f64 {
        match cusp.closed {
            ClosedShape::Sector => (1.0 - 2.0 * u).abs(),
            ClosedShape::Slit { .. } => {
                let half = u.min(1.0 - u);
                1.0 - self.open_free_edge_length(cusp, half) / self.open_free_edge_length(cusp, 0.5)
            }
        }
    }

    /// Length of the open free edge from u = 0 to `u` (Gauss–Legendre on the exact speed).
    fn open_free_edge_length(&self, cusp: &Cusp, u: f64) -> f64 {
        let speed = |x: f64| {
            let p = &self.params;
            let (l, w) = match cusp.open {
                OpenShape::Ellipse { length, width } => (length, width),
                OpenShape::Circle { .. } => (0.0, 0.0),
            };
            let radial = -l * PI * (2.0 * PI * x).sin();
            let across = w * PI * (2.0 * PI * x).cos();
            let vertical = -p.open_free_edge_drop * PI * (PI * x).cos();
            (radial * radial + across * across + vertical * vertical).sqrt()
        };
        crate::bezier::integrate(&speed, 0.0, u)
    }

    fn closed_free_edge(&self, cusp: &Cusp, u: f64) -> Point3<f64> {
        let p = &self.params;
        let s = self.closure_s(cusp, u);
        let z = p.effective_height + (p.commissure_height - p.effective_height) * s - p.free_edge_sag * (PI * s).sin();
        let horizontal = match cusp.closed {
            ClosedShape::Sector => {
                let phi_f = if u < 0.5 { cusp.start } else { cusp.start + cusp.width };
                let d = p.thickness / (2.0 * (0.5 * cusp.width).sin());
                let bisector = radial(cusp.start + 0.5 * cusp.width);
                radial(phi_f) * (p.commissure_radius * s) + bisector * ((1.0 - s * s) * d)
            }
            ClosedShape::Slit { length } => {
                // Both halves close onto the commissure's half-plane; the u < 0.5 half (whose
                // attachment lies at φ > θ0) on the +φ side. The offset vanishes at the
                // commissure and at the slit end, where the free edge folds over.
                let x = length * (1.0 - s);
                let offset = 0.5 * p.thickness * (2.0 * PI * u).sin();
                radial(cusp.start) * (p.commissure_radius - x) + tangential(cusp.start) * offset
            }
        };
        Point3::from(horizontal + Vector3::z() * z)
    }

    fn closed_section(&self, cusp: &Cusp, u: f64) -> ClosedSection {
        let p = &self.params;
        let s = self.closure_s(cusp, u);
        let a = self.attachment(cusp, u);
        let top = self.closed_free_edge(cusp, u);
        let h = p.coaptation_height * (1.0 - s * s);
        let bottom = top - Vector3::z() * h;
        let control = Point3::from((a.coords + bottom.coords) * 0.5)
            - Vector3::z() * (p.closed_belly_sag * self.sag_factor(cusp, u) * (PI * u).sin());
        let belly = QuadraticBezier { p0: a, p1: control, p2: bottom };
        let length = belly.length();
        let belly_fraction = if length + h > 1e-12 { length / (length + h) } else { 1.0 };
        ClosedSection { belly, band_bottom: bottom, band_top: top, belly_fraction }
    }

    /// Belly-sag factor at u: the cusp's factor, tapered back to 1 beside a raphe. A deep
    /// sag right at the ridge would make the closed leaflet hang down from the steep flanks
    /// of the raised attachment while the open one climbs along them: an extreme shear
    /// (E ≈ 40) no tissue shows. The taper is 2 w_r wide, so the cusp stays long elsewhere.
    fn sag_factor(&self, cusp: &Cusp, u: f64) -> f64 {
        let phi = cusp.angle_at(u);
        let near = cusp.raphes.iter().map(|r| (-((phi - r.angle) / (2.0 * r.width)).powi(2)).exp()).fold(0.0, f64::max);
        cusp.belly_sag_factor + (1.0 - cusp.belly_sag_factor) * near
    }

    /// Ridge height seen with twice the raphe width (0 on cusps without a raphe).
    fn raphe_shoulder(&self, cusp: &Cusp, u: f64) -> f64 {
        let phi = cusp.angle_at(u);
        cusp.raphes.iter().map(|r| r.height * (-((phi - r.angle) / (2.0 * r.width)).powi(2)).exp()).sum()
    }

    fn closed_point(&self, cusp: &Cusp, u: f64, v: f64) -> Point3<f64> {
        let section = self.closed_section(cusp, u);
        let vb = section.belly_fraction;
        if v <= vb {
            section.belly.at_length_fraction(if vb > 0.0 { v / vb } else { 0.0 })
        } else {
            let f = (v - vb) / (1.0 - vb);
            section.band_bottom + (section.band_top - section.band_bottom) * f
        }
    }

    /// The open free-edge point F_o(u).
    pub fn open_free_edge(&self, cusp: &Cusp, u: f64) -> Point3<f64> {
        let p = &self.params;
        let sin = (PI * u).sin();
        let z = p.commissure_height - p.open_free_edge_drop * sin;
        let horizontal = match cusp.open {
            OpenShape::Circle { inset } => {
                radial(cusp.angle_at(u)) * ((p.commissure_radius - p.open_free_edge_inset * sin) * (1.0 - inset * sin))
            }
            OpenShape::Ellipse { length, width } => {
                radial(cusp.start) * (p.commissure_radius - length * sin * sin)
                    + tangential(cusp.start) * (0.5 * width * (2.0 * PI * u).sin())
            }
        };
        Point3::from(horizontal + Vector3::z() * z)
    }

    fn open_point(&self, cusp: &Cusp, u: f64, v: f64) -> Point3<f64> {
        let a = self.attachment(cusp, u);
        let f = self.open_free_edge(cusp, u);
        // Trileaflet and bicuspid bellies bow toward the sinus wall (§2.3). The stenotic
        // unicuspid opens as a dome: its belly bows toward the aorta instead; bowing it out
        // to the wall would put the open belly far outside the closed one and compress the
        // leaflet circumferentially by ~20 % on closure.
        let bow = match cusp.open {
            OpenShape::Circle { .. } => radial(cusp.angle_at(u)),
            OpenShape::Ellipse { .. } => Vector3::z(),
        };
        // Beside a raphe the attachment climbs steeply; lowering the control point by the
        // (widened) ridge height makes the open leaflet leave the ridge across its flank
        // rather than along it, as the closed one does. Without this the open radial and
        // circumferential tangents are nearly parallel there and closure shears the tissue
        // by an implausible amount (E ≈ 15).
        let control = Point3::from((a.coords + f.coords) * 0.5) + bow * (self.params.open_belly_bow * (PI * u).sin())
            - Vector3::z() * self.raphe_shoulder(cusp, u);
        QuadraticBezier { p0: a, p1: control, p2: f }.at_length_fraction(v)
    }

    /// ∂x/∂u and ∂x/∂v at (k, u, v) by second-order finite differences that stay inside
    /// the smooth piece of the point (central where possible, one-sided at creases).
    pub fn tangents(&self, state: ValveState, k: usize, u: f64, v: f64) -> (Vector3<f64>, Vector3<f64>) {
        const H: f64 = 1e-5;
        let region = self.region(state, k, u, v);
        let at = |uu: f64, vv: f64| self.point(state, k, uu, vv);
        let same = |uu: f64, vv: f64| {
            (0.0..=1.0).contains(&uu) && (0.0..=1.0).contains(&vv) && self.region(state, k, uu, vv) == region
        };
        let diff = |du: f64, dv: f64| {
            let x0 = at(u, v);
            if same(u + du, v + dv) && same(u - du, v - dv) {
                (at(u + du, v + dv) - at(u - du, v - dv)) / (2.0 * H)
            } else if same(u + 2.0 * du, v + 2.0 * dv) {
                (at(u + du, v + dv).coords * 4.0 - at(u + 2.0 * du, v + 2.0 * dv).coords - x0.coords * 3.0) / (2.0 * H)
            } else {
                (x0.coords * 3.0 - at(u - du, v - dv).coords * 4.0 + at(u - 2.0 * du, v - 2.0 * dv).coords) / (2.0 * H)
            }
        };
        (diff(H, 0.0), diff(0.0, H))
    }
}
