//! # sensorimotor
//!
//! A reproduction, in MuJoCo simulation, of the self-learning sensorimotor framework of
//! Ghadirzadeh, Bütepage, Kragic and Björkman, "Self-learning and adaptation in a sensorimotor
//! framework" ([Paper]), turned into a benchmark harness.
//!
//! Data flows one way: MJCF model → [`mujoco`] (FFI + safe wrapper) → [`env`] (the simulated arm:
//! controlled joints, control period, counterbalance, payload, babbling) → [`model`] (one
//! [`gp`] per output, relevance determination, Algorithm 2) → [`control`] (action selection,
//! Eqs. 6–8) and [`plan`] (RRT*) → back to [`env`]; [`agent`] closes the loop (Algorithm 1).
//! [`studies`] run the paper's experiments on the loop; [`experiment`] is the harness that runs
//! any [`experiment::study::Study`] (specs, seeds, claims, sweeps, checks, plots) without naming
//! one: the binary registers the studies with it.
//!
//! | paper | item |
//! |---|---|
//! | Eq. (1) forward model `dS = F(S, A)` | [`dynamics::Dynamics`], [`model`] |
//! | Eqs. (2)–(5) GP mean, variance, kernel, mean gradient | [`gp`] |
//! | Rprop | [`optim`] |
//! | Sec. III-A.2 relevance determination, Algorithm 2 | [`model`] |
//! | Eqs. (6)–(8) action selection (SteerToState) | [`control`] |
//! | Sec. III-C RRT* (PlanPathToGoal) | [`plan`] |
//! | Algorithm 1 (the loop) | [`agent`] |
//! | Sec. IV, the experiments | [`studies`] |
//!
//! # References
//! - **[Paper]** A. Ghadirzadeh, J. Bütepage, D. Kragic, M. Björkman. Self-learning and adaptation
//!   in a sensorimotor framework. ICRA 2016.
//! - **[RW2006]** C. E. Rasmussen, C. K. I. Williams. Gaussian Processes for Machine Learning. MIT
//!   Press, 2006.
//! - **[RB1993]** M. Riedmiller, H. Braun. A direct adaptive method for faster backpropagation
//!   learning: the RPROP algorithm. ICNN 1993.
//! - **[IH2000]** C. Igel, M. Hüsken. Improving the Rprop learning algorithm. NC 2000.
//! - **[KF2011]** S. Karaman, E. Frazzoli. Sampling-based algorithms for optimal motion planning.
//!   IJRR 30(7), 2011.

pub mod agent;
pub mod control;
pub mod data;
pub mod dynamics;
pub mod env;
pub mod error;
pub mod experiment;
pub mod gp;
pub mod model;
pub mod mujoco;
pub mod optim;
pub mod plan;
pub mod studies;
pub mod util;

pub use error::{Error, Result};
