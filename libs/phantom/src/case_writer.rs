//! Writes a complete phantom case directory: images, label maps, manifest and truth.
//!
//! Layout (README, "phantom"): `case.yaml`, `open.nii.gz`, `closed.nii.gz`,
//! `seg_open.nii.gz`, `seg_closed.nii.gz`, and `truth/` with the open and closed
//! mid-surfaces (same vertex order), the exact strain and the root motion.
//! Everything is a function of the spec: the same seed gives the same bytes.

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use serde::Serialize;
use vt_case::{Manifest, Modality};
use vt_mesh::{DataArray, TriMesh};
use vt_observe::{Observer, Stage};
use vt_volume::{Geometry, GrayVolume, LabelVolume, VoxelType};

use crate::imaging::{render_ct, render_tee, CtParams, ImagingError, TeeParams};
use crate::leaflet::ValveState;
use crate::params::{Age, ValveType};
use crate::phantom::{Phantom, PhantomError, PhantomSpec};
use crate::state_anatomy::StateAnatomy;
use crate::truth::StrainTruth;
use vt_figure::{preview_image, stack_vertically, upscale, write_png, FigureError};

/// Image grid size: `Small` (about 64³, for tests) or `Full` (realistic).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ImageSize {
    Small,
    Full,
}

/// Everything that determines a phantom case.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSpec {
    pub valve: ValveType,
    pub age: Age,
    pub modality: Modality,
    pub seed: u64,
    pub size: ImageSize,
}

impl CaseSpec {
    /// e.g. `TAV-adult-tee-s7`.
    pub fn case_id(&self) -> String {
        let valve = match self.valve {
            ValveType::Tav => "TAV",
            ValveType::Bav => "BAV",
            ValveType::Uav => "UAV",
        };
        let age = match self.age {
            Age::Adult => "adult",
            Age::Pediatric => "pediatric",
        };
        format!("{valve}-{age}-{}-s{}", self.modality.as_str(), self.seed)
    }

    /// Grid dims and spacing (mm) by modality and size (PHANTOM.md §3). Small grids
    /// use coarser voxels so that the whole valve still fits in about 64³.
    pub fn grid_shape(&self) -> ([usize; 3], [f64; 3]) {
        match (self.modality, self.size) {
            (Modality::Tee, ImageSize::Full) => ([128, 128, 112], [0.6, 0.6, 0.6]),
            (Modality::Tee, ImageSize::Small) => ([64, 64, 56], [0.75, 0.75, 0.75]),
            (Modality::Ct, ImageSize::Full) => ([200, 200, 160], [0.4, 0.4, 0.5]),
            (Modality::Ct, ImageSize::Small) => ([72, 72, 60], [0.6, 0.6, 0.7]),
        }
    }

    fn phantom_spec(&self) -> PhantomSpec {
        let mut spec = PhantomSpec::new(self.valve, self.age);
        spec.motion.seed = self.seed;
        spec
    }

    /// Independent seeds for the two images, derived from the case seed.
    fn image_seed(&self, state: ValveState) -> u64 {
        let salt: u64 = match state {
            ValveState::Open => 0x9e37_79b9_7f4a_7c15,
            ValveState::Closed => 0xc2b2_ae3d_27d4_eb4f,
        };
        self.seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ salt
    }
}

/// Errors while writing a case; each names the file or the step.
#[derive(Debug, thiserror::Error)]
pub enum CaseWriteError {
    #[error(transparent)]
    Phantom(#[from] PhantomError),
    #[error("rendering the {state} image: {source}")]
    Imaging { state: &'static str, source: ImagingError },
    #[error(transparent)]
    Volume(#[from] vt_volume::VolumeError),
    #[error(transparent)]
    Mesh(#[from] vt_mesh::MeshError),
    #[error(transparent)]
    Case(#[from] vt_case::CaseError),
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: {message}")]
    Json { path: PathBuf, message: String },
    #[error(
        "the {state} segmentation has no voxel of leaflet {name} (label {label}): the grid is too coarse or misplaced"
    )]
    EmptyLabel { state: &'static str, name: String, label: u16 },
    #[error("preview: {0}")]
    Preview(FigureError),
}

/// What was written, for the CLI's summary.
#[derive(Debug, Clone)]
pub struct WrittenCase {
    pub manifest: PathBuf,
    pub case_id: String,
    pub grid: Geometry,
    pub triangles: usize,
    /// Voxels per leaflet name in the open and closed label maps.
    pub label_voxels: Vec<(String, usize, usize)>,
}

/// Fraction of the way from open to closed of each CT sub-frame in the open frame's
/// temporal window. The free edge travels ≈ 10 mm (adult) between the frames, so
/// 0–12 % gives ≈ 1.2 mm of blur at the free edge and less toward the hinge
/// (PHANTOM.md §3.2: 0.5–2 mm, more in children).
fn ct_open_window(age: Age) -> &'static [f64] {
    match age {
        Age::Adult => &[0.0, 0.04, 0.08, 0.12],
        Age::Pediatric => &[0.0, 0.06, 0.12, 0.18],
    }
}

/// Builds the phantom and writes its case into `out` (created if needed).
pub fn write_case(spec: &CaseSpec, out: &Path, observer: &dyn Observer) -> Result<WrittenCase, CaseWriteError> {
    let stage = Stage::start(observer, "phantom", 6);
    let phantom = Phantom::build(&spec.phantom_spec())?;
    stage.progress(1);
    let grid = image_grid(spec, &phantom)?;
    let truth_dir = out.join("truth");
    create_dir(&truth_dir)?;

    let open = render(spec, &phantom, &grid, ValveState::Open)?;
    stage.progress(2);
    let closed = render(spec, &phantom, &grid, ValveState::Closed)?;
    stage.progress(3);
    let seg_open = vt_mesh::rasterise_shell_labels(phantom.mesh(ValveState::Open), phantom.thickness_mm, &grid)?;
    let seg_closed = vt_mesh::rasterise_shell_labels(phantom.mesh(ValveState::Closed), phantom.thickness_mm, &grid)?;
    let label_voxels = count_labels(&phantom, &seg_open, &seg_closed)?;
    stage.progress(4);

    let image_type = match spec.modality {
        Modality::Tee => VoxelType::U8,
        Modality::Ct => VoxelType::I16,
    };
    vt_volume::write_gray(out.join("open.nii.gz"), &open, image_type)?;
    vt_volume::write_gray(out.join("closed.nii.gz"), &closed, image_type)?;
    vt_volume::write_labels(out.join("seg_open.nii.gz"), &seg_open, VoxelType::U16)?;
    vt_volume::write_labels(out.join("seg_closed.nii.gz"), &seg_closed, VoxelType::U16)?;
    stage.progress(5);

    write_truth(spec, &phantom, &grid, &truth_dir)?;
    let manifest_path = out.join("case.yaml");
    vt_case::save_manifest(&manifest_path, &manifest(spec, &phantom))?;
    stage.progress(6);
    Ok(WrittenCase {
        manifest: manifest_path,
        case_id: spec.case_id(),
        grid,
        triangles: phantom.mesh(ValveState::Open).triangles.len(),
        label_voxels,
    })
}

/// An axis-aligned grid of the spec's shape centred on the leaflets of both states.
fn image_grid(spec: &CaseSpec, phantom: &Phantom) -> Result<Geometry, CaseWriteError> {
    let (dims, spacing) = spec.grid_shape();
    let (lo_o, hi_o) = phantom.leaflet_world_bounds(ValveState::Open);
    let (lo_c, hi_c) = phantom.leaflet_world_bounds(ValveState::Closed);
    let centre = nalgebra::center(&lo_o.inf(&lo_c), &hi_o.sup(&hi_c));
    let half_extent = Vector3::from_fn(|a, _| 0.5 * (dims[a] - 1) as f64 * spacing[a]);
    let origin = centre - half_extent;
    Ok(Geometry::new(dims, spacing, [origin.x, origin.y, origin.z])?)
}

/// The anatomy of `state` with the leaflets moved a fraction `toward_closed` of the way
/// to their closed positions (valve frame, linear in material coordinates).
fn anatomy_between(phantom: &Phantom, toward_closed: f64) -> Result<StateAnatomy, CaseWriteError> {
    if toward_closed == 0.0 {
        return Ok(phantom.anatomy(ValveState::Open)?);
    }
    let open = phantom.valve_mesh(ValveState::Open);
    let closed = phantom.valve_mesh(ValveState::Closed);
    let mut mesh = open.clone();
    for (v, (a, b)) in mesh.vertices.iter_mut().zip(open.vertices.iter().zip(&closed.vertices)) {
        *v = Point3::from(a.coords * (1.0 - toward_closed) + b.coords * toward_closed);
    }
    let state = ValveState::Open;
    Ok(StateAnatomy::new(
        state,
        &phantom.spec.params,
        &phantom.geometry.cusps,
        phantom.geometry.dilation(state),
        phantom.motion.state(state),
        &mesh,
    )?)
}

fn render(
    spec: &CaseSpec,
    phantom: &Phantom,
    grid: &Geometry,
    state: ValveState,
) -> Result<GrayVolume, CaseWriteError> {
    let name = match state {
        ValveState::Open => "open",
        ValveState::Closed => "closed",
    };
    let seed = spec.image_seed(state);
    let wrap = |source| CaseWriteError::Imaging { state: name, source };
    match spec.modality {
        Modality::Tee => {
            let anatomy = phantom.anatomy(state)?;
            render_tee(&anatomy, grid, &TeeParams::default(), seed).map_err(wrap)
        }
        Modality::Ct => {
            let params = match spec.age {
                Age::Adult => CtParams::adult(),
                Age::Pediatric => CtParams::pediatric(),
            };
            // Only the systolic frame is blurred by motion; the diastolic one is still.
            let window: &[f64] = if state == ValveState::Open { ct_open_window(spec.age) } else { &[0.0] };
            let anatomies = match state {
                ValveState::Open => {
                    window.iter().map(|&f| anatomy_between(phantom, f)).collect::<Result<Vec<_>, _>>()?
                }
                ValveState::Closed => vec![phantom.anatomy(state)?],
            };
            let refs: Vec<&dyn crate::anatomy::Anatomy> = anatomies.iter().map(|a| a as _).collect();
            render_ct(&refs, grid, &params, seed).map_err(wrap)
        }
    }
}

fn count_labels(
    phantom: &Phantom,
    seg_open: &LabelVolume,
    seg_closed: &LabelVolume,
) -> Result<Vec<(String, usize, usize)>, CaseWriteError> {
    let count = |seg: &LabelVolume, label: u16| seg.data().iter().filter(|&&v| v == label).count();
    let mut rows = Vec::new();
    for (name, &label) in &phantom.labels {
        let (o, c) = (count(seg_open, label), count(seg_closed, label));
        for (state, n) in [("open", o), ("closed", c)] {
            if n == 0 {
                return Err(CaseWriteError::EmptyLabel { state, name: name.clone(), label });
            }
        }
        rows.push((name.clone(), o, c));
    }
    Ok(rows)
}

fn manifest(spec: &CaseSpec, phantom: &Phantom) -> Manifest {
    Manifest {
        case_id: spec.case_id(),
        group: phantom.group(),
        modality: spec.modality,
        open_image: Some("open.nii.gz".into()),
        closed_image: Some("closed.nii.gz".into()),
        image: None,
        open_frame: None,
        closed_frame: None,
        open_segmentation: "seg_open.nii.gz".into(),
        closed_segmentation: Some("seg_closed.nii.gz".into()),
        leaflet_labels: phantom.labels.clone(),
        thickness_mm: Some(phantom.thickness_mm),
        pressure_mmhg: None,
        medial_surface: None,
    }
}

/// `truth/phantom.json`: how the case was made.
#[derive(Serialize)]
struct PhantomRecord<'a> {
    case_id: String,
    valve: ValveType,
    age: Age,
    modality: &'static str,
    seed: u64,
    size: ImageSize,
    grid_dims: [usize; 3],
    grid_spacing_mm: [f64; 3],
    grid_origin_mm: [f64; 3],
    thickness_mm: f64,
    parameters: &'a crate::params::ValveParams,
}

fn write_truth(spec: &CaseSpec, phantom: &Phantom, grid: &Geometry, dir: &Path) -> Result<(), CaseWriteError> {
    let truth = &phantom.truth;
    for (state, file) in [(ValveState::Open, "open_midsurface.vtk"), (ValveState::Closed, "closed_midsurface.vtk")] {
        let mut mesh = phantom.mesh(state).clone();
        add_truth_arrays(&mut mesh, truth)?;
        vt_mesh::write_mesh_auto(dir.join(file), &mesh)?;
    }
    write_json(&dir.join("strain.json"), truth)?;
    write_json(&dir.join("motion.json"), &phantom.motion.truth())?;
    let record = PhantomRecord {
        case_id: spec.case_id(),
        valve: spec.valve,
        age: spec.age,
        modality: spec.modality.as_str(),
        seed: spec.seed,
        size: spec.size,
        grid_dims: grid.dims,
        grid_spacing_mm: [grid.spacing.x, grid.spacing.y, grid.spacing.z],
        grid_origin_mm: [grid.origin.x, grid.origin.y, grid.origin.z],
        thickness_mm: phantom.thickness_mm,
        parameters: &phantom.spec.params,
    };
    write_json(&dir.join("phantom.json"), &record)
}

/// Per-triangle exact strain as cell arrays, so the truth meshes show the strain map
/// in ParaView or Slicer. Triangles outside the evaluated u range (near the
/// commissures, where the leaflet degenerates) hold 0 and `truth_evaluated` = 0:
/// not NaN, which VTK's ASCII reader cannot parse.
fn add_truth_arrays(mesh: &mut TriMesh, truth: &StrainTruth) -> Result<(), CaseWriteError> {
    let column = |f: fn(&crate::truth::StrainRecord) -> f64| -> Vec<f64> {
        truth.triangles.iter().map(|t| t.exact.as_ref().map_or(0.0, f)).collect()
    };
    mesh.set_cell_array(DataArray::new("truth_areal_strain", 1, column(|r| r.areal)))?;
    mesh.set_cell_array(DataArray::new("truth_gl_magnitude", 1, column(|r| r.magnitude)))?;
    mesh.set_cell_array(DataArray::new("truth_effective_strain", 1, column(|r| r.effective)))?;
    let evaluated = truth.triangles.iter().map(|t| f64::from(u8::from(t.evaluated))).collect();
    mesh.set_cell_array(DataArray::new("truth_evaluated", 1, evaluated))?;
    Ok(())
}

fn create_dir(dir: &Path) -> Result<(), CaseWriteError> {
    std::fs::create_dir_all(dir).map_err(|source| CaseWriteError::Io { path: dir.to_path_buf(), source })
}

/// Pretty JSON, written atomically. Non-finite numbers become `null` (JSON has no NaN).
fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), CaseWriteError> {
    let json_err = |message: String| CaseWriteError::Json { path: path.to_path_buf(), message };
    let io_err = |source| CaseWriteError::Io { path: path.to_path_buf(), source };
    let text = serde_json::to_string_pretty(value).map_err(|e| json_err(e.to_string()))?;
    vt_atomic_file::write_bytes(path, text.as_bytes()).map_err(io_err)
}

/// The preview of a written case: open frame with its segmentation on top, closed
/// frame with its segmentation below (three orthogonal mid-slices each).
pub fn write_case_preview(case_dir: &Path, png: &Path) -> Result<(), CaseWriteError> {
    let manifest_path = case_dir.join("case.yaml");
    let (case, _warnings) = vt_case::Case::load(&manifest_path)?;
    let window = match case.manifest.modality {
        Modality::Tee => (0.0, 255.0),
        Modality::Ct => (-200.0, 700.0),
    };
    let mut rows = Vec::new();
    let closed_seg = case.read_closed_segmentation()?;
    for (image, seg) in
        [(case.read_open_image()?, Some(case.read_open_segmentation()?)), (case.read_closed_image()?, closed_seg)]
    {
        let overlays: Vec<(&LabelVolume, [u8; 3])> = seg.iter().map(|s| (s, [255, 80, 40])).collect();
        rows.push(preview_image(&image, &overlays, window).map_err(CaseWriteError::Preview)?);
    }
    let stacked = stack_vertically(&rows);
    // Small test grids give panels of ~50 pixels: enlarge to at least ~600 pixels wide.
    let factor = (600 / stacked.width.max(1)).max(1);
    write_png(&upscale(&stacked, factor), png).map_err(CaseWriteError::Preview)
}
