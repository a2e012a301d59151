//! The fesim node: the FE closure of each case (annulus motion from the direct
//! registration, pressure, contact). In: case/info, medial/model, direct/registration.
//! Out: fe/closure (all kept frames and the summary) and fe/frames (each frame, for watchers).

use std::process::ExitCode;
use std::sync::Arc;

use tokio::sync::mpsc::unbounded_channel;
use vt_launch::NodeKind;
use vt_msgs::{CaseInfo, DirectRegistration, MedialModel};
use vt_nodes::{forward, forward_large, next_input, node_main, shared, Runs, StepRunner, KEEP_RUNS};
use vt_ros::{topics, NodeRuntime};

fn main() -> ExitCode {
    node_main(NodeKind::Fesim, run)
}

enum Input {
    Info(CaseInfo),
    Model(MedialModel),
    Direct(DirectRegistration),
}

impl Input {
    fn run_id(&self) -> String {
        match self {
            Input::Info(m) => m.header.run_id.clone(),
            Input::Model(m) => m.header.run_id.clone(),
            Input::Direct(m) => m.header.run_id.clone(),
        }
    }
}

#[derive(Default)]
struct Inputs {
    info: Option<CaseInfo>,
    model: Option<MedialModel>,
    direct: Option<DirectRegistration>,
}

impl Inputs {
    fn ready(&self) -> bool {
        self.info.is_some() && self.model.is_some() && self.direct.is_some()
    }
}

async fn run(mut rt: NodeRuntime) -> anyhow::Result<()> {
    let (tx, mut inbox) = unbounded_channel();
    let (stop, log) = (rt.shutdown().clone(), rt.logger().clone());
    forward(rt.subscription(&topics::CASE_INFO)?, tx.clone(), Input::Info, stop.clone(), log.clone());
    forward(rt.subscription(&topics::MEDIAL_MODEL)?, tx.clone(), Input::Model, stop.clone(), log.clone());
    forward_large(rt.large_subscription(&topics::DIRECT_REGISTRATION)?, tx, Input::Direct, stop.clone(), log.clone());
    let closures = shared(rt.large_publisher(&topics::FE_CLOSURE)?);
    let frames = Arc::new(rt.publisher(&topics::FE_FRAMES)?);
    let steps = StepRunner::new(&mut rt)?;
    let mut runs = Runs::<Inputs>::new(KEEP_RUNS);
    while let Some(input) = next_input(&mut inbox, &stop).await {
        let run_id = input.run_id();
        let inputs = runs.entry(&run_id);
        match input {
            Input::Info(m) => inputs.info = Some(m),
            Input::Model(m) => inputs.model = Some(m),
            Input::Direct(m) => inputs.direct = Some(m),
        }
        let Some(Inputs { info: Some(info), model: Some(model), direct: Some(direct) }) =
            runs.take_if(&run_id, Inputs::ready)
        else {
            continue;
        };
        let (steps, closures, frames) = (steps.clone(), closures.clone(), frames.clone());
        tokio::spawn(async move {
            let step_info = info.clone();
            let Some(closure) = steps.run("fe", &info, move |ctx| vt_graph::fe(ctx, &step_info, &model, &direct)).await
            else {
                return;
            };
            // The frames inside the closure have empty headers (its content hash covers them so); on
            // their own topic each carries the closure's, so a watcher knows its case and run.
            for frame in &closure.frames {
                let frame = vt_msgs::FeFrame { header: closure.header.clone(), ..frame.clone() };
                steps.publish(&frames, &info, frame).await;
            }
            steps.publish_large(&closures, &topics::FE_CLOSURE, &info, &closure).await;
        });
    }
    Ok(())
}
