//! Which cusps a valve has, where they sit and how each one is shaped (PHANTOM §2.1).
//!
//! Cusp k spans φ ∈ [start, start + width] between its commissures. Orientation: the
//! first commissure is at φ = 0 (the valve frame's +x axis); TAV cusps are L, R, N in
//! the order of increasing φ.

use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};

use crate::params::{ValveParams, ValveType};

/// A ridge of the attachment line: z_a += height · exp(−((φ − angle)/width)²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Raphe {
    pub angle: f64,
    pub height: f64,
    pub width: f64,
}

/// How the closed free edge lies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClosedShape {
    /// On the radial half-planes of the cusp's two commissures (TAV, BAV): the
    /// coaptation bands of neighbours share those planes, offset ±t/2 (PHANTOM §2.3).
    Sector,
    /// UAV: both halves of the free edge close onto one slit in the half-plane of the
    /// single commissure, from the commissure for `length` mm toward (and past) the axis.
    Slit { length: f64 },
}

/// How the open free edge lies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OpenShape {
    /// r = (R_c − g_o sin πu)(1 − inset·sin πu) at φ_a(u): inset 0 is the trileaflet
    /// near-circle of §2.3; inset > 0 is the BAV fish-mouth.
    Circle { inset: f64 },
    /// UAV: an ellipse through the commissure, along the slit (`length`, full axis) and
    /// across it (`width`): the eccentric stenotic orifice.
    Ellipse { length: f64, width: f64 },
}

/// One cusp (leaflet) of the valve.
#[derive(Debug, Clone, PartialEq)]
pub struct Cusp {
    /// Segmentation label (1 L, 2 R, 3 N; fused cusps share one).
    pub label: u16,
    /// Leaflet name for the manifest (L, R, N, LR, U).
    pub name: &'static str,
    /// θ_k (rad).
    pub start: f64,
    /// Δθ_k (rad).
    pub width: f64,
    pub raphes: Vec<Raphe>,
    pub closed: ClosedShape,
    pub open: OpenShape,
    /// Closed belly sag relative to b_c.
    pub belly_sag_factor: f64,
}

impl Cusp {
    /// φ at material coordinate u.
    pub fn angle_at(&self, u: f64) -> f64 {
        self.start + u * self.width
    }
}

/// The cusps of a valve, in order of increasing φ.
pub fn cusp_layout(p: &ValveParams) -> Vec<Cusp> {
    let w_r = p.raphe_width_deg.to_radians();
    match p.valve_type {
        ValveType::Tav => [(1, "L"), (2, "R"), (3, "N")]
            .iter()
            .enumerate()
            .map(|(k, &(label, name))| Cusp {
                label,
                name,
                start: TAU * k as f64 / 3.0,
                width: TAU / 3.0,
                raphes: Vec::new(),
                closed: ClosedShape::Sector,
                open: OpenShape::Circle { inset: 0.0 },
                belly_sag_factor: 1.0,
            })
            .collect(),
        ValveType::Bav => {
            // Sievers type 1, L–R fusion. The raphe is the old L–R commissure: in the middle
            // of the fused cusp, rising to a pseudo-commissure of h_r = fraction·H_c. The fused
            // cusp sags deeper (it is longer, geometric height ≈ 1.1–1.2× the N cusp); both
            // cusps close on the line through the two commissures (straight when Δθ_n = 180°,
            // bent at the axis otherwise). Open: a fish-mouth (free edges pulled toward the
            // commissure line) rather than the trileaflet near-circle.
            let nonfused = p.bav_nonfused_angle_deg.to_radians();
            let fused = TAU - nonfused;
            let open = OpenShape::Circle { inset: p.bav_open_inset };
            vec![
                Cusp {
                    label: 1,
                    name: "LR",
                    start: 0.0,
                    width: fused,
                    raphes: vec![Raphe {
                        angle: 0.5 * fused,
                        height: p.bav_raphe_height_fraction * p.commissure_height,
                        width: w_r,
                    }],
                    closed: ClosedShape::Sector,
                    open,
                    belly_sag_factor: p.bav_fused_sag_factor,
                },
                Cusp {
                    label: 3,
                    name: "N",
                    start: fused,
                    width: nonfused,
                    raphes: Vec::new(),
                    closed: ClosedShape::Sector,
                    open,
                    belly_sag_factor: 1.0,
                },
            ]
        }
        ValveType::Uav => {
            // Unicommissural: one commissure at φ = 0 (full height H_c), vestigial raphes
            // at 120° and 240° (h_r = fraction·H_c). Closed: the free edge folds onto a slit
            // in the commissure's half-plane; open: an ellipse along the slit with the
            // prescribed (stenotic) area.
            let length = p.uav_slit_fraction * p.commissure_radius;
            let width = 4.0 * p.uav_orifice_area_mm2 / (PI * length);
            let raphe = |deg: f64| Raphe {
                angle: deg.to_radians(),
                height: p.uav_raphe_height_fraction * p.commissure_height,
                width: w_r,
            };
            vec![Cusp {
                label: 1,
                name: "U",
                start: 0.0,
                width: TAU,
                raphes: vec![raphe(120.0), raphe(240.0)],
                closed: ClosedShape::Slit { length },
                open: OpenShape::Ellipse { length, width },
                belly_sag_factor: 1.0,
            }]
        }
    }
}

/// Leaflet name → label, for the case manifest (`leaflet_labels`).
pub fn leaflet_labels(cusps: &[Cusp]) -> BTreeMap<String, u16> {
    cusps.iter().map(|c| (c.name.to_string(), c.label)).collect()
}
