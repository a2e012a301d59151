//! [`RunLogger`]: a run's messages, one at a time in the order they arrive, into a Rerun
//! stream. The inspect node calls it live; `valvetrack view` and `run --rerun` call it with a
//! recording's (or the in-process run's) messages in their order, so both give the same
//! entities.
//!
//! What needs two messages waits for the second: the slices cross at the centroid of the open
//! segmentation (frames that come first are kept until it arrives); the strain colours need the
//! tracked mesh. A stream shows one run: the first one seen; messages of other runs are counted
//! and left out.

use std::collections::{BTreeMap, BTreeSet};

use nalgebra::Point3;
use rerun::{
    AnnotationContext, ChannelDatatype, Color, ColorModel, Image, ImageFormat, Mesh3D, RecordingStream, Rgba32,
    SegmentationImage, TextDocument, TextLog, ViewCoordinates,
};
use vt_audit::CaseMsg;
use vt_graph::convert;
use vt_mesh::TriMesh;
use vt_msgs::{CaseReport, FeFrame, Progress, StepOutcome, StrainResult, TriangleMesh, Volume};
use vt_volume::{GrayVolume, LabelVolume};

use crate::convergence::log_convergence;
use crate::message::RunMessage;
use crate::paths::{self, Frame};
use crate::slices::{centre_voxel, gray_slice, label_centroid, label_slice, Plane};
use crate::strain_colours::{colour_bar_image, colours, vertex_average};
use crate::{sink, RerunError};

/// Leaflet colours by position in the case's label list (label 0 is transparent).
const LEAFLET_COLOURS: [[u8; 3]; 6] =
    [[230, 85, 60], [60, 150, 235], [80, 190, 90], [225, 180, 40], [170, 95, 205], [70, 200, 200]];

/// Opacity of the segmentation overlays on the slices.
const OVERLAY_OPACITY: f32 = 0.45;

/// What a finished stream held.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LogSummary {
    /// Messages shown.
    pub messages: usize,
    /// Messages of other runs than the one shown, left out.
    pub other_runs: usize,
    /// Kept FE frames logged on the `frame` / `sim_time` timelines.
    pub fe_frames: usize,
}

/// A label map waiting for its frame's image (or for the slice centre).
struct Overlay {
    frame: Frame,
    name: &'static str,
    labels: LabelVolume,
}

/// A run's messages into a Rerun stream.
pub struct RunLogger {
    rec: RecordingStream,
    run: Option<String>,
    summary: LogSummary,
    centre: Option<Point3<f64>>,
    open: Option<GrayVolume>,
    closed: Option<GrayVolume>,
    logged_frames: BTreeSet<&'static str>,
    pending: Vec<Overlay>,
    fe_frames: BTreeSet<u32>,
    fe_topology: bool,
    tracked: Option<TriMesh>,
    /// A strain result that came before its tracked mesh (two topics: DDS keeps no order between them).
    strain_waiting: Option<StrainResult>,
    log_lines: i64,
    progress_seen: Option<(String, u32)>,
    /// Leaflet label → colour, as in the annotation context (Rerun's meshes take colours, not class ids).
    leaflet_colours: BTreeMap<u16, [u8; 3]>,
}

fn logged<T>(entity: &str, r: Result<T, impl std::fmt::Display>) -> Result<(), RerunError> {
    r.map(|_| ()).map_err(|e| RerunError::log(entity, e))
}

fn graph<T>(what: &str, r: Result<T, vt_graph::GraphError>) -> Result<T, RerunError> {
    r.map_err(|e| RerunError::content(what, e.to_string()))
}

impl RunLogger {
    /// Starts a run's stream on `rec` (opened with [`sink::open`]): the world's axes.
    pub fn new(rec: RecordingStream) -> Result<RunLogger, RerunError> {
        logged(paths::WORLD, rec.log_static(paths::WORLD, &ViewCoordinates::RIGHT_HAND_Z_UP()))?;
        Ok(RunLogger {
            rec,
            run: None,
            summary: LogSummary::default(),
            centre: None,
            open: None,
            closed: None,
            logged_frames: BTreeSet::new(),
            pending: Vec::new(),
            fe_frames: BTreeSet::new(),
            fe_topology: false,
            tracked: None,
            strain_waiting: None,
            log_lines: 0,
            progress_seen: None,
            leaflet_colours: BTreeMap::new(),
        })
    }

    /// Decodes a message received or recorded on `topic` as `type_name` and logs it; `false`
    /// for a type the inspection does not show.
    pub fn log_cdr(&mut self, topic: &str, type_name: &str, bytes: &[u8]) -> Result<bool, RerunError> {
        match RunMessage::decode(topic, type_name, bytes)? {
            Some(message) => self.log(&message).map(|()| true),
            None => Ok(false),
        }
    }

    /// Logs one message of the run.
    pub fn log(&mut self, message: &RunMessage) -> Result<(), RerunError> {
        let (_, run) = message.case_and_run();
        match &self.run {
            None => self.run = Some(run.to_string()),
            Some(shown) if shown != run => {
                self.summary.other_runs += 1;
                return Ok(());
            }
            Some(_) => {}
        }
        self.summary.messages += 1;
        match message {
            RunMessage::Progress(p) => self.progress(p),
            RunMessage::FeFrame(f) => self.fe_frame(f),
            RunMessage::Case(m) => self.case_message(m),
        }
    }

    fn case_message(&mut self, message: &CaseMsg) -> Result<(), RerunError> {
        if let Some(outcome) = message.outcome() {
            self.outcome(outcome)?;
            if !outcome.ok {
                return Ok(());
            }
        }
        match message {
            CaseMsg::Info(info) => {
                let classes = std::iter::once((0u16, "background", Rgba32::from_unmultiplied_rgba(0, 0, 0, 0)))
                    .chain(info.leaflet_labels.iter().zip(&info.leaflet_names).enumerate().map(|(k, (&l, name))| {
                        let [r, g, b] = LEAFLET_COLOURS[k % LEAFLET_COLOURS.len()];
                        self.leaflet_colours.insert(l, [r, g, b]);
                        (l, name.as_str(), Rgba32::from_rgb(r, g, b))
                    }))
                    .collect::<Vec<_>>();
                logged("/", self.rec.log_static("/", &AnnotationContext::new(classes)))?;
                let text = format!(
                    "case {} ({}, {}), run {}: leaflets {}",
                    info.header.case_id,
                    info.group,
                    info.modality,
                    info.header.run_id,
                    info.leaflet_names.join(", ")
                );
                self.text(TextLog::new(text))
            }
            CaseMsg::Volume(v) => self.volume(v),
            CaseMsg::Mesh(m) => self.static_mesh("world/imported_surface", m),
            CaseMsg::Direct(d) => {
                let labels = volume_labels(&d.segmentation)?;
                self.overlay(Frame::Closed, "direct", labels)
            }
            CaseMsg::Medial(m) => self.static_mesh(paths::MEDIAL, &m.mesh),
            CaseMsg::Fe(fe) => {
                for frame in &fe.frames {
                    self.fe_frame(frame)?;
                }
                if let Some(last) = fe.frames.last() {
                    self.static_mesh(paths::FE_FINAL, &last.mesh)?;
                }
                if fe.has_summary {
                    let s = &fe.summary;
                    self.text(TextLog::new(format!(
                        "FE closure: {} after {} steps, {} Newton iterations, {:.3} s simulated, min gap {:.2} mm, {} triangles",
                        if s.converged { "converged" } else { "NOT converged" },
                        s.steps,
                        s.newton_iterations,
                        s.simulated_time_s,
                        s.min_gap_mm,
                        s.triangles
                    )))?;
                }
                Ok(())
            }
            CaseMsg::Tracking(t) => {
                self.tracked = Some(graph("tracking/result tracked", convert::mesh_from_msg(&t.tracked))?);
                let labels = volume_labels(&t.proposed)?;
                self.overlay(Frame::Closed, "proposed", labels)?;
                match self.strain_waiting.take() {
                    Some(strain) => self.strain(&strain),
                    None => Ok(()),
                }
            }
            CaseMsg::Strain(s) => self.strain(s),
            CaseMsg::Report(r) => self.report(r),
        }
    }

    /// A text log line; every line also carries `iteration` = its ordinal, so the log shows on
    /// the default timeline.
    fn text(&mut self, line: TextLog) -> Result<(), RerunError> {
        self.rec.set_time_sequence(paths::ITERATION_TIMELINE, self.log_lines);
        self.log_lines += 1;
        let r = self.rec.log(paths::LOG, &line);
        self.rec.disable_timeline(paths::ITERATION_TIMELINE);
        logged(paths::LOG, r)
    }

    fn outcome(&mut self, o: &StepOutcome) -> Result<(), RerunError> {
        let line = if o.ok {
            TextLog::new(format!("step {} done in {:.2} s", o.step, o.duration_s)).with_level(rerun::TextLogLevel::INFO)
        } else if vt_graph::is_skipped(o) {
            TextLog::new(format!("step {} {}", o.step, o.error)).with_level(rerun::TextLogLevel::WARN)
        } else {
            TextLog::new(format!("step {} failed: {}", o.step, o.error)).with_level(rerun::TextLogLevel::ERROR)
        };
        self.text(line)?;
        log_convergence(&self.rec, &o.step, &o.convergence)
    }

    /// Progress as text: a line when a stage starts and at each further quarter.
    fn progress(&mut self, p: &Progress) -> Result<(), RerunError> {
        let quarter = (p.fraction.clamp(0.0, 1.0) * 4.0).floor() as u32;
        let key = (p.stage.clone(), quarter);
        if self.progress_seen.as_ref() == Some(&key) {
            return Ok(());
        }
        self.progress_seen = Some(key);
        let detail = if p.message.is_empty() { String::new() } else { format!(": {}", p.message) };
        self.text(
            TextLog::new(format!("{} {:.0} %{detail}", p.stage, 100.0 * p.fraction))
                .with_level(rerun::TextLogLevel::DEBUG),
        )
    }

    fn static_mesh(&self, entity: &str, m: &TriangleMesh) -> Result<(), RerunError> {
        let mesh = graph(entity, convert::mesh_from_msg(m))?;
        let archetype = Mesh3D::new(positions(&mesh))
            .with_triangle_indices(mesh.triangles.iter().copied())
            .with_class_ids(vertex_leaflets(&mesh))
            .with_vertex_colors(self.leaflet_vertex_colours(&mesh));
        logged(entity, self.rec.log_static(entity, &archetype))
    }

    /// One kept FE frame on `frame` / `sim_time` (topology and leaflet colours static, once).
    fn fe_frame(&mut self, f: &FeFrame) -> Result<(), RerunError> {
        if !self.fe_frames.insert(f.index) {
            return Ok(());
        }
        let mesh = graph("FE frame", convert::mesh_from_msg(&f.mesh))?;
        if !self.fe_topology {
            let topology = Mesh3D::update_fields()
                .with_triangle_indices(mesh.triangles.iter().copied())
                .with_class_ids(vertex_leaflets(&mesh))
                .with_vertex_colors(self.leaflet_vertex_colours(&mesh));
            logged(paths::FE_CLOSURE, self.rec.log_static(paths::FE_CLOSURE, &topology))?;
            self.fe_topology = true;
        }
        self.rec.set_time_sequence(paths::FRAME_TIMELINE, i64::from(f.index));
        self.rec.set_duration_secs(paths::SIM_TIME_TIMELINE, f.time_s);
        let r = self.rec.log(paths::FE_CLOSURE, &Mesh3D::update_fields().with_vertex_positions(positions(&mesh)));
        self.rec.disable_timeline(paths::FRAME_TIMELINE);
        self.rec.disable_timeline(paths::SIM_TIME_TIMELINE);
        self.summary.fe_frames += 1;
        logged(paths::FE_CLOSURE, r)
    }

    fn volume(&mut self, v: &Volume) -> Result<(), RerunError> {
        match v.role.as_str() {
            "open_frame" => self.open = Some(graph("open frame", convert::gray_from_msg(v))?),
            "closed_frame" => self.closed = Some(graph("closed frame", convert::gray_from_msg(v))?),
            "open_segmentation" => {
                let labels = volume_labels(v)?;
                self.centre = self.centre.or_else(|| label_centroid(&labels));
                self.pending.push(Overlay { frame: Frame::Open, name: "manual", labels });
            }
            "closed_segmentation" => {
                self.pending.push(Overlay { frame: Frame::Closed, name: "manual", labels: volume_labels(v)? })
            }
            _ => return Ok(()),
        }
        self.flush_slices(false)
    }

    fn overlay(&mut self, frame: Frame, name: &'static str, labels: LabelVolume) -> Result<(), RerunError> {
        self.pending.push(Overlay { frame, name, labels });
        self.flush_slices(false)
    }

    /// Logs every frame and overlay that can be logged; `force` uses the grid centre when no
    /// segmentation gave the valve's centre (at the end of a run).
    fn flush_slices(&mut self, force: bool) -> Result<(), RerunError> {
        let centre = match (self.centre, force, self.open.as_ref().or(self.closed.as_ref())) {
            (Some(c), _, _) => c,
            (None, true, Some(image)) => image.geometry().center(),
            _ => return Ok(()),
        };
        for (frame, image) in [(Frame::Open, &self.open), (Frame::Closed, &self.closed)] {
            let Some(image) = image else { continue };
            if self.logged_frames.insert(frame.name()) {
                let window = vt_figure::auto_window(image);
                let voxel = centre_voxel(image.geometry(), &centre);
                for plane in Plane::ALL {
                    let s = gray_slice(image, plane, voxel, window);
                    let entity = format!("{}/image", paths::slice(frame, plane));
                    let img = Image::from_elements(&s.pixels, [s.width as u32, s.height as u32], ColorModel::L);
                    logged(&entity, self.rec.log_static(entity.as_str(), &img))?;
                }
            }
        }
        let pending = std::mem::take(&mut self.pending);
        for o in pending {
            let image = match o.frame {
                Frame::Open => self.open.as_ref(),
                Frame::Closed => self.closed.as_ref(),
            };
            let Some(image) = image else {
                self.pending.push(o);
                continue;
            };
            let voxel = centre_voxel(image.geometry(), &centre);
            for plane in Plane::ALL {
                let s = label_slice(&o.labels, image.geometry(), plane, voxel);
                let bytes: Vec<u8> = s.pixels.iter().flat_map(|l| l.to_le_bytes()).collect();
                let format = ImageFormat::segmentation([s.width as u32, s.height as u32], ChannelDatatype::U16);
                let seg = SegmentationImage::new(bytes, format).with_opacity(OVERLAY_OPACITY).with_draw_order(1.0);
                let entity = format!("{}/{}", paths::slice(o.frame, plane), o.name);
                logged(&entity, self.rec.log_static(entity.as_str(), &seg))?;
            }
        }
        Ok(())
    }

    /// The strain maps on the tracked mesh; a strain result that comes first waits for it.
    fn strain(&mut self, s: &StrainResult) -> Result<(), RerunError> {
        let Some(tracked) = &self.tracked else {
            self.strain_waiting = Some(s.clone());
            return Ok(());
        };
        let mut ranges = String::from("\n\n| colour scale | mode | from | to |\n|---|---|---|---|\n");
        for (mode, field) in [("exact", &s.exact), ("paper", &s.paper)] {
            let maps = vt_report::standard_strain_maps(&field.areal, &field.effective, &field.gl_magnitude, mode);
            let mut bars = Vec::new();
            for (measure, map) in paths::MEASURES.iter().zip(&maps) {
                let values = vertex_average(tracked, map.values)?;
                let archetype = Mesh3D::new(positions(tracked))
                    .with_triangle_indices(tracked.triangles.iter().copied())
                    .with_vertex_colors(
                        colours(&values, &map.scale).into_iter().map(|[r, g, b]| Color::from_rgb(r, g, b)),
                    );
                let entity = paths::strain_mesh(mode, measure);
                logged(&entity, self.rec.log_static(entity.as_str(), &archetype))?;
                bars.push(colour_bar_image(&map.scale, measure));
                ranges.push_str(&format!(
                    "| {} | {mode} | {:.1} % | {:.1} % |\n",
                    map.title,
                    100.0 * map.scale.min,
                    100.0 * map.scale.max
                ));
            }
            let img = vt_figure::stack_horizontally(&bars, vt_figure::WHITE);
            let entity = format!("{}/{mode}", paths::SCALES);
            let image = Image::from_rgb24(img.pixels, [img.width as u32, img.height as u32]);
            logged(&entity, self.rec.log_static(entity.as_str(), &image))?;
        }
        let table = statistics_markdown(s) + &ranges;
        logged(paths::STATISTICS, self.rec.log_static(paths::STATISTICS, &TextDocument::from_markdown(table)))
    }

    fn report(&mut self, r: &CaseReport) -> Result<(), RerunError> {
        let mut md = format!(
            "## {} ({}, {})\n\n{}\n\n| | direct | proposed |\n|---|---|---|\n| MSD (mm) | {:.2} | {:.2} |\n| Dice | {:.3} | {:.3} |\n",
            r.header.case_id,
            r.group,
            r.modality,
            if r.complete { "complete" } else { "**incomplete**" },
            r.msd_direct_mm,
            r.msd_proposed_mm,
            r.dice_direct,
            r.dice_proposed
        );
        for e in &r.errors {
            md.push_str(&format!("\n- error: {e}"));
        }
        logged(paths::REPORT, self.rec.log_static(paths::REPORT, &TextDocument::from_markdown(md)))?;
        for e in &r.errors {
            self.text(TextLog::new(format!("report: {e}")).with_level(rerun::TextLogLevel::ERROR))?;
        }
        Ok(())
    }

    /// Logs what still waits (slices without a segmentation centre), flushes the stream within
    /// [`sink::FLUSH_TIMEOUT`] and closes it (a file gets its footer).
    pub fn finish(mut self) -> Result<LogSummary, RerunError> {
        self.flush_slices(true)?;
        if self.strain_waiting.is_some() {
            self.text(TextLog::new("strain without a tracked mesh: not shown").with_level(rerun::TextLogLevel::WARN))?;
        }
        if self.summary.other_runs > 0 {
            let line = format!("{} messages of other runs than {} left out", self.summary.other_runs, self.run_id());
            self.text(TextLog::new(line).with_level(rerun::TextLogLevel::WARN))?;
        }
        self.rec.flush_with_timeout(sink::FLUSH_TIMEOUT).map_err(|e| RerunError::Flush(e.to_string()))?;
        let summary = self.summary.clone();
        drop(self.rec);
        Ok(summary)
    }

    /// Each vertex in its leaflet's colour (grey for a label the case does not name).
    fn leaflet_vertex_colours(&self, mesh: &TriMesh) -> Vec<Color> {
        vertex_leaflets(mesh)
            .iter()
            .map(|l| {
                let [r, g, b] = self.leaflet_colours.get(l).copied().unwrap_or(vt_figure::colormap::NO_VALUE);
                Color::from_rgb(r, g, b)
            })
            .collect()
    }

    /// The run shown ("" before the first message).
    pub fn run_id(&self) -> &str {
        self.run.as_deref().unwrap_or("")
    }
}

/// A label map of any of the three volume encodings (gray values are rounded).
fn volume_labels(v: &Volume) -> Result<LabelVolume, RerunError> {
    let what = format!("volume {}", v.role);
    match v.encoding {
        Volume::ENCODING_LABEL_U16 => graph(&what, convert::label_from_msg(v)),
        Volume::ENCODING_BINARY_U8 => Ok(graph(&what, convert::binary_from_msg(v))?.map(|&b| u16::from(b))),
        _ => Ok(graph(&what, convert::gray_from_msg(v))?.map(|&g| g.round().clamp(0.0, 65535.0) as u16)),
    }
}

fn positions(mesh: &TriMesh) -> Vec<[f32; 3]> {
    mesh.vertices.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect()
}

/// Each vertex's leaflet (of its first triangle; leaflets are separate patches), for the
/// annotation context's colours.
fn vertex_leaflets(mesh: &TriMesh) -> Vec<u16> {
    let mut ids = vec![0u16; mesh.vertices.len()];
    for (tri, &leaflet) in mesh.triangles.iter().zip(&mesh.leaflet).rev() {
        for &v in tri {
            ids[v as usize] = leaflet;
        }
    }
    ids
}

/// The per-leaflet statistics as a markdown table in percent: mean (min – max).
pub fn statistics_markdown(s: &StrainResult) -> String {
    let cell =
        |st: &vt_msgs::Statistic| format!("{:.1} ({:.1} – {:.1})", 100.0 * st.mean, 100.0 * st.min, 100.0 * st.max);
    let mut md = String::from(
        "Strain per leaflet, area-weighted, % mean (min – max)\n\n| leaflet | mode | areal | effective | GL magnitude |\n|---|---|---|---|---|\n",
    );
    for l in &s.statistics {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            l.leaflet,
            l.mode,
            cell(&l.areal),
            cell(&l.effective),
            cell(&l.gl_magnitude)
        ));
    }
    md
}
