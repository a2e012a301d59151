//! Placement in world space and the motion between the two frames (PHANTOM §2.5).
//!
//! Each state has a rigid pose (valve frame → world RAS mm). The open pose tilts the valve
//! axis by a few degrees about world x (like a TEE view) and puts the nadir-plane centre
//! at `centre`. The closed pose adds the between-frame motion about the nadir centre:
//! a rotation of 2–5° about a random axis and a shift of 3–10 mm along the valve axis
//! (toward the aorta: the base moves back up in diastole), drawn from the seed. The
//! closed state also gets a smooth non-rigid warp of the surroundings (≤ 1–2 mm), zero
//! inside the root wall, so that rigid registration cannot be perfect while the valve
//! itself moves rigidly. Root dilation (systolic enlargement) is part of the open
//! geometry, see [`crate::leaflet::RadialDilation`].

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::leaflet::{RadialDilation, ValveState};
use crate::phantom::PhantomError;

/// What motion to draw, and from which seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionSpec {
    pub seed: u64,
    /// Axial shift between the frames is drawn uniformly from this range (mm).
    pub axial_shift_mm: [f64; 2],
    /// Rotation angle between the frames, drawn from this range (degrees).
    pub rotation_deg: [f64; 2],
    /// Tilt of the valve axis from world +z about world x (degrees).
    pub tilt_deg: f64,
    /// World position of the nadir-plane centre in the open frame.
    pub centre: [f64; 3],
    /// Systolic (open-state) root dilation; None: both states the same size.
    pub open_dilation: Option<RadialDilation>,
    /// Amplitude of the closed-state warp of the surroundings (mm); 0 disables it.
    pub warp_amplitude_mm: f64,
}

impl Default for MotionSpec {
    fn default() -> Self {
        MotionSpec {
            seed: 0,
            axial_shift_mm: [3.0, 10.0],
            rotation_deg: [2.0, 5.0],
            tilt_deg: 5.0,
            centre: [0.0, 0.0, 0.0],
            open_dilation: None,
            warp_amplitude_mm: 1.0,
        }
    }
}

impl MotionSpec {
    pub fn validate(&self) -> Result<(), PhantomError> {
        let range = |name: &'static str, r: [f64; 2], hi: f64| {
            if r[0].is_finite() && r[1].is_finite() && 0.0 <= r[0] && r[0] <= r[1] && r[1] <= hi {
                Ok(())
            } else {
                Err(PhantomError::Parameter {
                    name,
                    value: r[1],
                    expected: "a range [lo, hi] with 0 ≤ lo ≤ hi (shift ≤ 30 mm, rotation ≤ 30°)",
                })
            }
        };
        range("axial_shift_mm", self.axial_shift_mm, 30.0)?;
        range("rotation_deg", self.rotation_deg, 30.0)?;
        if !(self.tilt_deg.is_finite() && self.tilt_deg.abs() <= 45.0) {
            return Err(PhantomError::Parameter {
                name: "tilt_deg", value: self.tilt_deg, expected: "|tilt| ≤ 45°"
            });
        }
        if !(self.warp_amplitude_mm.is_finite() && (0.0..=3.0).contains(&self.warp_amplitude_mm)) {
            return Err(PhantomError::Parameter {
                name: "warp_amplitude_mm",
                value: self.warp_amplitude_mm,
                expected: "in [0, 3] mm (a small warp keeps it invertible)",
            });
        }
        if let Some(d) = self.open_dilation {
            for (name, value) in [("open_dilation.annulus", d.annulus), ("open_dilation.stj", d.stj)] {
                if !(value.is_finite() && (-0.2..=0.3).contains(&value)) {
                    return Err(PhantomError::Parameter {
                        name,
                        value,
                        expected: "a relative enlargement in [-0.2, 0.3]",
                    });
                }
            }
        }
        if !self.centre.iter().all(|c| c.is_finite()) {
            return Err(PhantomError::Parameter { name: "centre", value: f64::NAN, expected: "finite coordinates" });
        }
        Ok(())
    }
}

/// One sinusoidal mode of the warp: amplitude · sin(k · q + phase).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WarpMode {
    pub amplitude: [f64; 3],
    pub wavevector: [f64; 3],
    pub phase: f64,
}

/// Smooth displacement of the surroundings in the valve frame: Σ modes, faded in with a
/// smoothstep between `inner_radius` and `outer_radius` from the valve axis (zero on the
/// valve and the root wall).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warp {
    pub modes: Vec<WarpMode>,
    pub inner_radius: f64,
    pub outer_radius: f64,
}

impl Warp {
    pub fn displacement(&self, q: &Point3<f64>) -> Vector3<f64> {
        let r = q.x.hypot(q.y);
        let t = ((r - self.inner_radius) / (self.outer_radius - self.inner_radius)).clamp(0.0, 1.0);
        let window = t * t * (3.0 - 2.0 * t);
        if window == 0.0 {
            return Vector3::zeros();
        }
        let mut d = Vector3::zeros();
        for m in &self.modes {
            let k = Vector3::from(m.wavevector);
            d += Vector3::from(m.amplitude) * (k.dot(&q.coords) + m.phase).sin();
        }
        d * window
    }

    /// The q with q + d(q) = y (fixed point; |∇d| < 1/2 for the amplitudes allowed).
    pub fn invert(&self, y: &Point3<f64>) -> Point3<f64> {
        let mut q = *y;
        for _ in 0..30 {
            let next = y - self.displacement(&q);
            let step = (next - q).norm();
            q = next;
            if step < 1e-10 {
                break;
            }
        }
        q
    }
}

/// Valve frame → world for one state.
#[derive(Debug, Clone, PartialEq)]
pub struct StateMotion {
    pub pose: Isometry3<f64>,
    pub warp: Option<Warp>,
}

impl StateMotion {
    pub fn valve_to_world(&self, q: &Point3<f64>) -> Point3<f64> {
        let warped = match &self.warp {
            Some(w) => q + w.displacement(q),
            None => *q,
        };
        self.pose * warped
    }

    pub fn world_to_valve(&self, y: &Point3<f64>) -> Point3<f64> {
        let q = self.pose.inverse_transform_point(y);
        match &self.warp {
            Some(w) => w.invert(&q),
            None => q,
        }
    }

    /// World direction of a valve-frame direction (the warp is zero on the valve).
    pub fn direction_to_world(&self, d: &Vector3<f64>) -> Vector3<f64> {
        self.pose.rotation * d
    }
}

/// The ground-truth motion of a phantom.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    pub spec: MotionSpec,
    pub open: StateMotion,
    pub closed: StateMotion,
    /// Shift along the valve axis (mm) and rotation (degrees, about `rotation_axis`
    /// through the nadir-plane centre) drawn from the seed.
    pub axial_shift_mm: f64,
    pub rotation_deg: f64,
    pub rotation_axis: Vector3<f64>,
}

/// Serialisable form of the motion (for truth files).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionTruth {
    pub axial_shift_mm: f64,
    pub rotation_deg: f64,
    pub rotation_axis: [f64; 3],
    /// Valve frame → world per state: x_world = R x + t (then the warp, outside the root).
    pub open_pose: RigidTruth,
    pub closed_pose: RigidTruth,
    /// World open → world closed for points of the valve: closed_pose ∘ open_pose⁻¹.
    pub open_to_closed: RigidTruth,
    pub closed_warp: Option<Warp>,
    pub open_dilation: Option<RadialDilation>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RigidTruth {
    /// Row-major rotation matrix.
    pub rotation: [[f64; 3]; 3],
    pub translation: [f64; 3],
}

impl RigidTruth {
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        let m = iso.rotation.to_rotation_matrix();
        let m = m.matrix();
        RigidTruth {
            rotation: [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]),
            translation: [iso.translation.x, iso.translation.y, iso.translation.z],
        }
    }
}

impl Motion {
    /// Draws the motion from `spec.seed`; `warp_radii` are the inner/outer radii of the
    /// warp window (outside the root wall).
    pub fn draw(spec: &MotionSpec, warp_radii: (f64, f64)) -> Result<Self, PhantomError> {
        spec.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        let uniform = |rng: &mut ChaCha8Rng, r: [f64; 2]| if r[1] > r[0] { rng.gen_range(r[0]..r[1]) } else { r[0] };
        let tilt = Rotation3::from_axis_angle(&Vector3::x_axis(), spec.tilt_deg.to_radians());
        let centre = Vector3::from(spec.centre);
        let open_pose = Isometry3::from_parts(Translation3::from(centre), UnitQuaternion::from_rotation_matrix(&tilt));
        let axial_shift_mm = uniform(&mut rng, spec.axial_shift_mm);
        let rotation_deg = uniform(&mut rng, spec.rotation_deg);
        let axis = loop {
            let a = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
            if (0.1..=1.0).contains(&a.norm()) {
                break a.normalize();
            }
        };
        let valve_axis = tilt * Vector3::z();
        let rotation = UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), rotation_deg.to_radians());
        // Rotate about the nadir centre, then shift along the (open) valve axis.
        let about_centre = Isometry3::from_parts(Translation3::from(centre), rotation)
            * Isometry3::from_parts(Translation3::from(-centre), UnitQuaternion::identity());
        let shift = Isometry3::from_parts(Translation3::from(valve_axis * axial_shift_mm), UnitQuaternion::identity());
        let closed_pose = shift * about_centre * open_pose;
        let warp = (spec.warp_amplitude_mm > 0.0).then(|| draw_warp(&mut rng, spec.warp_amplitude_mm, warp_radii));
        Ok(Motion {
            spec: spec.clone(),
            open: StateMotion { pose: open_pose, warp: None },
            closed: StateMotion { pose: closed_pose, warp },
            axial_shift_mm,
            rotation_deg,
            rotation_axis: axis,
        })
    }

    pub fn state(&self, state: ValveState) -> &StateMotion {
        match state {
            ValveState::Open => &self.open,
            ValveState::Closed => &self.closed,
        }
    }

    pub fn truth(&self) -> MotionTruth {
        MotionTruth {
            axial_shift_mm: self.axial_shift_mm,
            rotation_deg: self.rotation_deg,
            rotation_axis: [self.rotation_axis.x, self.rotation_axis.y, self.rotation_axis.z],
            open_pose: RigidTruth::from_isometry(&self.open.pose),
            closed_pose: RigidTruth::from_isometry(&self.closed.pose),
            open_to_closed: RigidTruth::from_isometry(&(self.closed.pose * self.open.pose.inverse())),
            closed_warp: self.closed.warp.clone(),
            open_dilation: self.spec.open_dilation,
        }
    }
}

/// Three modes of wavelength 40–70 mm whose amplitudes sum to `amplitude`.
fn draw_warp(rng: &mut ChaCha8Rng, amplitude: f64, (inner, outer): (f64, f64)) -> Warp {
    let modes = (0..3)
        .map(|_| {
            let dir = |rng: &mut ChaCha8Rng| {
                let v = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
                if v.norm() > 1e-3 {
                    v.normalize()
                } else {
                    Vector3::x()
                }
            };
            let a = dir(rng) * (amplitude / 3.0);
            let wavelength: f64 = rng.gen_range(40.0..70.0);
            let k = dir(rng) * (std::f64::consts::TAU / wavelength);
            WarpMode {
                amplitude: [a.x, a.y, a.z],
                wavevector: [k.x, k.y, k.z],
                phase: rng.gen_range(0.0..std::f64::consts::TAU),
            }
        })
        .collect();
    Warp { modes, inner_radius: inner, outer_radius: outer }
}
