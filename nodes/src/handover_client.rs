//! A client of the `ExecuteHandover` action (the `handover execute` command, the demo, the
//! tests): sends a goal, follows its feedback, returns its result.

use std::time::Duration;

use futures::StreamExt;
use hsr_handover_msgs::hsr_handover_msgs::{
    ExecuteHandover, ExecuteHandoverFeedback, ExecuteHandoverGoal, ExecuteHandoverResult,
};
use ros2_client::{action::ActionClient, ServiceMapping};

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
    pub async fn execute(
        &self,
        goal: ExecuteHandoverGoal,
        mut feedback: impl FnMut(&ExecuteHandoverFeedback),
        accept_timeout: Duration,
        result_timeout: Duration,
    ) -> Result<ExecuteHandoverResult, ClientError> {
        let (id, response) =
            tokio::time::timeout(accept_timeout, self.client.async_send_goal(goal))
                .await
                .map_err(|_| ClientError::NoServer(accept_timeout))?
                .map_err(|e| ClientError::Call(format!("sending the goal: {e:?}")))?;
        if !response.accepted {
            return Err(ClientError::Rejected);
        }
        let result = self.client.async_request_result(id);
        let mut fb = std::pin::pin!(self.client.feedback_stream(id));
        let mut result = std::pin::pin!(tokio::time::timeout(result_timeout, result));
        loop {
            tokio::select! {
                r = &mut result => {
                    return match r {
                        Err(_) => Err(ClientError::Timeout(result_timeout)),
                        Ok(Err(e)) => Err(ClientError::Call(format!("the result: {e:?}"))),
                        Ok(Ok((_status, r))) => Ok(r),
                    };
                }
                Some(f) = fb.next() => {
                    if let Ok(f) = f {
                        feedback(&f);
                    }
                }
            }
        }
    }
}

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
