//! A position DMP as the `hsr_handover_msgs/msg/HandoverPlan` that carries it from the
//! policy to the executor: every hyper-parameter travels with the weights, so the
//! executor rebuilds exactly the DMP the weights were learned for.

use hsr_handover_msgs::{
    geometry_msgs::{Point, Quaternion},
    hsr_handover_msgs::{HandoverPlan, ReceiverContext},
    std_msgs::Header,
};
use nalgebra::{DMatrix, Vector3};

use super::{DmpError, DmpParams, PositionDmp};

/// Why a plan message does not describe a DMP this suite can run.
#[derive(Debug, thiserror::Error)]
pub enum PlanMessageError {
    #[error("num_dims is {0}, the executor runs 3-D position DMPs")]
    Dimensions(u32),
    #[error("{0}")]
    Invalid(String),
    #[error(transparent)]
    Dmp(#[from] DmpError),
}

fn point(v: &Vector3<f64>) -> Point {
    Point {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn vector(p: &Point) -> Vector3<f64> {
    Vector3::new(p.x, p.y, p.z)
}

impl PositionDmp {
    /// The plan message for this DMP, made for `context`, stamped and framed by `header`.
    pub fn to_plan_msg(&self, context: ReceiverContext, header: Header) -> HandoverPlan {
        let params = self.params();
        HandoverPlan {
            header,
            context,
            start: point(&self.start()),
            goal: point(&self.goal()),
            goal_orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            },
            tau: self.tau(),
            num_dims: 3,
            num_basis: params.num_basis as u32,
            weights: self.weights_flat(),
            alpha_z: params.alpha_z,
            beta_z: params.beta_z,
            alpha_x: params.alpha_x,
            basis_overlap: params.overlap,
            alpha_g: params.alpha_g.unwrap_or(0.0),
            task_id: String::new(),
            // the policy's part (its version, omega and the draw) is the policy's to fill
            policy_version: String::new(),
            omega_labels: Vec::new(),
            omega: Vec::new(),
            exploration: Vec::new(),
        }
    }

    /// The DMP a plan message describes, validated (dimensions, array sizes, finiteness,
    /// tau, hyper-parameters): input from the network never builds an invalid DMP.
    pub fn from_plan_msg(plan: &HandoverPlan) -> Result<PositionDmp, PlanMessageError> {
        if plan.num_dims != 3 {
            return Err(PlanMessageError::Dimensions(plan.num_dims));
        }
        plan.validate().map_err(PlanMessageError::Invalid)?;
        let n = plan.num_basis as usize;
        let alpha_g = (plan.alpha_g > 0.0).then_some(plan.alpha_g);
        let params = DmpParams {
            num_basis: n,
            alpha_x: plan.alpha_x,
            alpha_z: plan.alpha_z,
            beta_z: plan.beta_z,
            overlap: plan.basis_overlap,
            alpha_g,
            ..DmpParams::default()
        };
        let w = DMatrix::from_row_slice(3, n, &plan.weights);
        Ok(PositionDmp::new(
            params,
            plan.tau,
            vector(&plan.start),
            vector(&plan.goal),
            w,
        )?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dmp_survives_the_message_and_bad_messages_are_refused() {
        let d = PositionDmp::new(
            DmpParams {
                num_basis: 4,
                ..Default::default()
            },
            2.0,
            Vector3::new(0.1, 0.2, 0.3),
            Vector3::new(0.5, 0.0, 0.9),
            DMatrix::from_fn(3, 4, |i, j| (i * 4 + j) as f64 * 0.01),
        )
        .unwrap();
        let msg = d.to_plan_msg(ReceiverContext::default(), Header::default());
        assert_eq!(PositionDmp::from_plan_msg(&msg).unwrap(), d);
        let mut bad = msg.clone();
        bad.num_dims = 6;
        assert!(matches!(
            PositionDmp::from_plan_msg(&bad),
            Err(PlanMessageError::Dimensions(6))
        ));
        let mut bad = msg.clone();
        bad.weights.pop();
        assert!(PositionDmp::from_plan_msg(&bad)
            .unwrap_err()
            .to_string()
            .contains("weights"));
        let mut bad = msg;
        bad.alpha_z = -1.0;
        assert!(PositionDmp::from_plan_msg(&bad).is_err());
    }
}
