//! A client of the `ExecuteHandover` action (the `handover execute` command, the demo, the
//! tests): sends a goal, follows its feedback, returns its result.

use std::time::Duration;

use futures::StreamExt;
use hsr_handover_msgs::hsr_handover_msgs::{
    ExecuteHandover, ExecuteHandoverFeedback, ExecuteHandoverGoal, ExecuteHandoverResult,
};
use ros2_client::{
    action::{ActionClient, GoalId, GoalStatusEnum, SendGoalRequest},
    action_msgs::GoalStatus,
    ReadResult, ServiceMapping,
};

use crate::ros::{RosNode, SessionError};

/// Why a goal did not give a result.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error("no action server answered the goal within {0:?} (is dmp_executor running on this ROS_DOMAIN_ID?)")]
    NoServer(Duration),
    #[error("the goal was rejected: a hand-over is already running")]
    Rejected,
    #[error("{0}")]
    Call(String),
    #[error("no result within {0:?}")]
    Timeout(Duration),
}

type Client = ActionClient<ExecuteHandoverGoal, ExecuteHandoverResult, ExecuteHandoverFeedback>;

/// The action client.
pub struct HandoverClient {
    client: Client,
}

impl HandoverClient {
    pub fn new(
        node: &mut RosNode,
        action: &str,
        mapping: ServiceMapping,
    ) -> Result<HandoverClient, SessionError> {
        Ok(HandoverClient {
            client: node.action_client::<ExecuteHandover>(action, mapping)?,
        })
    }

    /// Asks the server to cancel every goal (what `ros2 action` does on Ctrl-C).
    pub fn cancel_all(&self) -> Result<(), ClientError> {
        self.client
            .cancel_all_goals()
            .map(|_| ())
            .map_err(|e| ClientError::Call(format!("cancel: {e:?}")))
    }

    /// Sends `goal`, calls `feedback` for each feedback message and returns the result.
    ///
    /// A request written before DDS has matched the server's reader is lost (the services
    /// are volatile), and a server that was just restarted is matched later than the dead
    /// one's reader lingers (its lease). So the goal is sent again, with the same goal id,
    /// every [`RESEND`] until the server answers or lists the goal in its status (an
    /// accepted goal's id is never run twice: the server drops repeats), for at most
    /// `accept_timeout`; the result request likewise once the status says the goal ended.
    pub async fn execute(
        &self,
        goal: ExecuteHandoverGoal,
        mut feedback: impl FnMut(&ExecuteHandoverFeedback),
        accept_timeout: Duration,
        result_timeout: Duration,
    ) -> Result<ExecuteHandoverResult, ClientError> {
        let id = GoalId::new_random();
        let mut statuses = std::pin::pin!(self.client.status_stream(id));
        self.send_goal(id, goal, accept_timeout, &mut statuses)
            .await?;
        let deadline = tokio::time::Instant::now() + result_timeout;
        let mut fb = std::pin::pin!(self.client.feedback_stream(id));
        let mut result = Box::pin(self.client.async_request_result(id));
        let mut ended: Option<tokio::time::Instant> = None;
        loop {
            let resend = ended.map_or(deadline, |t| (t + RESEND).min(deadline));
            tokio::select! {
                r = &mut result => {
                    return match r {
                        Err(e) => Err(ClientError::Call(format!("the result: {e:?}"))),
                        Ok((_status, r)) => Ok(r),
                    };
                }
                Some(f) = fb.next() => {
                    if let Ok(f) = f {
                        feedback(&f);
                    }
                }
                Some(Ok(s)) = statuses.next() => {
                    let done = matches!(
                        s.status,
                        GoalStatusEnum::Succeeded | GoalStatusEnum::Canceled | GoalStatusEnum::Aborted
                    );
                    if done && ended.is_none() {
                        ended = Some(tokio::time::Instant::now());
                    }
                }
                _ = tokio::time::sleep_until(resend) => {
                    if tokio::time::Instant::now() >= deadline {
                        return Err(ClientError::Timeout(result_timeout));
                    }
                    // the goal ended and its result did not come: ask again
                    result = Box::pin(self.client.async_request_result(id));
                    ended = Some(tokio::time::Instant::now());
                }
            }
        }
    }

    async fn send_goal(
        &self,
        id: GoalId,
        goal: ExecuteHandoverGoal,
        timeout: Duration,
        statuses: &mut (impl futures::Stream<Item = ReadResult<GoalStatus>> + Unpin),
    ) -> Result<(), ClientError> {
        let deadline = tokio::time::Instant::now() + timeout;
        let goals = self.client.goal_client();
        loop {
            let req = goals
                .async_send_request(SendGoalRequest {
                    goal_id: id,
                    goal: goal.clone(),
                })
                .await
                .map_err(|e| ClientError::Call(format!("sending the goal: {e:?}")))?;
            let next = (tokio::time::Instant::now() + RESEND).min(deadline);
            tokio::select! {
                r = goals.async_receive_response(req) => {
                    let r = r.map_err(|e| ClientError::Call(format!("the goal's answer: {e:?}")))?;
                    return if r.accepted { Ok(()) } else { Err(ClientError::Rejected) };
                }
                // listed by the server: accepted (a rejected goal is never listed)
                Some(Ok(_)) = statuses.next() => return Ok(()),
                _ = tokio::time::sleep_until(next) => {
                    if next >= deadline {
                        return Err(ClientError::NoServer(timeout));
                    }
                }
            }
        }
    }
}

/// How long a goal or result request waits for its answer before it is sent again.
pub const RESEND: Duration = Duration::from_secs(1);

/// One line for a feedback message.
pub fn feedback_line(f: &ExecuteHandoverFeedback) -> String {
    format!(
        "{:<22} {:<8} hand {} from the hand-over point, force change {:4.1} N, detector {:4.2}",
        ExecuteHandoverFeedback::phase_name(f.phase),
        hsr_handover_msgs::hsr_handover_msgs::ReceiverContext::posture_name(f.posture),
        if f.distance_to_handover_point.is_finite() {
            format!("{:5.3} m", f.distance_to_handover_point)
        } else {
            "  -    ".to_string()
        },
        f.force_change,
        f.detector_statistic
    )
}
