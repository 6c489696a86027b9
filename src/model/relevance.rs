//! Relevance determination ([Paper] Sec. III-A.2): each output's GP keeps the inputs whose
//! normalised sensitivity weight reaches `relevance_threshold` (the strongest is always kept).
//!
//! The measure, [`sensitivity_weights`] (**a deviation from [Paper]**, which judges by
//! `lambda_j`), and the paper's [`lambda_weights`] for comparison live in
//! [`crate::gp::relevance`] (they depend on a GP alone; the fit's polish start uses them too) and
//! are re-exported here.
//!
//! [`own_joint_dominates`] reads the weights the way [Paper] Sec. IV-D states its result ("in
//! most cases, `dq^i` and `dqdot^i` are governed by `qdot^i` and `tau^i`"): an output is governed
//! by its own joint when that joint's velocity and torque each weigh more than every input of
//! another joint. The `relevance` study's claim C5a and the `plot` command's Fig. 5 both apply it
//! to [`crate::model::ForwardModel::relevance_weights`].

pub use crate::gp::relevance::{lambda_weights, sensitivity_weights};

/// The joint an input or output name refers to, and its kind: `q.<joint>`, `qd.<joint>`,
/// `tau.<joint>` (inputs), `dq.<joint>`, `dqd.<joint>` (outputs). `None` for another name.
pub fn split_name(name: &str) -> Option<(&str, &str)> {
    let (kind, joint) = name.split_once('.')?;
    matches!(kind, "q" | "qd" | "tau" | "dq" | "dqd").then_some((kind, joint))
}

/// Whether output `output`'s own joint velocity `qd.<j>` and own torque `tau.<j>` each have a
/// larger weight than every input of another joint (own position `q.<j>` may rank anywhere).
/// `weights[k]` belongs to `inputs[k]` (a dropped input weighs 0, so a dropped own velocity or
/// torque never dominates). `None` when the names do not follow the model's layout (an output
/// without its joint's velocity and torque among the inputs, or an unrecognised name).
pub fn own_joint_dominates(weights: &[f64], inputs: &[String], output: &str) -> Option<bool> {
    let (_, joint) = split_name(output).filter(|(k, _)| matches!(*k, "dq" | "dqd"))?;
    if weights.len() != inputs.len() {
        return None;
    }
    let mut own = [None, None];
    let mut cross = f64::NEG_INFINITY;
    for (w, name) in weights.iter().zip(inputs) {
        let (kind, j) = split_name(name)?;
        match (kind, j == joint) {
            ("qd", true) => own[0] = Some(*w),
            ("tau", true) => own[1] = Some(*w),
            (_, true) => {}
            (_, false) => cross = cross.max(*w),
        }
    }
    let [Some(v), Some(t)] = own else {
        return None;
    };
    Some(v > cross && t > cross)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        ["q.a", "q.b", "qd.a", "qd.b", "tau.a", "tau.b"]
            .map(String::from)
            .to_vec()
    }

    #[test]
    fn own_velocity_and_torque_must_each_outweigh_every_cross_input() {
        let n = names();
        // own position strongest, a weak cross torque kept: governed by its own joint
        let w = [1.0, 0.0, 0.5, 0.0, 0.3, 0.05];
        assert_eq!(own_joint_dominates(&w, &n, "dq.a"), Some(true));
        // a cross position above the own torque: not governed
        let w = [0.0, 0.4, 1.0, 0.0, 0.3, 0.0];
        assert_eq!(own_joint_dominates(&w, &n, "dqd.a"), Some(false));
        // a tie with a cross input is not dominance
        let w = [0.0, 0.0, 1.0, 0.3, 0.3, 0.0];
        assert_eq!(own_joint_dominates(&w, &n, "dq.a"), Some(false));
        // own torque dropped (0) while nothing else of the other joint is kept: still not
        let w = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        assert_eq!(own_joint_dominates(&w, &n, "dq.a"), Some(false));
        // output of the other joint
        let w = [0.0, 0.0, 0.2, 1.0, 0.01, 0.5];
        assert_eq!(own_joint_dominates(&w, &n, "dqd.b"), Some(true));
    }

    #[test]
    fn names_outside_the_layout_are_not_judged() {
        let n = names();
        let w = [0.0; 6];
        assert_eq!(own_joint_dominates(&w, &n, "x0"), None);
        assert_eq!(own_joint_dominates(&w, &n, "dq.c"), None);
        assert_eq!(own_joint_dominates(&w[..5], &n, "dq.a"), None);
        let odd: Vec<String> = ["x0", "qd.a", "tau.a"].map(String::from).to_vec();
        assert_eq!(own_joint_dominates(&w[..3], &odd, "dq.a"), None);
        // joint names may hold dots
        let dotted: Vec<String> = ["qd.arm.a", "tau.arm.a", "qd.b"].map(String::from).to_vec();
        assert_eq!(
            own_joint_dominates(&[1.0, 0.5, 0.4], &dotted, "dq.arm.a"),
            Some(true)
        );
    }
}
