//! The strain node: strain of the tracked valve, then the evaluation, the truth comparison
//! (phantoms), the report and every output file of the case. In: every case message.
//! Out: strain/result, strain/marker (the strain map as a visualization_msgs/Marker), case/report (the
//! run's last message), the files in the case's out_dir.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use tokio::sync::mpsc::unbounded_channel;
use vt_graph::{CaseInputMessages, MarkerStyle};
use vt_launch::NodeKind;
use vt_msgs::{CaseInfo, DirectRegistration, FeClosure, MedialModel, TrackingResult, TriangleMesh, Volume};
use vt_nodes::{forward, forward_large, next_input, node_main, shared, Runs, StepRunner, KEEP_RUNS};
use vt_ros::{topics, NodeRuntime};

fn main() -> ExitCode {
    node_main(NodeKind::Strain, run)
}

enum Input {
    Info(CaseInfo),
    Open(Volume),
    Closed(Volume),
    OpenSegmentation(Volume),
    ClosedSegmentation(Volume),
    Surface(TriangleMesh),
    Direct(DirectRegistration),
    Model(MedialModel),
    Closure(FeClosure),
    Tracking(TrackingResult),
}

impl Input {
    fn run_id(&self) -> String {
        let header = match self {
            Input::Info(m) => &m.header,
            Input::Open(m) | Input::Closed(m) | Input::OpenSegmentation(m) | Input::ClosedSegmentation(m) => &m.header,
            Input::Surface(m) => &m.header,
            Input::Direct(m) => &m.header,
            Input::Model(m) => &m.header,
            Input::Closure(m) => &m.header,
            Input::Tracking(m) => &m.header,
        };
        header.run_id.clone()
    }
}

#[derive(Default)]
struct Inputs {
    info: Option<CaseInfo>,
    open: Option<Volume>,
    closed: Option<Volume>,
    open_segmentation: Option<Volume>,
    closed_segmentation: Option<Volume>,
    surface: Option<TriangleMesh>,
    direct: Option<DirectRegistration>,
    model: Option<MedialModel>,
    closure: Option<FeClosure>,
    tracking: Option<TrackingResult>,
}

impl Inputs {
    fn ready(&self) -> bool {
        let Some(info) = &self.info else { return false };
        self.open.is_some()
            && self.closed.is_some()
            && self.open_segmentation.is_some()
            && (!info.has_closed_segmentation || self.closed_segmentation.is_some())
            && (!info.has_imported_surface || self.surface.is_some())
            && self.direct.is_some()
            && self.model.is_some()
            && self.closure.is_some()
            && self.tracking.is_some()
    }

    /// The complete set, once [`Inputs::ready`].
    fn complete(self) -> Option<(CaseInputMessages, DirectRegistration, MedialModel, FeClosure, TrackingResult)> {
        let case = CaseInputMessages {
            info: self.info?,
            open: self.open?,
            closed: self.closed?,
            open_segmentation: self.open_segmentation?,
            closed_segmentation: self.closed_segmentation,
            imported_surface: self.surface,
        };
        Some((case, self.direct?, self.model?, self.closure?, self.tracking?))
    }
}

async fn run(mut rt: NodeRuntime) -> anyhow::Result<()> {
    let (tx, mut inbox) = unbounded_channel();
    let (stop, log) = (rt.shutdown().clone(), rt.logger().clone());
    forward(rt.subscription(&topics::CASE_INFO)?, tx.clone(), Input::Info, stop.clone(), log.clone());
    forward_large(rt.large_subscription(&topics::OPEN_FRAME)?, tx.clone(), Input::Open, stop.clone(), log.clone());
    forward_large(rt.large_subscription(&topics::CLOSED_FRAME)?, tx.clone(), Input::Closed, stop.clone(), log.clone());
    let open_segmentations = rt.large_subscription(&topics::OPEN_SEGMENTATION)?;
    forward_large(open_segmentations, tx.clone(), Input::OpenSegmentation, stop.clone(), log.clone());
    let closed_segmentations = rt.large_subscription(&topics::CLOSED_SEGMENTATION)?;
    forward_large(closed_segmentations, tx.clone(), Input::ClosedSegmentation, stop.clone(), log.clone());
    forward(rt.subscription(&topics::IMPORTED_SURFACE)?, tx.clone(), Input::Surface, stop.clone(), log.clone());
    forward_large(
        rt.large_subscription(&topics::DIRECT_REGISTRATION)?,
        tx.clone(),
        Input::Direct,
        stop.clone(),
        log.clone(),
    );
    forward(rt.subscription(&topics::MEDIAL_MODEL)?, tx.clone(), Input::Model, stop.clone(), log.clone());
    forward_large(rt.large_subscription(&topics::FE_CLOSURE)?, tx.clone(), Input::Closure, stop.clone(), log.clone());
    forward_large(rt.large_subscription(&topics::TRACKING_RESULT)?, tx, Input::Tracking, stop.clone(), log.clone());
    let strains = shared(rt.large_publisher(&topics::STRAIN_RESULT)?);
    let markers = Arc::new(rt.publisher(&topics::STRAIN_MARKER)?);
    let reports = Arc::new(rt.publisher(&topics::CASE_REPORT)?);
    let steps = StepRunner::new(&mut rt)?;
    let mut runs = Runs::<Inputs>::new(KEEP_RUNS);
    while let Some(input) = next_input(&mut inbox, &stop).await {
        let run_id = input.run_id();
        let inputs = runs.entry(&run_id);
        match input {
            Input::Info(m) => inputs.info = Some(m),
            Input::Open(m) => inputs.open = Some(m),
            Input::Closed(m) => inputs.closed = Some(m),
            Input::OpenSegmentation(m) => inputs.open_segmentation = Some(m),
            Input::ClosedSegmentation(m) => inputs.closed_segmentation = Some(m),
            Input::Surface(m) => inputs.surface = Some(m),
            Input::Direct(m) => inputs.direct = Some(m),
            Input::Model(m) => inputs.model = Some(m),
            Input::Closure(m) => inputs.closure = Some(m),
            Input::Tracking(m) => inputs.tracking = Some(m),
        }
        let Some((case, direct, model, closure, tracking)) =
            runs.take_if(&run_id, Inputs::ready).and_then(Inputs::complete)
        else {
            continue;
        };
        let (steps, strains, markers, reports) = (steps.clone(), strains.clone(), markers.clone(), reports.clone());
        let log = log.clone();
        tokio::spawn(async move {
            let info = case.info.clone();
            // Shared by the two steps (the tracking result is tens of MB): no copies.
            let (model, closure, tracking) = (Arc::new(model), Arc::new(closure), Arc::new(tracking));
            let (m, c, t, step_info) = (model.clone(), closure.clone(), tracking.clone(), info.clone());
            let Some(strain) =
                steps.run("strain", &info, move |ctx| vt_graph::strain(ctx, &step_info, &m, &c, &t)).await
            else {
                return;
            };
            steps.publish_large(&strains, &topics::STRAIN_RESULT, &info, &strain).await;
            // The strain map for Foxglove, before the report (the run's last message).
            match vt_graph::strain_marker(&tracking, &strain, MarkerStyle::default()) {
                Ok(Some(marker)) => steps.publish(&markers, &info, marker).await,
                Ok(None) => {}
                Err(e) => {
                    log.error(&format!("case {} run {}: strain marker: {e}", info.header.case_id, info.header.run_id))
                }
            }
            let out_dir = PathBuf::from(&info.out_dir);
            if let Some(report) = steps
                .run("report", &info, move |ctx| {
                    vt_graph::report(ctx, &case, &direct, &model, &closure, &tracking, &strain, &out_dir)
                })
                .await
            {
                steps.publish(&reports, &info, report).await;
            }
        });
    }
    Ok(())
}
