//! The register node: every registration of a case. Step 1, the direct registration of the
//! open frame to the closed one (In: case/info and the open/closed frames and open
//! segmentation; Out: direct/registration). Then, once the FE closure is in, the FE prior,
//! φ3 and the tracked closed valve (In: also medial/model, fe/closure; Out: tracking/result).

use std::process::ExitCode;
use std::sync::Arc;

use tokio::sync::mpsc::unbounded_channel;
use vt_launch::NodeKind;
use vt_msgs::{CaseInfo, FeClosure, MedialModel, Volume};
use vt_nodes::{forward, forward_large, next_input, node_main, shared, Runs, StepRunner, KEEP_RUNS};
use vt_ros::{topics, NodeRuntime};

fn main() -> ExitCode {
    node_main(NodeKind::Register, run)
}

enum Input {
    Info(CaseInfo),
    Open(Volume),
    Closed(Volume),
    OpenSegmentation(Volume),
    Model(MedialModel),
    Closure(FeClosure),
}

impl Input {
    fn run_id(&self) -> String {
        match self {
            Input::Info(m) => m.header.run_id.clone(),
            Input::Open(m) | Input::Closed(m) | Input::OpenSegmentation(m) => m.header.run_id.clone(),
            Input::Model(m) => m.header.run_id.clone(),
            Input::Closure(m) => m.header.run_id.clone(),
        }
    }
}

/// A run's inputs; the images are shared by the two steps.
#[derive(Default)]
struct Inputs {
    info: Option<Arc<CaseInfo>>,
    open: Option<Arc<Volume>>,
    closed: Option<Arc<Volume>>,
    open_segmentation: Option<Arc<Volume>>,
    model: Option<MedialModel>,
    closure: Option<FeClosure>,
    direct_started: bool,
}

impl Inputs {
    fn images(&self) -> Option<(Arc<CaseInfo>, Arc<Volume>, Arc<Volume>, Arc<Volume>)> {
        Some((self.info.clone()?, self.open.clone()?, self.closed.clone()?, self.open_segmentation.clone()?))
    }

    fn tracking_ready(&self) -> bool {
        self.images().is_some() && self.model.is_some() && self.closure.is_some()
    }
}

async fn run(mut rt: NodeRuntime) -> anyhow::Result<()> {
    let (tx, mut inbox) = unbounded_channel();
    let (stop, log) = (rt.shutdown().clone(), rt.logger().clone());
    forward(rt.subscription(&topics::CASE_INFO)?, tx.clone(), Input::Info, stop.clone(), log.clone());
    forward_large(rt.large_subscription(&topics::OPEN_FRAME)?, tx.clone(), Input::Open, stop.clone(), log.clone());
    forward_large(rt.large_subscription(&topics::CLOSED_FRAME)?, tx.clone(), Input::Closed, stop.clone(), log.clone());
    let segmentations = rt.large_subscription(&topics::OPEN_SEGMENTATION)?;
    forward_large(segmentations, tx.clone(), Input::OpenSegmentation, stop.clone(), log.clone());
    forward(rt.subscription(&topics::MEDIAL_MODEL)?, tx.clone(), Input::Model, stop.clone(), log.clone());
    forward_large(rt.large_subscription(&topics::FE_CLOSURE)?, tx, Input::Closure, stop.clone(), log.clone());
    let directs = shared(rt.large_publisher(&topics::DIRECT_REGISTRATION)?);
    let trackings = shared(rt.large_publisher(&topics::TRACKING_RESULT)?);
    let steps = StepRunner::new(&mut rt)?;
    let mut runs = Runs::<Inputs>::new(KEEP_RUNS);
    while let Some(input) = next_input(&mut inbox, &stop).await {
        let run_id = input.run_id();
        let inputs = runs.entry(&run_id);
        match input {
            Input::Info(m) => inputs.info = Some(Arc::new(m)),
            Input::Open(m) => inputs.open = Some(Arc::new(m)),
            Input::Closed(m) => inputs.closed = Some(Arc::new(m)),
            Input::OpenSegmentation(m) => inputs.open_segmentation = Some(Arc::new(m)),
            Input::Model(m) => inputs.model = Some(m),
            Input::Closure(m) => inputs.closure = Some(m),
        }
        if let (false, Some((info, open, closed, segmentation))) = (inputs.direct_started, inputs.images()) {
            inputs.direct_started = true;
            let (steps, directs) = (steps.clone(), directs.clone());
            tokio::spawn(async move {
                let step_info = info.clone();
                if let Some(direct) = steps
                    .run("direct_registration", &info, move |ctx| {
                        vt_graph::direct(ctx, &step_info, &open, &closed, &segmentation)
                    })
                    .await
                {
                    steps.publish_large(&directs, &topics::DIRECT_REGISTRATION, &info, &direct).await;
                }
            });
        }
        let Some(inputs) = runs.take_if(&run_id, Inputs::tracking_ready) else { continue };
        let (Some((info, open, closed, segmentation)), Some(model), Some(closure)) =
            (inputs.images(), inputs.model, inputs.closure)
        else {
            continue;
        };
        let (steps, trackings) = (steps.clone(), trackings.clone());
        tokio::spawn(async move {
            let step_info = info.clone();
            if let Some(tracking) = steps
                .run("tracking", &info, move |ctx| {
                    vt_graph::tracking(ctx, &step_info, &open, &closed, &segmentation, &model, &closure)
                })
                .await
            {
                steps.publish_large(&trackings, &topics::TRACKING_RESULT, &info, &tracking).await;
            }
        });
    }
    Ok(())
}
