//! Our messages, one [`ros_message!`] each, in the field order of `msgs/msg/*.msg` (the
//! comments there say what each field means; the tests check the two agree).

use crate::macros::{case_message, step_message};
use crate::{ros_message, Header, Point, Vector3};

ros_message! {
    /// Where a message came from (see Provenance.msg).
    Provenance = "valvetrack_msgs" / "Provenance" {
        node: String,
        version: String,
        parameters_hash: String,
        input_hashes: Vec<String>,
        content_hash: String,
    }
}

ros_message! {
    /// The header of every case message.
    CaseHeader = "valvetrack_msgs" / "CaseHeader" {
        header: Header,
        case_id: String,
        run_id: String,
        provenance: Provenance,
    }
}

ros_message! {
    /// A voxel grid in RAS millimetres.
    VolumeGeometry = "valvetrack_msgs" / "VolumeGeometry" {
        dims: [u32; 3],
        spacing: [f64; 3],
        origin: [f64; 3],
        direction: [f64; 9],
    }
}

ros_message! {
    /// A 3D image or label map.
    Volume = "valvetrack_msgs" / "Volume" {
        [
            const ENCODING_GRAY_F32: u8 = 0;
            const ENCODING_LABEL_U16: u8 = 1;
            const ENCODING_BINARY_U8: u8 = 2;
        ]
        header: CaseHeader,
        role: String,
        geometry: VolumeGeometry,
        encoding: u8,
        #[serde(with = "serde_bytes")]
        data: Vec<u8>,
    }
}

ros_message! {
    /// A named per-vertex or per-triangle mesh array.
    DataArray = "valvetrack_msgs" / "DataArray" {
        name: String,
        components: u32,
        values: Vec<f64>,
    }
}

ros_message! {
    /// A triangulated leaflet surface.
    TriangleMesh = "valvetrack_msgs" / "TriangleMesh" {
        [
            const BOUNDARY_INTERIOR: u8 = 0;
            const BOUNDARY_ATTACHED: u8 = 1;
            const BOUNDARY_FREE_EDGE: u8 = 2;
        ]
        header: CaseHeader,
        role: String,
        vertices: Vec<f64>,
        triangles: Vec<u32>,
        leaflet: Vec<u16>,
        #[serde(with = "serde_bytes")]
        boundary: Vec<u8>,
        point_data: Vec<DataArray>,
        cell_data: Vec<DataArray>,
    }
}

ros_message! {
    /// The valve's axis.
    ValveAxis = "valvetrack_msgs" / "ValveAxis" {
        centre: Point,
        direction: Vector3,
    }
}

ros_message! {
    /// How a pipeline step went.
    StepOutcome = "valvetrack_msgs" / "StepOutcome" {
        step: String,
        ok: bool,
        error: String,
        duration_s: f64,
        convergence: Vec<ConvergenceSeries>,
    }
}

ros_message! {
    /// One convergence curve of a step (Convergence data travels in every step message's
    /// `StepOutcome.convergence`; there is no separate topic): the values a solver reported
    /// per iteration under (`stage`, `name`), wall-clock values left out, so the curves are
    /// as deterministic as the step and the audit compares them like any output.
    ConvergenceSeries = "valvetrack_msgs" / "ConvergenceSeries" {
        stage: String,
        name: String,
        iterations: Vec<u64>,
        values: Vec<f64>,
    }
}

ros_message! {
    /// The open valve's FE model.
    MedialModel = "valvetrack_msgs" / "MedialModel" {
        header: CaseHeader,
        outcome: StepOutcome,
        mesh: TriangleMesh,
        axis: ValveAxis,
    }
}

ros_message! {
    /// A 12-DOF affine map, fixed RAS → moving RAS.
    AffineTransform = "valvetrack_msgs" / "AffineTransform" {
        name: String,
        matrix: [f64; 16],
    }
}

ros_message! {
    /// u of φ(x) = x + u(x) on a grid.
    DisplacementField = "valvetrack_msgs" / "DisplacementField" {
        name: String,
        geometry: VolumeGeometry,
        data: Vec<f64>,
    }
}

ros_message! {
    /// A registration: affine, warp and inverse warp.
    Registration = "valvetrack_msgs" / "Registration" {
        affine: AffineTransform,
        warp: DisplacementField,
        inverse_warp: DisplacementField,
    }
}

ros_message! {
    /// Step 1: the direct registration and segmentation.
    DirectRegistration = "valvetrack_msgs" / "DirectRegistration" {
        header: CaseHeader,
        outcome: StepOutcome,
        registration: Registration,
        segmentation: Volume,
    }
}

ros_message! {
    /// One kept FE configuration.
    FeFrame = "valvetrack_msgs" / "FeFrame" {
        header: CaseHeader,
        index: u32,
        count: u32,
        time_s: f64,
        mesh: TriangleMesh,
    }
}

ros_message! {
    /// How the FE closure went.
    FeSummary = "valvetrack_msgs" / "FeSummary" {
        converged: bool,
        steps: u32,
        newton_iterations: u32,
        min_gap_mm: f64,
        triangles: u32,
        simulated_time_s: f64,
    }
}

ros_message! {
    /// The FE closure: kept frames and summary.
    FeClosure = "valvetrack_msgs" / "FeClosure" {
        header: CaseHeader,
        outcome: StepOutcome,
        summary: FeSummary,
        has_summary: bool,
        frames: Vec<FeFrame>,
    }
}

ros_message! {
    /// The FE prior, φ3 and the tracked closed valve.
    TrackingResult = "valvetrack_msgs" / "TrackingResult" {
        header: CaseHeader,
        outcome: StepOutcome,
        prior_steps: Vec<Registration>,
        prior_binaries: Vec<Volume>,
        prior_extension: Vec<DisplacementField>,
        synthetic: Volume,
        phi3: Registration,
        proposed: Volume,
        tracked: TriangleMesh,
    }
}

ros_message! {
    /// Per-triangle strain in one mode.
    StrainField = "valvetrack_msgs" / "StrainField" {
        mode: String,
        areal: Vec<f64>,
        gl_magnitude: Vec<f64>,
        effective: Vec<f64>,
    }
}

ros_message! {
    /// Area-weighted summary of one measure.
    Statistic = "valvetrack_msgs" / "Statistic" {
        mean: f64,
        min: f64,
        max: f64,
    }
}

ros_message! {
    /// Strain statistics of one leaflet (or "all") in one mode.
    LeafletStatistics = "valvetrack_msgs" / "LeafletStatistics" {
        leaflet: String,
        mode: String,
        areal: Statistic,
        gl_magnitude: Statistic,
        effective: Statistic,
    }
}

ros_message! {
    /// Strain per triangle and per leaflet.
    StrainResult = "valvetrack_msgs" / "StrainResult" {
        header: CaseHeader,
        outcome: StepOutcome,
        exact: StrainField,
        paper: StrainField,
        reference_areas: Vec<f64>,
        statistics: Vec<LeafletStatistics>,
    }
}

ros_message! {
    /// A case's metadata as read by the ingest node.
    CaseInfo = "valvetrack_msgs" / "CaseInfo" {
        header: CaseHeader,
        case_dir: String,
        out_dir: String,
        group: String,
        modality: String,
        leaflet_names: Vec<String>,
        leaflet_labels: Vec<u16>,
        thickness_mm: f64,
        pressure_mmhg: f64,
        parameters_json: String,
        has_closed_segmentation: bool,
        has_imported_surface: bool,
    }
}

ros_message! {
    /// A case's report.
    CaseReport = "valvetrack_msgs" / "CaseReport" {
        header: CaseHeader,
        group: String,
        modality: String,
        complete: bool,
        msd_direct_mm: f64,
        msd_proposed_mm: f64,
        dice_direct: f64,
        dice_proposed: f64,
        errors: Vec<String>,
        out_dir: String,
        report_json: String,
    }
}

ros_message! {
    /// Progress of a case step.
    Progress = "valvetrack_msgs" / "Progress" {
        header: CaseHeader,
        stage: String,
        fraction: f64,
        message: String,
    }
}

ros_message! {
    /// A request to process a case.
    CaseRequest = "valvetrack_msgs" / "CaseRequest" {
        header: Header,
        request_id: String,
        case_path: String,
        out_dir: String,
        parameters_json: String,
    }
}

ros_message! {
    /// A worker's heartbeat.
    WorkerStatus = "valvetrack_msgs" / "WorkerStatus" {
        [
            const STATE_READY: u8 = 0;
            const STATE_BUSY: u8 = 1;
            const STATE_STOPPING: u8 = 2;
        ]
        header: Header,
        worker: String,
        action: String,
        host: String,
        version: String,
        capacity: u32,
        active_cases: Vec<String>,
        state: u8,
    }
}

ros_message! {
    /// One piece of a large message.
    Chunk = "valvetrack_msgs" / "Chunk" {
        type_name: String,
        writer: String,
        transfer_id: u64,
        index: u32,
        count: u32,
        total_bytes: u64,
        sha256: String,
        #[serde(with = "serde_bytes")]
        data: Vec<u8>,
    }
}

ros_message! {
    /// A reader's confirmation of a transfer.
    ChunkAck = "valvetrack_msgs" / "ChunkAck" {
        reader: String,
        writer: String,
        transfer_id: u64,
        ok: bool,
        error: String,
    }
}

ros_message! {
    /// The goal of the ProcessCase action.
    ProcessCaseGoal = "valvetrack_msgs" / action "ProcessCase_Goal" {
        case_id: String,
        case_path: String,
        out_dir: String,
        parameters_json: String,
        run_id: String,
    }
}

ros_message! {
    /// The result of the ProcessCase action.
    ProcessCaseResult = "valvetrack_msgs" / action "ProcessCase_Result" {
        ok: bool,
        error: String,
        report: CaseReport,
    }
}

ros_message! {
    /// The feedback of the ProcessCase action.
    ProcessCaseFeedback = "valvetrack_msgs" / action "ProcessCase_Feedback" {
        progress: Progress,
    }
}

case_message!(Volume, TriangleMesh, FeFrame, CaseInfo, CaseReport, Progress);
step_message!(MedialModel, DirectRegistration, FeClosure, TrackingResult, StrainResult);
