//! Running one vt-graph step for a case inside a node: on a blocking thread, with the run's
//! parameters from its CaseInfo, progress published as it goes, and a fatal error turned
//! into the run's failure report (so the worker waiting for the run hears of it).

use std::sync::Arc;

use tokio::sync::mpsc::UnboundedSender;
use vt_graph::{GraphError, StepContext};
use vt_msgs::{CaseInfo, CaseReport, Progress, RosMessage};
use vt_pipeline::PipelineParams;
use vt_ros::transfer::LargePublisher;
use vt_ros::{topics, Logger, NodeRuntime, TopicPublisher, TopicSpec};

use crate::{failure_report, header, min_readers, progress_sender, ProgressObserver};

/// A large publisher shared by a node's case tasks (one transfer at a time per topic).
pub type SharedLarge<T> = Arc<tokio::sync::Mutex<LargePublisher<T>>>;

/// Shares a large publisher between case tasks.
pub fn shared<T: RosMessage>(publisher: LargePublisher<T>) -> SharedLarge<T> {
    Arc::new(tokio::sync::Mutex::new(publisher))
}

/// Shared by a node's case tasks.
#[derive(Clone)]
pub struct StepRunner {
    node: String,
    progress: UnboundedSender<Progress>,
    reports: Arc<TopicPublisher<CaseReport>>,
    log: Logger,
}

impl StepRunner {
    pub fn new(rt: &mut NodeRuntime) -> Result<Self, vt_ros::RosError> {
        let log = rt.logger().clone();
        let progress = progress_sender(rt.publisher(&topics::PROGRESS)?, log.clone());
        let reports = Arc::new(rt.publisher(&topics::CASE_REPORT)?);
        Ok(StepRunner { node: rt.full_name(), progress, reports, log })
    }

    pub fn log(&self) -> &Logger {
        &self.log
    }

    /// Runs `work` for the case and run of `info`. `None` when the step failed fatally; the
    /// failure report has then been published.
    pub async fn run<T: Send + 'static>(
        &self,
        step: &'static str,
        info: &CaseInfo,
        work: impl FnOnce(&StepContext) -> Result<T, GraphError> + Send + 'static,
    ) -> Option<T> {
        let (case_id, run_id) = (info.header.case_id.clone(), info.header.run_id.clone());
        let params = match run_params(info) {
            Ok(p) => p,
            Err(e) => {
                self.fail(&case_id, &run_id, step, &e).await;
                return None;
            }
        };
        self.log.info(&format!("case {case_id} run {run_id}: {step}"));
        let observer = ProgressObserver::new(header(&case_id, &run_id, &self.node), self.progress.clone());
        let node = self.node.clone();
        let (case, run) = (case_id.clone(), run_id.clone());
        let joined = tokio::task::spawn_blocking(move || {
            let ctx = StepContext { case_id: &case, run_id: &run, node: &node, params: &params, observer: &observer };
            work(&ctx)
        })
        .await;
        let error = match joined {
            Ok(Ok(value)) => return Some(value),
            Ok(Err(e)) => e.to_string(),
            Err(e) => format!("the step crashed: {e}"),
        };
        self.fail(&case_id, &run_id, step, &error).await;
        None
    }

    /// Publishes a small message; a failure ends the run.
    pub async fn publish<T: RosMessage + Send + 'static>(
        &self,
        publisher: &TopicPublisher<T>,
        info: &CaseInfo,
        message: T,
    ) {
        if let Err(e) = publisher.publish(message).await {
            self.fail_info(info, "publish", &e.to_string()).await;
        }
    }

    /// Publishes a large message to its consumers; a failure ends the run.
    pub async fn publish_large<T: RosMessage + Send + Sync + 'static>(
        &self,
        publisher: &SharedLarge<T>,
        spec: &TopicSpec,
        info: &CaseInfo,
        message: &T,
    ) {
        if let Err(e) = publisher.lock().await.publish(message, min_readers(spec)).await {
            self.fail_info(info, "publish", &e.to_string()).await;
        }
    }

    async fn fail_info(&self, info: &CaseInfo, step: &str, error: &str) {
        self.fail(&info.header.case_id, &info.header.run_id, step, error).await;
    }

    /// Ends a run that cannot go on: its failure report on `case/report`.
    pub async fn fail(&self, case_id: &str, run_id: &str, step: &str, error: &str) {
        self.log.error(&format!("case {case_id} run {run_id}: {step}: {error}"));
        let report = failure_report(case_id, run_id, &self.node, step, error);
        if let Err(e) = self.reports.publish(report).await {
            self.log.error(&format!("cannot publish the failure report: {e}"));
        }
    }
}

/// The run's parameters (CaseInfo carries them as canonical JSON).
pub fn run_params(info: &CaseInfo) -> Result<PipelineParams, String> {
    let params: PipelineParams = serde_json::from_str(&info.parameters_json)
        .map_err(|e| format!("the parameters of case {} are not valid: {e}", info.header.case_id))?;
    params.validate().map_err(|e| e.to_string())?;
    Ok(params)
}
