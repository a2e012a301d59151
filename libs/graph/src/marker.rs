//! The strain map of the tracked closed valve as a `visualization_msgs/Marker` (issue 8,
//! Foxglove): a TRIANGLE_LIST with the tracked mesh's three corners per triangle and each
//! corner in its triangle's strain colour — the colour map and range of the report's strain
//! figure of the same measure (`vt_report::standard_strain_maps`: areal on the diverging map
//! over ± the 98th percentile of |ε|, effective and magnitude on viridis over one shared
//! [0, 98th percentile]). Frame `ras` like every case message, identity pose, scale 1 (the
//! points are RAS millimetres as they are).
//!
//! The marker has a `std_msgs/Header`, not a case header: it belongs to the strain result
//! whose stamp it carries (`header.stamp` = the strain message's stamp, `ns` = the case id),
//! which is how the audit finds the strain result it re-computes the marker from. So the
//! marker is a pure function of the tracking and strain messages, bit for bit.

use vt_msgs::{ColorRGBA, Header, Marker, Point, Pose, Quaternion, StrainField, StrainResult, TrackingResult, Vector3};

use crate::context::FRAME_ID;
use crate::GraphError;

/// Which strain the marker shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MarkerMeasure {
    /// Areal strain (the report's first map).
    #[default]
    Areal,
    Effective,
    GlMagnitude,
}

/// What the strain marker shows: a measure of the exact or the paper strain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MarkerStyle {
    pub measure: MarkerMeasure,
    /// The paper's strain mode instead of the exact one.
    pub paper: bool,
}

/// The strain marker of a case (see the module docs); `None` when the strain step did not
/// succeed (nothing to show). Errors name the field when the tracked mesh and the strain
/// do not fit together.
pub fn strain_marker(
    tracking: &TrackingResult,
    strain: &StrainResult,
    style: MarkerStyle,
) -> Result<Option<Marker>, GraphError> {
    if !strain.outcome.ok || !tracking.outcome.ok {
        return Ok(None);
    }
    let field = if style.paper { &strain.paper } else { &strain.exact };
    let values = measure_values(field, style.measure);
    let mesh = &tracking.tracked;
    let triangles = mesh.triangles.len() / 3;
    if mesh.triangles.len() % 3 != 0 || values.len() != triangles {
        return Err(GraphError::Inconsistent(format!(
            "strain {} of the {} mode has {} values, the tracked mesh {} triangle indices",
            measure_name(style.measure),
            field.mode,
            values.len(),
            mesh.triangles.len()
        )));
    }
    let maps = vt_report::standard_strain_maps(&field.areal, &field.effective, &field.gl_magnitude, &field.mode);
    let scale = maps[match style.measure {
        MarkerMeasure::Areal => 0,
        MarkerMeasure::Effective => 1,
        MarkerMeasure::GlMagnitude => 2,
    }]
    .scale;
    let vertex = |index: u32| -> Result<Point, GraphError> {
        let i = index as usize * 3;
        match mesh.vertices.get(i..i + 3) {
            Some(v) => Ok(Point { x: v[0], y: v[1], z: v[2] }),
            None => Err(GraphError::malformed::<TrackingResult>(
                "tracked.triangles",
                format!("vertex {index} of {}", mesh.vertices.len() / 3),
            )),
        }
    };
    let mut points = Vec::with_capacity(mesh.triangles.len());
    let mut colors = Vec::with_capacity(mesh.triangles.len());
    for (corners, &value) in mesh.triangles.chunks_exact(3).zip(values) {
        let colour = rgba(scale.colour(value));
        for &corner in corners {
            points.push(vertex(corner)?);
            colors.push(colour.clone());
        }
    }
    Ok(Some(Marker {
        header: Header { stamp: strain.header.header.stamp.clone(), frame_id: FRAME_ID.to_string() },
        ns: strain.header.case_id.clone(),
        id: 0,
        r#type: Marker::TRIANGLE_LIST,
        action: Marker::ADD,
        pose: Pose { position: Point::default(), orientation: Quaternion::IDENTITY },
        scale: Vector3 { x: 1.0, y: 1.0, z: 1.0 },
        color: ColorRGBA { r: 1.0, g: 1.0, b: 1.0, a: 1.0 },
        points,
        colors,
        ..Default::default()
    }))
}

fn measure_values(field: &StrainField, measure: MarkerMeasure) -> &[f64] {
    match measure {
        MarkerMeasure::Areal => &field.areal,
        MarkerMeasure::Effective => &field.effective,
        MarkerMeasure::GlMagnitude => &field.gl_magnitude,
    }
}

fn measure_name(measure: MarkerMeasure) -> &'static str {
    match measure {
        MarkerMeasure::Areal => "areal",
        MarkerMeasure::Effective => "effective",
        MarkerMeasure::GlMagnitude => "gl_magnitude",
    }
}

/// An 8-bit colour as ROS's [0, 1] floats, opaque.
fn rgba([r, g, b]: [u8; 3]) -> ColorRGBA {
    let unit = |c: u8| f32::from(c) / 255.0;
    ColorRGBA { r: unit(r), g: unit(g), b: unit(b), a: 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_msgs::{StepOutcome, TriangleMesh};

    /// Two triangles sharing an edge, strain 0.1 and −0.3.
    fn inputs() -> (TrackingResult, StrainResult) {
        let ok = StepOutcome { ok: true, ..Default::default() };
        let tracked = TriangleMesh {
            vertices: vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 2.0],
            triangles: vec![0, 1, 2, 1, 3, 2],
            ..Default::default()
        };
        let tracking = TrackingResult { outcome: ok.clone(), tracked, ..Default::default() };
        let field = |mode: &str| StrainField {
            mode: mode.into(),
            areal: vec![0.1, -0.3],
            gl_magnitude: vec![0.2, 0.4],
            effective: vec![0.0, 0.1],
        };
        let mut strain =
            StrainResult { outcome: ok, exact: field("exact"), paper: field("paper"), ..Default::default() };
        strain.header.case_id = "c1".into();
        strain.header.header.stamp = vt_msgs::Time { sec: 5, nanosec: 7 };
        (tracking, strain)
    }

    #[test]
    fn corners_carry_the_triangle_colour_of_the_figure_scale() {
        let (tracking, strain) = inputs();
        let m = strain_marker(&tracking, &strain, MarkerStyle::default()).unwrap().unwrap();
        assert_eq!((m.r#type, m.ns.as_str(), m.header.frame_id.as_str()), (11, "c1", "ras"));
        assert_eq!(m.header.stamp, strain.header.header.stamp);
        assert_eq!(m.points.len(), 6);
        assert_eq!(m.colors.len(), 6);
        assert_eq!(m.points[4], Point { x: 1.0, y: 1.0, z: 2.0 });
        // Areal: diverging over ±0.3 (98th percentile of |ε| of two values = the larger):
        // −0.3 is the map's blue end, 0.1 two thirds of the way from blue to red.
        let blue = rgba(vt_report::strain_scale(&[1.0], true).map.colour(0.0));
        assert_eq!(m.colors[3], blue);
        let expected = rgba(vt_report::strain_scale(&[0.3], true).map.colour((0.1 + 0.3) / 0.6));
        assert_eq!(m.colors[0], expected);
        assert_eq!(m.colors[0], m.colors[2]);
        assert_ne!(m.colors[0], m.colors[3]);
        // Effective: viridis over [0, 0.4] shared with the magnitude: 0 → the map's start.
        let style = MarkerStyle { measure: MarkerMeasure::Effective, paper: true };
        let e = strain_marker(&tracking, &strain, style).unwrap().unwrap();
        assert_eq!(e.colors[0], rgba(vt_report::strain_scale(&[1.0], false).map.colour(0.0)));
        assert_eq!(e.colors[3], rgba(vt_report::strain_scale(&[1.0], false).map.colour(0.25)));
    }

    #[test]
    fn failed_strain_has_no_marker_and_bad_sizes_are_errors() {
        let (tracking, mut strain) = inputs();
        let mut bad = tracking.clone();
        bad.tracked.triangles[5] = 9;
        assert!(strain_marker(&bad, &strain, MarkerStyle::default()).unwrap_err().to_string().contains("vertex 9"));
        strain.exact.areal.pop();
        assert!(strain_marker(&tracking, &strain, MarkerStyle::default()).is_err());
        strain.outcome.ok = false;
        assert_eq!(strain_marker(&tracking, &strain, MarkerStyle::default()).unwrap(), None);
    }
}
