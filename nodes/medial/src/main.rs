//! The medial node: the open leaflets' mid-surface (or the case's imported surface) as the
//! FE model, per case. In: case/info, case/open_segmentation, case/imported_surface.
//! Out: medial/model.

use std::process::ExitCode;
use std::sync::Arc;

use tokio::sync::mpsc::unbounded_channel;
use vt_launch::NodeKind;
use vt_msgs::{CaseInfo, TriangleMesh, Volume};
use vt_nodes::{forward, forward_large, node_main, Runs, StepRunner, KEEP_RUNS};
use vt_ros::{topics, NodeRuntime};

fn main() -> ExitCode {
    node_main(NodeKind::Medial, run)
}

enum Input {
    Info(CaseInfo),
    Segmentation(Volume),
    Surface(TriangleMesh),
}

impl Input {
    fn run_id(&self) -> String {
        match self {
            Input::Info(m) => m.header.run_id.clone(),
            Input::Segmentation(m) => m.header.run_id.clone(),
            Input::Surface(m) => m.header.run_id.clone(),
        }
    }
}

#[derive(Default)]
struct Inputs {
    info: Option<CaseInfo>,
    segmentation: Option<Volume>,
    surface: Option<TriangleMesh>,
}

impl Inputs {
    fn ready(&self) -> bool {
        match &self.info {
            Some(info) => self.segmentation.is_some() && (!info.has_imported_surface || self.surface.is_some()),
            None => false,
        }
    }
}

async fn run(mut rt: NodeRuntime) -> anyhow::Result<()> {
    let (tx, mut inbox) = unbounded_channel();
    let (stop, log) = (rt.shutdown().clone(), rt.logger().clone());
    forward(rt.subscription(&topics::CASE_INFO)?, tx.clone(), Input::Info, stop.clone(), log.clone());
    forward_large(
        rt.large_subscription(&topics::OPEN_SEGMENTATION)?,
        tx.clone(),
        Input::Segmentation,
        stop.clone(),
        log.clone(),
    );
    forward(rt.subscription(&topics::IMPORTED_SURFACE)?, tx, Input::Surface, stop.clone(), log.clone());
    let models = Arc::new(rt.publisher(&topics::MEDIAL_MODEL)?);
    let steps = StepRunner::new(&mut rt)?;
    let mut runs = Runs::<Inputs>::new(KEEP_RUNS);
    while let Some(input) = vt_nodes::next_input(&mut inbox, &stop).await {
        let run_id = input.run_id();
        let inputs = runs.entry(&run_id);
        match input {
            Input::Info(m) => inputs.info = Some(m),
            Input::Segmentation(m) => inputs.segmentation = Some(m),
            Input::Surface(m) => inputs.surface = Some(m),
        }
        let Some(Inputs { info: Some(info), segmentation: Some(segmentation), surface }) =
            runs.take_if(&run_id, Inputs::ready)
        else {
            continue;
        };
        let (steps, models) = (steps.clone(), models.clone());
        tokio::spawn(async move {
            let step_info = info.clone();
            if let Some(model) = steps
                .run("medial", &info, move |ctx| vt_graph::medial(ctx, &step_info, &segmentation, surface.as_ref()))
                .await
            {
                steps.publish(&models, &info, model).await;
            }
        });
    }
    Ok(())
}
