//! Relevance determination ([Paper] Sec. III-A.2): each output's GP keeps the inputs whose
//! normalised sensitivity weight reaches `relevance_threshold` (the strongest is always kept).
//!
//! The measure, [`sensitivity_weights`] (**a deviation from [Paper]**, which judges by
//! `lambda_j`), and the paper's [`lambda_weights`] for comparison live in
//! [`crate::gp::relevance`] (they depend on a GP alone; the fit's polish start uses them too) and
//! are re-exported here.

pub use crate::gp::relevance::{lambda_weights, sensitivity_weights};
