//! The entity paths of a run's stream (the blueprint, the tests and the README name them from here).

use crate::slices::Plane;

/// RAS millimetres (`ViewCoordinates::RIGHT_HAND_Z_UP`); every mesh lives below.
pub const WORLD: &str = "world";
/// The open valve's FE model (medial surface), leaflet colours.
pub const MEDIAL: &str = "world/medial";
/// The FE closure, animated on the `frame` and `sim_time` timelines.
pub const FE_CLOSURE: &str = "world/fe/closure";
/// The FE closure's last frame, static (the closed FE configuration, seen on every timeline).
pub const FE_FINAL: &str = "world/fe/final";
/// Strain of the tracked closed valve: `world/strain/<mode>/<measure>`.
pub const STRAIN: &str = "world/strain";
/// Per-leaflet strain statistics (markdown) and the value ranges of the colour scales.
pub const STATISTICS: &str = "statistics/table";
/// Mean strain per leaflet as bar charts: `statistics/<mode>/<measure>`.
pub const STATISTICS_BARS: &str = "statistics";
/// The colour bars of the strain maps: `scales/<mode>` (areal, effective, magnitude side by side).
pub const SCALES: &str = "scales";
/// The report's summary (markdown).
pub const REPORT: &str = "report";
/// Text logs: progress, step outcomes, errors.
pub const LOG: &str = "log";
/// Convergence curves (costs, residuals): `convergence/<step>/<stage>/<name>` on the `iteration` timeline.
pub const CONVERGENCE: &str = "convergence";
/// The solvers' other per-iteration values (level, load factor, time step, counts): `solver/<step>/<stage>/<name>`.
pub const SOLVER: &str = "solver";

/// The timelines.
pub const FRAME_TIMELINE: &str = "frame";
pub const SIM_TIME_TIMELINE: &str = "sim_time";
pub const ITERATION_TIMELINE: &str = "iteration";

/// The strain measures in the report figures' order, with their entity names.
pub const MEASURES: [&str; 3] = ["areal", "effective", "magnitude"];
/// The strain modes (vt-pipeline's exact kinematics and the paper's).
pub const MODES: [&str; 2] = ["exact", "paper"];

/// Which frame a slice shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    Open,
    Closed,
}

impl Frame {
    pub fn name(self) -> &'static str {
        match self {
            Frame::Open => "open",
            Frame::Closed => "closed",
        }
    }
}

/// `slices/<frame>/<plane>`: a 2D space with `image` and the overlays below it.
pub fn slice(frame: Frame, plane: Plane) -> String {
    format!("slices/{}/{}", frame.name(), plane.name())
}

/// `world/strain/<mode>/<measure>`.
pub fn strain_mesh(mode: &str, measure: &str) -> String {
    format!("{STRAIN}/{mode}/{measure}")
}

/// An entity path part from free text: lower-case letters, digits and `_`.
pub fn part(text: &str) -> String {
    let s: String =
        text.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect();
    if s.is_empty() {
        "_".to_string()
    } else {
        s
    }
}

/// `<root>/<step>/<stage>/<name>` (root [`CONVERGENCE`] or [`SOLVER`]).
pub fn series(root: &str, step: &str, stage: &str, name: &str) -> String {
    format!("{root}/{}/{}/{}", part(step), part(stage), part(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_plain() {
        assert_eq!(slice(Frame::Closed, Plane::Coronal), "slices/closed/coronal");
        assert_eq!(series(SOLVER, "fe", "static solve", "load factor"), "solver/fe/static_solve/load_factor");
        assert_eq!(part(""), "_");
    }
}
