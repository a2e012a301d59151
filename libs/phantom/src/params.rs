//! Phantom parameters (PHANTOM.md §2.1, §2.3): valve type, age group and every length
//! of the parametric valve and root. All lengths in mm, angles in degrees.

use serde::Serialize;

use crate::phantom::PhantomError;

/// Valve morphology.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ValveType {
    /// Trileaflet: L, R, N over 120° each.
    Tav,
    /// Bicuspid Sievers type 1: L and R fused (with a raphe) against N.
    Bav,
    /// Unicuspid, unicommissural: one cusp over 360° with two vestigial raphes.
    Uav,
}

/// Age group: pediatric valves are the adult one scaled by `ValveParams::scale`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Age {
    Adult,
    Pediatric,
}

/// Default pediatric scale s = D_a / 25 mm with D_a = 18 mm (PHANTOM §2.1).
pub const PEDIATRIC_DEFAULT_SCALE: f64 = 0.72;

/// Every parameter of the valve and the root. Lengths are already scaled by `scale`
/// (except `thickness`, which is not scaled: 1.2 mm adult, 1.0 mm pediatric).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValveParams {
    pub valve_type: ValveType,
    pub age: Age,
    /// Isotropic length scale relative to the adult default (1 for adults).
    pub scale: f64,
    /// R_b: annulus (virtual basal ring) radius.
    pub annulus_radius: f64,
    /// R_c: commissure radius.
    pub commissure_radius: f64,
    /// H_c: commissure height above the nadir plane.
    pub commissure_height: f64,
    /// EH: effective height (closed free-edge centre above the nadir plane).
    pub effective_height: f64,
    /// h_c: coaptation height at the centre.
    pub coaptation_height: f64,
    /// δ: free-edge sag of the closed state.
    pub free_edge_sag: f64,
    /// b_c: closed belly sag toward the LV.
    pub closed_belly_sag: f64,
    /// g_o: open free edge inset from the commissure circle.
    pub open_free_edge_inset: f64,
    /// a_o: open free-edge centre drop below the commissure height.
    pub open_free_edge_drop: f64,
    /// b_o: open belly bow toward the sinus wall.
    pub open_belly_bow: f64,
    /// t: leaflet thickness (not scaled).
    pub thickness: f64,
    /// R_stj: sinotubular-junction radius.
    pub stj_radius: f64,
    /// B_s: sinus bulge beyond the frustum.
    pub sinus_bulge: f64,
    /// H_stj: sinus height (nadir → STJ).
    pub sinus_height: f64,
    pub wall_thickness: f64,
    /// Length of the LVOT cylinder below the nadir plane and of the ascending aorta
    /// above the STJ that the bounding box includes.
    pub lvot_length: f64,
    pub aorta_length: f64,
    /// Soft tissue (myocardium below the annulus, periaortic tissue above) outside the wall.
    pub myocardium_thickness: f64,
    /// BAV: angle of the non-fused (N) cusp, 180 symmetric, 140–160 asymmetric.
    pub bav_nonfused_angle_deg: f64,
    /// BAV: raphe (pseudo-commissure) height as a fraction of H_c (0.3–0.7).
    pub bav_raphe_height_fraction: f64,
    /// Raphe half-width w_r of the attachment bump (3–5°).
    pub raphe_width_deg: f64,
    /// BAV: open free edge pulled toward the axis by this fraction at the cusp centre
    /// (fish-mouth orifice instead of the trileaflet's near-circle).
    pub bav_open_inset: f64,
    /// BAV: belly sag of the fused cusp relative to b_c (a longer fused cusp).
    pub bav_fused_sag_factor: f64,
    /// UAV: vestigial raphe height as a fraction of H_c (≈ 0.3).
    pub uav_raphe_height_fraction: f64,
    /// UAV: length of the closed slit from the commissure, as a fraction of R_c
    /// (> 1: the slit passes the axis, an eccentric orifice).
    pub uav_slit_fraction: f64,
    /// UAV: open orifice (ellipse) area in mm² at adult scale (50–150 mm² = 0.5–1.5 cm²).
    pub uav_orifice_area_mm2: f64,
}

impl ValveParams {
    /// Defaults of PHANTOM §2.3 for the type and age (pediatric: s = 0.72, t = 1.0 mm).
    pub fn new(valve_type: ValveType, age: Age) -> Self {
        let adult = ValveParams {
            valve_type,
            age: Age::Adult,
            scale: 1.0,
            annulus_radius: 12.5,
            commissure_radius: 11.5,
            commissure_height: 17.0,
            effective_height: 9.5,
            coaptation_height: 4.5,
            free_edge_sag: 1.0,
            closed_belly_sag: 2.0,
            open_free_edge_inset: 0.8,
            open_free_edge_drop: 3.0,
            open_belly_bow: 1.5,
            thickness: 1.2,
            stj_radius: 12.5,
            sinus_bulge: 4.0,
            sinus_height: 19.0,
            wall_thickness: 2.0,
            lvot_length: 15.0,
            aorta_length: 15.0,
            myocardium_thickness: 10.0,
            bav_nonfused_angle_deg: 180.0,
            bav_raphe_height_fraction: 0.3,
            raphe_width_deg: 5.0,
            bav_open_inset: 0.4,
            bav_fused_sag_factor: 4.5,
            uav_raphe_height_fraction: 0.3,
            uav_slit_fraction: 1.3,
            uav_orifice_area_mm2: 100.0,
        };
        match age {
            Age::Adult => adult,
            Age::Pediatric => adult.scaled(PEDIATRIC_DEFAULT_SCALE, Age::Pediatric),
        }
    }

    /// A pediatric valve for an annulus diameter `annulus_diameter_mm` (s = D_a / 25).
    pub fn pediatric(valve_type: ValveType, annulus_diameter_mm: f64) -> Result<Self, PhantomError> {
        let s = annulus_diameter_mm / 25.0;
        if !(s.is_finite() && (0.3..=1.0).contains(&s)) {
            return Err(PhantomError::Parameter {
                name: "annulus_diameter_mm",
                value: annulus_diameter_mm,
                expected: "a pediatric annulus diameter in [7.5, 25] mm",
            });
        }
        Ok(ValveParams::new(valve_type, Age::Adult).scaled(s, Age::Pediatric))
    }

    /// The same valve with every length (not the thickness) multiplied by `s / self.scale`.
    fn scaled(mut self, s: f64, age: Age) -> Self {
        let k = s / self.scale;
        for x in [
            &mut self.annulus_radius,
            &mut self.commissure_radius,
            &mut self.commissure_height,
            &mut self.effective_height,
            &mut self.coaptation_height,
            &mut self.free_edge_sag,
            &mut self.closed_belly_sag,
            &mut self.open_free_edge_inset,
            &mut self.open_free_edge_drop,
            &mut self.open_belly_bow,
            &mut self.stj_radius,
            &mut self.sinus_bulge,
            &mut self.sinus_height,
            &mut self.lvot_length,
            &mut self.aorta_length,
            &mut self.myocardium_thickness,
        ] {
            *x *= k;
        }
        self.uav_orifice_area_mm2 *= k * k;
        self.scale = s;
        self.age = age;
        if age == Age::Pediatric {
            self.thickness = 1.0;
        }
        self
    }

    /// Checks the relations the equations rely on; names the first field that breaks one.
    pub fn validate(&self) -> Result<(), PhantomError> {
        let positive = [
            ("annulus_radius", self.annulus_radius),
            ("commissure_radius", self.commissure_radius),
            ("commissure_height", self.commissure_height),
            ("effective_height", self.effective_height),
            ("coaptation_height", self.coaptation_height),
            ("thickness", self.thickness),
            ("stj_radius", self.stj_radius),
            ("sinus_height", self.sinus_height),
            ("wall_thickness", self.wall_thickness),
            ("uav_orifice_area_mm2", self.uav_orifice_area_mm2),
            ("uav_slit_fraction", self.uav_slit_fraction),
            ("raphe_width_deg", self.raphe_width_deg),
        ];
        for (name, value) in positive {
            check(name, value, value > 0.0, "a positive finite value")?;
        }
        let non_negative = [
            ("free_edge_sag", self.free_edge_sag),
            ("closed_belly_sag", self.closed_belly_sag),
            ("open_free_edge_inset", self.open_free_edge_inset),
            ("open_free_edge_drop", self.open_free_edge_drop),
            ("open_belly_bow", self.open_belly_bow),
            ("sinus_bulge", self.sinus_bulge),
            ("lvot_length", self.lvot_length),
            ("aorta_length", self.aorta_length),
            ("myocardium_thickness", self.myocardium_thickness),
            ("bav_fused_sag_factor", self.bav_fused_sag_factor),
        ];
        for (name, value) in non_negative {
            check(name, value, value >= 0.0, "a finite value ≥ 0")?;
        }
        check(
            "commissure_radius",
            self.commissure_radius,
            self.commissure_radius <= self.annulus_radius,
            "≤ annulus_radius",
        )?;
        check(
            "effective_height",
            self.effective_height,
            self.effective_height < self.commissure_height,
            "< commissure_height",
        )?;
        check(
            "coaptation_height",
            self.coaptation_height,
            self.coaptation_height < self.effective_height,
            "< effective_height (the coaptation band must stay above the nadir plane)",
        )?;
        check("sinus_height", self.sinus_height, self.sinus_height > self.commissure_height, "> commissure_height")?;
        check(
            "bav_nonfused_angle_deg",
            self.bav_nonfused_angle_deg,
            (120.0..=180.0).contains(&self.bav_nonfused_angle_deg),
            "in [120, 180] degrees",
        )?;
        check(
            "bav_raphe_height_fraction",
            self.bav_raphe_height_fraction,
            (0.0..=0.9).contains(&self.bav_raphe_height_fraction),
            "in [0, 0.9]",
        )?;
        check(
            "uav_raphe_height_fraction",
            self.uav_raphe_height_fraction,
            (0.0..=0.9).contains(&self.uav_raphe_height_fraction),
            "in [0, 0.9]",
        )?;
        check("bav_open_inset", self.bav_open_inset, (0.0..0.9).contains(&self.bav_open_inset), "in [0, 0.9)")?;
        check(
            "uav_slit_fraction",
            self.uav_slit_fraction,
            self.uav_slit_fraction < 1.9,
            "< 1.9 (the slit must end inside the root)",
        )?;
        Ok(())
    }

    /// Largest inner radius of the root wall (the sinus of Valsalva).
    pub fn max_sinus_radius(&self) -> f64 {
        self.annulus_radius.max(self.stj_radius) + self.sinus_bulge
    }
}

fn check(name: &'static str, value: f64, ok: bool, expected: &'static str) -> Result<(), PhantomError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(PhantomError::Parameter { name, value, expected })
    }
}
