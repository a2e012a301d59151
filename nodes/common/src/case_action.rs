//! The ProcessCase action (valvetrack_msgs/action/ProcessCase) on both sides: the worker's
//! server (goal = a case, feedback = progress, result = the report summary, cancel) and the
//! coordinator's client. Thin wrappers over ros2-client's action API that add what it leaves
//! out: a timeout on every wait (its service calls can wait forever on a dead peer) and
//! cancellation routed to the goal it names.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use futures::StreamExt;
use ros2_client::action::{
    ActionClient, ActionClientQosPolicies, ActionServerQosPolicies, AsyncActionServer, ExecutingGoalHandle,
    GoalEndStatus,
};
use ros2_client::action_msgs::GoalStatusEnum;
use ros2_client::qos::{Durability, History};
use ros2_client::{ActionTypeName, Name, Node, QosProfile, ServiceMapping};
use tokio::sync::watch;
use vt_msgs::{ProcessCaseFeedback, ProcessCaseGoal, ProcessCaseResult};

pub type GoalId = ros2_client::action_msgs::GoalId;
type Server = AsyncActionServer<ProcessCaseGoal, ProcessCaseResult, ProcessCaseFeedback>;
type Client = ActionClient<ProcessCaseGoal, ProcessCaseResult, ProcessCaseFeedback>;

#[derive(Debug, thiserror::Error)]
pub enum ActionError {
    #[error("cannot create the ProcessCase action {name}: {message}")]
    Create { name: String, message: String },
    #[error("{name}: no answer to the goal of case {case} within {timeout_s} s")]
    GoalTimeout { name: String, case: String, timeout_s: f64 },
    #[error("{name} rejected case {case} (the worker is full or stopping)")]
    Rejected { name: String, case: String },
    #[error("{name}: no result for case {case} within {timeout_s} s")]
    ResultTimeout { name: String, case: String, timeout_s: f64 },
    #[error("{name}: the worker was lost while running case {case}")]
    Lost { name: String, case: String },
    #[error("{name}: case {case} ended with status {status}")]
    Ended { name: String, case: String, status: String },
    #[error("{name}: {message}")]
    Transport { name: String, message: String },
}

/// The action's name in a worker's namespace: `<ns>/process_case`.
pub fn action_name(namespace: &str) -> Result<Name, ActionError> {
    let ns = if namespace.is_empty() { "/" } else { namespace };
    Name::new(ns, "process_case")
        .map_err(|e| ActionError::Create { name: format!("{ns}/process_case"), message: e.to_string() })
}

pub fn action_type() -> ActionTypeName {
    ActionTypeName::new(vt_msgs::PACKAGE, "ProcessCase")
}

// Reliable everywhere: a lost goal or result would stall a case until its timeout.
fn service_qos() -> QosProfile {
    QosProfile::publisher_default().history(History::KeepLast { depth: 16 })
}

fn feedback_qos() -> QosProfile {
    QosProfile::publisher_default().history(History::KeepLast { depth: 32 })
}

fn status_qos() -> QosProfile {
    QosProfile::publisher_default().history(History::KeepLast { depth: 1 }).durability(Durability::TransientLocal)
}

/// A case goal the server accepted and started executing.
pub struct RunningGoal {
    pub goal: ProcessCaseGoal,
    pub id: GoalId,
    handle: ExecutingGoalHandle<ProcessCaseGoal>,
    /// Becomes true when the client asks to cancel this goal.
    pub cancelled: watch::Receiver<bool>,
}

/// The worker side.
#[derive(Clone)]
pub struct CaseActionServer {
    server: Arc<Server>,
    name: String,
    cancels: Arc<Mutex<BTreeMap<GoalId, watch::Sender<bool>>>>,
}

impl CaseActionServer {
    pub fn new(node: &mut Node, namespace: &str) -> Result<Self, ActionError> {
        let name = action_name(namespace)?;
        let qos = ActionServerQosPolicies {
            goal_service: service_qos(),
            result_service: service_qos(),
            cancel_service: service_qos(),
            feedback_publisher: feedback_qos(),
            status_publisher: status_qos(),
        };
        let server = node
            .create_action_server(ServiceMapping::Enhanced, &name, &action_type(), qos)
            .map_err(|e| ActionError::Create { name: name.to_string(), message: format!("{e:?}") })?;
        Ok(CaseActionServer {
            server: Arc::new(AsyncActionServer::new(server)),
            name: name.to_string(),
            cancels: Arc::default(),
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// Waits for the next goal; accepts it when `accept` says so (given the goal), else
    /// rejects it and waits for the next.
    pub async fn next_goal(&self, accept: impl Fn(&ProcessCaseGoal) -> bool) -> Result<RunningGoal, ActionError> {
        loop {
            let new = self.server.receive_new_goal().await.map_err(|e| self.transport(format!("{e:?}")))?;
            let Some(goal) = self.server.get_new_goal(new.clone()) else { continue };
            if !accept(&goal) {
                self.server.reject_goal(new.clone()).await.map_err(|e| self.transport(format!("{e:?}")))?;
                continue;
            }
            let id = new.goal_id();
            let accepted = self.server.accept_goal(new).await.map_err(|e| self.transport(format!("{e:?}")))?;
            let handle =
                self.server.start_executing_goal(accepted).await.map_err(|e| self.transport(format!("{e:?}")))?;
            let (tx, rx) = watch::channel(false);
            self.lock_cancels().insert(id, tx);
            return Ok(RunningGoal { goal, id, handle, cancelled: rx });
        }
    }

    /// Routes cancel requests to their goals; runs until the server fails.
    pub async fn serve_cancels(&self) -> ActionError {
        loop {
            let request = match self.server.receive_cancel_request().await {
                Ok(r) => r,
                Err(e) => return self.transport(format!("{e:?}")),
            };
            let ours: Vec<GoalId> = {
                let cancels = self.lock_cancels();
                request.goals().filter(|g| cancels.contains_key(g)).collect()
            };
            for goal in &ours {
                if let Some(tx) = self.lock_cancels().get(goal) {
                    tx.send_replace(true);
                }
            }
            if let Err(e) = self.server.respond_to_cancel_requests(&request, ours.into_iter()).await {
                return self.transport(format!("{e:?}"));
            }
        }
    }

    pub async fn feedback(&self, goal: &RunningGoal, feedback: ProcessCaseFeedback) {
        // Feedback is advisory: a lost one is not worth failing the case for.
        let _ = self.server.publish_feedback(goal.handle.clone(), feedback).await;
    }

    /// Sends the result (succeeded, or canceled when the goal was cancelled) and forgets the goal.
    pub async fn finish(&self, goal: RunningGoal, result: ProcessCaseResult) -> Result<(), ActionError> {
        let status = if *goal.cancelled.borrow() { GoalEndStatus::Canceled } else { GoalEndStatus::Succeeded };
        self.lock_cancels().remove(&goal.id);
        let send = self.server.send_result_response(goal.handle, status, result);
        match tokio::time::timeout(Duration::from_secs(10), send).await {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(self.transport(format!("sending the result: {e:?}"))),
            Err(_) => Err(self.transport("sending the result timed out after 10 s".into())),
        }
    }

    fn lock_cancels(&self) -> std::sync::MutexGuard<'_, BTreeMap<GoalId, watch::Sender<bool>>> {
        // A poisoned lock only means another task panicked while holding it; the map is still usable.
        self.cancels.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn transport(&self, message: String) -> ActionError {
        ActionError::Transport { name: self.name.clone(), message }
    }
}

/// The coordinator side: one per worker.
pub struct CaseActionClient {
    client: Client,
    name: String,
}

/// Timeouts of one case on a worker.
#[derive(Debug, Clone, Copy)]
pub struct CaseTimeouts {
    pub goal: Duration,
    pub result: Duration,
}

impl CaseActionClient {
    /// The client of the action `action` (a full name like `/vt/w1/process_case`).
    pub fn new(node: &mut Node, action: &str) -> Result<Self, ActionError> {
        let (ns, base) = action.rsplit_once('/').unwrap_or(("", action));
        let name = Name::new(if ns.is_empty() { "/" } else { ns }, base)
            .map_err(|e| ActionError::Create { name: action.into(), message: e.to_string() })?;
        let qos = ActionClientQosPolicies {
            goal_service: service_qos(),
            result_service: service_qos(),
            cancel_service: service_qos(),
            feedback_subscription: feedback_qos(),
            status_subscription: status_qos(),
        };
        let client = node
            .create_action_client(ServiceMapping::Enhanced, &name, &action_type(), qos)
            .map_err(|e| ActionError::Create { name: action.into(), message: format!("{e:?}") })?;
        Ok(CaseActionClient { client, name: action.into() })
    }

    /// Runs `goal` on the worker: sends it, passes feedback to `on_feedback`, returns the
    /// result. Stops early when `lost` resolves (the worker stopped answering) or when a
    /// timeout passes; after a timeout it cancels the goal, in case the worker is only slow.
    pub async fn run(
        &self,
        goal: ProcessCaseGoal,
        timeouts: CaseTimeouts,
        mut on_feedback: impl FnMut(ProcessCaseFeedback),
        lost: impl std::future::Future<Output = ()>,
    ) -> Result<ProcessCaseResult, ActionError> {
        let case = goal.case_id.clone();
        let sent = tokio::time::timeout(timeouts.goal, self.client.async_send_goal(goal));
        let (goal_id, response) = match sent.await {
            Err(_) => {
                return Err(ActionError::GoalTimeout {
                    name: self.name.clone(),
                    case,
                    timeout_s: timeouts.goal.as_secs_f64(),
                })
            }
            Ok(Err(e)) => return Err(ActionError::Transport { name: self.name.clone(), message: format!("{e:?}") }),
            Ok(Ok(r)) => r,
        };
        if !response.accepted {
            return Err(ActionError::Rejected { name: self.name.clone(), case });
        }
        let feedback = async {
            let mut stream = std::pin::pin!(self.client.feedback_stream(goal_id));
            while let Some(item) = stream.next().await {
                if let Ok(f) = item {
                    on_feedback(f);
                }
            }
            std::future::pending::<std::convert::Infallible>().await
        };
        // One request only: the server answers the first request it sees for a goal, and a
        // repeated request's answer would go to a request this client no longer waits for.
        let result = tokio::time::timeout(timeouts.result, self.client.async_request_result(goal_id));
        let outcome = tokio::select! {
            r = result => r,
            never = feedback => match never {},
            // No cancel here (unlike a timeout): a worker given up on is unreachable, and the
            // cancel, kept by DDS, reached it once its link came back (link-cut fault test). A
            // cancel frees the worker's ingest but not its nodes, which went on computing the
            // case, so the coordinator sent it again and the case ran twice at once. Uncancelled,
            // the worker lists the case as busy; the coordinator waits for it and, resuming,
            // takes its result from the out dir.
            _ = lost => return Err(ActionError::Lost { name: self.name.clone(), case }),
        };
        match outcome {
            Err(_) => {
                self.cancel(goal_id).await;
                Err(ActionError::ResultTimeout {
                    name: self.name.clone(),
                    case,
                    timeout_s: timeouts.result.as_secs_f64(),
                })
            }
            Ok(Err(e)) => Err(ActionError::Transport { name: self.name.clone(), message: format!("{e:?}") }),
            Ok(Ok((GoalStatusEnum::Succeeded, result))) => Ok(result),
            Ok(Ok((status, _))) => {
                Err(ActionError::Ended { name: self.name.clone(), case, status: format!("{status:?}") })
            }
        }
    }

    async fn cancel(&self, goal_id: GoalId) {
        let now = ros2_client::builtin_interfaces::Time::ZERO;
        let _ = tokio::time::timeout(Duration::from_secs(2), self.client.async_cancel_goal(goal_id, now)).await;
    }
}
