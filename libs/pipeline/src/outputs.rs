//! The files of a run (issue 6 item 4), each written atomically by the libraries' writers:
//!
//! - `report.json` (DESIGN §7) and `parameters.json` (the canonical JSON that was hashed);
//! - `open_medial.vtk`, `fe_frame_K.vtk` (K = 0…N−1), `tracked_closed.vtk`: the same vertex
//!   order, with the per-triangle strain arrays `exact_*` and `paper_*` on each;
//! - `segmentation_direct.nii.gz`, `segmentation_proposed.nii.gz` (uint16 labels),
//!   `synthetic_closed.nii.gz` (float32), `binary_frame_K.nii.gz` (uint8);
//! - `report.md` (the case's rows of the paper's Tables 3 and 4), `strain_exact.png` and
//!   `strain_paper.png` (areal, effective and magnitude maps of the tracked closed valve seen
//!   from the aorta), `closed_slices.png` (mid-slices of the closed frame with the manual,
//!   direct and proposed contours);
//! - `transforms/`: Greedy-compatible files: `direct_affine.mat`, `direct_warp.nii.gz`,
//!   `direct_warp_inv.nii.gz`, the same for `phi1`, `phi2`, … and `phi3`, or `prior_warp.nii.gz`
//!   for the extension prior. E.g. the proposed segmentation is
//!   `greedy -rf closed -ri LABEL 0.2vox -rm seg_open out -r phi3_warp phi3_affine.mat
//!   phi2_warp phi2_affine.mat phi1_warp phi1_affine.mat`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use vt_mesh::TriMesh;
use vt_volume::VoxelType;

use crate::prior::PriorMap;
use crate::{CaseOutcome, PipelineError, Registration};

/// Collects written paths and names the failing file in errors.
struct Writer {
    dir: PathBuf,
    written: Vec<PathBuf>,
}

impl Writer {
    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    fn done(&mut self, path: PathBuf, result: Result<(), String>) -> Result<(), PipelineError> {
        result.map_err(|message| PipelineError::Output { path: path.clone(), message })?;
        self.written.push(path);
        Ok(())
    }

    fn bytes(&mut self, name: &str, bytes: &[u8]) -> Result<(), PipelineError> {
        let path = self.path(name);
        let r = vt_atomic_file::write_bytes(&path, bytes).map_err(|e| e.to_string());
        self.done(path, r)
    }

    fn mesh(&mut self, name: &str, mesh: &TriMesh) -> Result<(), PipelineError> {
        let path = self.path(name);
        let r = vt_mesh::write_mesh_auto(&path, mesh).map_err(|e| e.to_string());
        self.done(path, r)
    }

    fn labels(&mut self, name: &str, labels: &vt_volume::LabelVolume) -> Result<(), PipelineError> {
        let path = self.path(name);
        let r = vt_volume::write_labels(&path, labels, VoxelType::U16).map_err(|e| e.to_string());
        self.done(path, r)
    }

    fn gray(&mut self, name: &str, image: &vt_volume::GrayVolume, datatype: VoxelType) -> Result<(), PipelineError> {
        let path = self.path(name);
        let r = vt_volume::write_gray(&path, image, datatype).map_err(|e| e.to_string());
        self.done(path, r)
    }

    fn figure(
        &mut self,
        name: &str,
        draw: impl FnOnce(&Path) -> Result<(), vt_report::ReportError>,
    ) -> Result<(), PipelineError> {
        let path = self.path(name);
        let r = draw(&path).map_err(|e| e.to_string());
        self.done(path, r)
    }

    fn registration(&mut self, prefix: &str, r: &Registration) -> Result<(), PipelineError> {
        let path = self.path(&format!("transforms/{prefix}_affine.mat"));
        let result = vt_transform::write_mat(&path, &r.affine).map_err(|e| e.to_string());
        self.done(path, result)?;
        for (suffix, field) in [("warp", &r.warp), ("warp_inv", &r.inverse_warp)] {
            let path = self.path(&format!("transforms/{prefix}_{suffix}.nii.gz"));
            let result = vt_transform::write_warp(&path, field).map_err(|e| e.to_string());
            self.done(path, result)?;
        }
        Ok(())
    }
}

fn json<T: serde::Serialize>(value: &T, what: &Path) -> Result<Vec<u8>, PipelineError> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| PipelineError::Output { path: what.to_path_buf(), message: e.to_string() })?;
    text.push('\n');
    Ok(text.into_bytes())
}

/// Writes every artefact of `outcome` into `dir` (created if needed); `report.json` last,
/// with the time spent writing as `timings_s.outputs` (also added to `total`), which is
/// recorded in `outcome.report` too, so the report in memory is the one on disk.
/// Returns the paths written.
pub fn write_outputs(outcome: &mut CaseOutcome, dir: &Path) -> Result<Vec<PathBuf>, PipelineError> {
    let start = Instant::now();
    for d in [dir.to_path_buf(), dir.join("transforms")] {
        std::fs::create_dir_all(&d).map_err(|source| PipelineError::Io { path: d.clone(), source })?;
        // A writer killed in this directory before (a worker SIGKILLed while writing this
        // case, found by the fault-injection tests) left its temporary files; the re-run
        // removes them so the directory holds exactly what a clean run writes.
        vt_atomic_file::remove_leftovers(&d).map_err(|source| PipelineError::Io { path: d.clone(), source })?;
    }
    let mut w = Writer { dir: dir.to_path_buf(), written: Vec::new() };
    let params_path = w.path("parameters.json");
    w.bytes("parameters.json", &json(&outcome.params, &params_path)?)?;
    w.registration("direct", &outcome.direct.registration)?;
    w.labels("segmentation_direct.nii.gz", &outcome.direct.segmentation)?;
    if let Some(m) = &outcome.medial {
        w.mesh("open_medial.vtk", &m.mesh)?;
    }
    if let Some(fe) = &outcome.fe {
        for (k, frame) in fe.frames.iter().enumerate() {
            w.mesh(&format!("fe_frame_{k}.vtk"), &frame.mesh)?;
        }
    }
    if let Some(t) = &outcome.tracking {
        match &t.prior {
            PriorMap::Registration { binaries, steps } => {
                for (k, b) in binaries.iter().enumerate() {
                    w.gray(&format!("binary_frame_{k}.nii.gz"), b, VoxelType::U8)?;
                }
                for (k, r) in steps.iter().enumerate() {
                    w.registration(&format!("phi{}", k + 1), r)?;
                }
            }
            PriorMap::Extension(field) => {
                let path = w.path("transforms/prior_warp.nii.gz");
                let r = vt_transform::write_warp(&path, field).map_err(|e| e.to_string());
                w.done(path, r)?;
            }
        }
        w.gray("synthetic_closed.nii.gz", &t.synthetic, VoxelType::F32)?;
        w.registration("phi3", &t.phi3)?;
        w.labels("segmentation_proposed.nii.gz", &t.proposed)?;
        w.mesh("tracked_closed.vtk", &t.tracked)?;
    }
    write_figures(&mut w, outcome)?;
    let report = &mut outcome.report;
    let spent = start.elapsed().as_secs_f64();
    report.timings_s.insert("outputs".into(), spent);
    if let Some(total) = report.timings_s.get_mut("total") {
        *total += spent;
    }
    let md = vt_report::case_markdown(report);
    w.bytes("report.md", md.as_bytes())?;
    // report.json goes last: its presence says every other file of the case is complete (a
    // restarted coordinator takes such a case as done). It used to precede report.md, so a
    // writer killed between the two left a "complete" case without its report.md.
    let report_path = w.path("report.json");
    w.bytes("report.json", &json(report, &report_path)?)?;
    Ok(w.written)
}

/// Contour colours of the closed-frame slices: manual (ground truth) green, direct red,
/// proposed blue; manual first so the slices cross at the true valve.
const MANUAL: [u8; 3] = [40, 200, 60];
const DIRECT: [u8; 3] = [230, 50, 40];
const PROPOSED: [u8; 3] = [40, 110, 240];

/// The strain maps of the tracked closed valve and the closed-frame slices with contours.
fn write_figures(w: &mut Writer, outcome: &CaseOutcome) -> Result<(), PipelineError> {
    if let (Some(t), Some(strain)) = (&outcome.tracking, &outcome.strain) {
        for (mode, a) in [("exact", &strain.exact), ("paper", &strain.paper)] {
            let maps = vt_report::standard_strain_maps(&a.areal, &a.effective, &a.gl_magnitude, mode);
            w.figure(&format!("strain_{mode}.png"), |p| vt_report::strain_maps_png(p, &t.tracked, &maps))?;
        }
    }
    let Some(closed) = &outcome.closed_frame else { return Ok(()) };
    let mut overlays: Vec<(&str, &vt_volume::LabelVolume, [u8; 3])> = Vec::new();
    if let Some(manual) = &closed.manual {
        overlays.push(("manual", manual, MANUAL));
    }
    overlays.push(("direct", &outcome.direct.segmentation, DIRECT));
    if let Some(t) = &outcome.tracking {
        overlays.push(("proposed", &t.proposed, PROPOSED));
    }
    w.figure("closed_slices.png", |p| vt_report::contour_slices_png(p, &closed.image, &overlays))
}
