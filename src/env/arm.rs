//! [`Arm`]: the simulated arm environment over any MJCF model with motor actuators.

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::safety::{clamp_effort, resolve_safety, stable_default_gain};
use super::{ArmConfig, EnvError, JointSafety};
use crate::mujoco::{Data, DataState, JointType, Model, ObjType};
use crate::util::work::{Work, WorkReporter};

/// Largest payload [`Arm::set_payload`] accepts (kg). The PR2's gripper grasps up to 1.7 kg
/// (Servo Magazine, Sept. 2010); 2 kg leaves headroom for stress tests.
pub const PAYLOAD_MAX_KG: f64 = 2.0;

/// Radius (m) of the solid sphere whose inertia the payload is given: `I = 2/5 m r^2`.
const PAYLOAD_RADIUS_M: f64 = 0.03;

/// Kind of a controlled joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointKind {
    /// Revolute (rad, rad/s, N·m).
    Hinge,
    /// Prismatic (m, m/s, N).
    Slide,
}

/// How close a joint must come to its target to have reached it, by joint kind: a hinge in
/// radians, a slide in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Hinge joints (rad).
    pub rad: f64,
    /// Slide joints (m).
    pub m: f64,
}

impl Tolerance {
    /// The tolerance of a joint of this kind.
    pub fn of(&self, kind: JointKind) -> f64 {
        match kind {
            JointKind::Hinge => self.rad,
            JointKind::Slide => self.m,
        }
    }

    /// One tolerance per joint.
    pub fn per_joint(&self, joints: &[JointInfo]) -> Vec<f64> {
        joints.iter().map(|j| self.of(j.kind)).collect()
    }
}

/// The same number for either kind (an arm of one kind of joint).
impl From<f64> for Tolerance {
    fn from(v: f64) -> Self {
        Tolerance { rad: v, m: v }
    }
}

/// One controlled joint: a hinge or slide joint driven by a motor actuator.
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// Joint name (`joint#<id>` if unnamed).
    pub name: String,
    /// Joint range if limited (rad or m); `None` for a continuous joint.
    pub range: Option<(f64, f64)>,
    /// The actuator's control range: the bounds of this joint's action.
    pub action_bounds: (f64, f64),
    /// Hinge or slide.
    pub kind: JointKind,
    /// MuJoCo joint id.
    pub joint_id: usize,
    /// MuJoCo id of the motor actuator driving it.
    pub actuator_id: usize,
    /// Actuator name (`actuator#<id>` if unnamed).
    pub actuator_name: String,
    /// Address in `qpos`.
    pub qpos_adr: usize,
    /// Address in `qvel` (dof).
    pub dof_adr: usize,
    /// Joint effort per unit of control (`gainprm[0] * gear[0]`; 1 for a plain `<motor>`).
    pub effort_per_ctrl: f64,
    /// The joint's safety controller (from the config, the model's `safety:<joint>` numeric, or
    /// `velocity_gain`).
    pub safety: JointSafety,
    /// The range the joint can be driven in: its safety controller's soft limits where it has them
    /// (and a velocity limit switches the controller on), inside `range`; else `range`. Babbling,
    /// targets and the planner's range constraint use it: the controller pushes the joint back
    /// from beyond a soft limit, so that part of the range is not the task's.
    pub usable_range: Option<(f64, f64)>,
}

/// The simulated arm. `Send`: move it to a worker thread; each arm owns its model copy and data.
pub struct Arm {
    cfg: ArmConfig,
    /// The model as loaded (payload mass as in the file).
    base_model: Arc<Model>,
    data: Data<Arc<Model>>,
    joints: Vec<JointInfo>,
    /// Full qpos of the home pose (held pose of uncontrolled joints).
    home_qpos: Vec<f64>,
    /// Bodies whose weight the counterbalance cancels (mass > 0, moved by some dof, not payload).
    comp_bodies: Vec<usize>,
    payload_body: Option<usize>,
    payload_kg: f64,
    substeps: usize,
    last_torque: Vec<f64>,
    /// Per joint: the safety controller cut the effort at some substep of the last period.
    last_limited: Vec<bool>,
    jac: Vec<f64>,
    qfrc: Vec<f64>,
    /// Where babbling and the agent on this arm report their progress (none: not reported).
    work: Option<WorkReporter>,
}

impl std::fmt::Debug for Arm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Arm")
            .field(
                "joints",
                &self.joints.iter().map(|j| &j.name).collect::<Vec<_>>(),
            )
            .field("time", &self.time())
            .field("payload_kg", &self.payload_kg)
            .finish()
    }
}

/// A saved state of an [`Arm`]: the simulation and what the last period reported.
#[derive(Debug, Clone)]
pub(crate) struct Snapshot {
    data: DataState,
    torque: Vec<f64>,
    limited: Vec<bool>,
}

/// What happened during one control period.
pub(crate) enum PeriodOutcome {
    /// The period ran to its end.
    Done,
    /// Watched joints left their allowed intervals (the state is mid-period): their indices, at
    /// the first substep where any did.
    LeftRange(Vec<usize>),
}

impl Arm {
    /// Loads an MJCF file and builds the environment.
    pub fn from_file(path: impl AsRef<Path>, cfg: ArmConfig) -> Result<Arm, EnvError> {
        let path = path.as_ref();
        let model = Model::from_file(path)?;
        match Arm::lock_text(&model, &cfg, || std::fs::read_to_string(path).ok())? {
            Some(xml) => Arm::from_model(super::lock::load_beside(path, &xml)?, cfg),
            None => Arm::from_model(model, cfg),
        }
    }

    /// As [`Arm::from_file`] on `xml`, the text of the file at `path` read earlier: MuJoCo
    /// compiles that text, not the file as it is now ([`Model::from_xml_at`]: includes and
    /// assets still resolve beside `path`). A run builds every seed's arm from the bytes it read
    /// once.
    pub fn from_text_at(path: &Path, xml: &str, cfg: ArmConfig) -> Result<Arm, EnvError> {
        let model = Model::from_xml_at(xml, path)?;
        match Arm::lock_text(&model, &cfg, || Some(xml.to_string()))? {
            Some(locked) => Arm::from_model(Model::from_xml_at(&locked, path)?, cfg),
            None => Arm::from_model(model, cfg),
        }
    }

    /// [`Arm::motor_joints_of`] on `xml`, the text of the file at `path` read earlier.
    pub fn motor_joints_of_text(path: &Path, xml: &str) -> Result<Vec<String>, EnvError> {
        Ok(super::lock::motor_joint_names(&Model::from_xml_at(
            xml, path,
        )?))
    }

    /// The motor-driven joints of an MJCF file, in actuator order: the names a joint subset
    /// (`ArmConfig::joints`) may use. Loads the model only (no environment checks).
    pub fn motor_joints_of(path: impl AsRef<Path>) -> Result<Vec<String>, EnvError> {
        Ok(super::lock::motor_joint_names(&Model::from_file(
            path.as_ref(),
        )?))
    }

    /// The MJCF text with the left-out motor-driven joints locked, or `None` when every
    /// motor-driven joint is controlled.
    fn lock_text(
        model: &Model,
        cfg: &ArmConfig,
        text: impl FnOnce() -> Option<String>,
    ) -> Result<Option<String>, EnvError> {
        if cfg.joints.is_empty() {
            return Ok(None);
        }
        let motor = super::lock::motor_joint_names(model);
        let lock = super::lock::joints_to_lock(model, &cfg.joints, &motor)?;
        if lock.is_empty() {
            return Ok(None);
        }
        let home = match model.id(ObjType::Key, &cfg.home_keyframe) {
            Some(k) => model
                .key_qpos(k)
                .map(<[f64]>::to_vec)
                .unwrap_or_else(|| model.qpos0().to_vec()),
            None => model.qpos0().to_vec(),
        };
        let values: Vec<f64> = lock
            .iter()
            .map(|j| {
                let id = model
                    .id(ObjType::Joint, j)
                    .expect("motor joint names come from the model");
                home[model.jnt_qposadr(id)]
            })
            .collect();
        let Some(xml) = text() else {
            return Err(EnvError::Config {
                key: "joints",
                reason: "cannot read the MJCF text to lock the joints left out".into(),
            });
        };
        Ok(Some(super::lock::inject_locks(&xml, &lock, &values)?))
    }

    /// Builds the environment from an MJCF document in a string.
    pub fn from_xml(xml: &str, cfg: ArmConfig) -> Result<Arm, EnvError> {
        let model = Model::from_xml_str(xml)?;
        match Arm::lock_text(&model, &cfg, || Some(xml.to_string()))? {
            Some(locked) => Arm::from_model(Model::from_xml_str(&locked)?, cfg),
            None => Arm::from_model(model, cfg),
        }
    }

    /// Builds the environment from a loaded model.
    pub fn from_model(mut model: Model, cfg: ArmConfig) -> Result<Arm, EnvError> {
        cfg.validate()?;
        for (name, &a) in &cfg.armature {
            let dof = model.jnt_dofadr(hinge_or_slide(&model, "armature", name)?);
            model.set_dof_armature(dof, a)?;
        }
        for (name, &f) in &cfg.frictionloss {
            let dof = model.jnt_dofadr(hinge_or_slide(&model, "frictionloss", name)?);
            model.set_dof_frictionloss(dof, f)?;
        }
        let mut joints = controlled_joints(&model)?;
        if !cfg.joints.is_empty() {
            let motor: Vec<String> = joints.iter().map(|j| j.name.clone()).collect();
            super::lock::joints_to_lock(&model, &cfg.joints, &motor)?;
            joints.retain(|j| cfg.joints.contains(&j.name));
        }
        let default_safety = resolve_safety(&model, &cfg, &mut joints)?;
        let dt = model.timestep();
        let ratio = cfg.control_period_s / dt;
        let max_steps = crate::util::limits::MAX_STEPS_PER_PERIOD;
        if ratio > max_steps as f64 {
            return Err(EnvError::Config {
                key: "control_period_s",
                reason: format!(
                    "{} s is {ratio:.0} steps of the model's timestep {dt} s, above MAX_STEPS_PER_PERIOD = {max_steps}: every babbling sample and control iteration simulates a period; raise the MJCF's <option timestep> or shorten the period",
                    cfg.control_period_s
                ),
            });
        }
        let max_joints = crate::util::limits::MAX_JOINTS;
        if joints.len() > max_joints {
            return Err(EnvError::Config {
                key: "joints",
                reason: format!(
                    "the model has {} controlled joints, above MAX_JOINTS = {max_joints}: the forward model is one GP per state component; choose a subset with `joints` (a spec's `arm.env.joints`)",
                    joints.len()
                ),
            });
        }
        let substeps = ratio.round();
        if substeps < 1.0 || (substeps - ratio).abs() > 1e-6 * ratio.max(1.0) {
            return Err(EnvError::Config {
                key: "control_period_s",
                reason: format!(
                    "{} s is not a whole number (>= 1) of the model's timestep {dt} s",
                    cfg.control_period_s
                ),
            });
        }
        let home_qpos = match model.id(ObjType::Key, &cfg.home_keyframe) {
            Some(k) => model
                .key_qpos(k)
                .map(<[f64]>::to_vec)
                .unwrap_or_else(|| model.qpos0().to_vec()),
            None => model.qpos0().to_vec(),
        };
        let payload_body = model
            .id(ObjType::Body, &cfg.payload_body)
            .filter(|&b| b > 0);
        // The arm's own bodies: everything moved by a controlled joint (the subtrees of the
        // controlled joints' bodies), with mass, minus the payload's subtree. Other free bodies
        // of the scene (objects, a second robot) are not counterbalanced.
        let driven: Vec<usize> = joints
            .iter()
            .map(|j| model.jnt_bodyid(j.joint_id))
            .collect();
        let comp_bodies = (1..model.nbody())
            .filter(|&b| model.body_mass(b) > 0.0 && model.body_weldid(b) != 0)
            .filter(|&b| driven.iter().any(|&a| model.body_in_subtree(b, a)))
            .filter(|&b| payload_body.is_none_or(|p| !model.body_in_subtree(b, p)))
            .collect();
        let payload_kg = payload_body.map_or(0.0, |b| model.body_mass(b));
        let nv = model.nv();
        let n = joints.len();
        let base_model = Arc::new(model);
        let data = Data::new(Arc::clone(&base_model))?;
        let mut arm = Arm {
            cfg,
            base_model,
            data,
            joints,
            home_qpos,
            comp_bodies,
            payload_body,
            payload_kg,
            substeps: substeps as usize,
            last_torque: vec![0.0; n],
            last_limited: vec![false; n],
            jac: vec![0.0; 3 * nv],
            qfrc: vec![0.0; nv],
            work: None,
        };
        arm.reset_home();
        arm.cap_default_gains(&default_safety)?;
        Ok(arm)
    }

    /// Caps the default velocity gain of joints `which` at the clamp's stable gain for their
    /// inertia at the home pose ([`stable_default_gain`]).
    fn cap_default_gains(&mut self, which: &[usize]) -> Result<(), EnvError> {
        if which.is_empty() {
            return Ok(());
        }
        self.data.forward()?;
        let dt = self.data.model().timestep();
        for &i in which {
            let dof = self.joints[i].dof_adr;
            let inertia = self.data.mass_diag(dof);
            let cap = stable_default_gain(inertia, self.data.model().dof_damping(dof), dt);
            let k = &mut self.joints[i].safety.k_velocity;
            *k = k.min(cap);
        }
        self.reset_home();
        Ok(())
    }

    /// Sets where babbling and the agent on this arm report their progress.
    pub fn set_work_reporter(&mut self, work: Option<WorkReporter>) {
        self.work = work;
    }

    /// Where the work on this arm is reported, if anywhere.
    pub fn work_reporter(&self) -> Option<&WorkReporter> {
        self.work.as_ref()
    }

    /// Reports a step of the work on this arm (nothing without a reporter).
    pub fn report_work(&self, w: Work) {
        if let Some(r) = &self.work {
            r.report(&w);
        }
    }

    /// The configuration.
    pub fn config(&self) -> &ArmConfig {
        &self.cfg
    }
    /// The current model (with the current payload mass).
    pub fn model(&self) -> &Model {
        self.data.model()
    }
    /// MuJoCo's warnings from loading the model.
    pub fn load_warnings(&self) -> &[String] {
        self.base_model.load_warnings()
    }
    /// The controlled joints, in state/action order.
    pub fn joints(&self) -> &[JointInfo] {
        &self.joints
    }
    /// Number of controlled joints.
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }
    /// Joints of the model that no motor actuator drives (not part of the state; they start and
    /// reset at their home pose and then move passively, or are constrained by the model).
    pub fn uncontrolled_joints(&self) -> Vec<String> {
        let m = self.data.model();
        (0..m.njnt())
            .filter(|j| self.joints.iter().all(|c| c.joint_id != *j))
            .map(|j| m.name_or_id(ObjType::Joint, j))
            .collect()
    }
    /// Names of the controlled joints.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }
    /// Action bounds per joint (the actuators' control ranges).
    pub fn action_bounds(&self) -> Vec<(f64, f64)> {
        self.joints.iter().map(|j| j.action_bounds).collect()
    }
    /// `[q_1..q_n, qd_1..qd_n]` of the controlled joints.
    pub fn state(&self) -> Vec<f64> {
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        let mut s = Vec::with_capacity(2 * self.joints.len());
        s.extend(self.joints.iter().map(|j| qpos[j.qpos_adr]));
        s.extend(self.joints.iter().map(|j| qvel[j.dof_adr]));
        s
    }
    /// Simulated seconds since the last reset.
    pub fn time(&self) -> f64 {
        self.data.time()
    }
    /// Physics timestep (s).
    pub fn timestep(&self) -> f64 {
        self.data.model().timestep()
    }
    /// The control period actually used: a whole number of timesteps (s).
    pub fn control_period(&self) -> f64 {
        self.substeps as f64 * self.timestep()
    }
    /// Physics steps per control period.
    pub fn substeps(&self) -> usize {
        self.substeps
    }
    /// Mean joint effort actually applied during the last [`Arm::step`], after the velocity-limit
    /// clamp (N·m or N; equals the action's units when `effort_per_ctrl` is 1, as in the PR2 model).
    pub fn last_applied_torque(&self) -> Vec<f64> {
        self.last_torque.clone()
    }
    /// Per joint: whether the safety controller (velocity limit, soft limits) cut the effort at
    /// some physics substep of the last [`Arm::step`].
    pub fn last_limited(&self) -> &[bool] {
        &self.last_limited
    }
    /// The current payload mass (kg).
    pub fn payload(&self) -> f64 {
        self.payload_kg
    }
    /// The bodies whose weight gravity compensation cancels (when it is on).
    pub(super) fn compensated_bodies(&self) -> &[usize] {
        &self.comp_bodies
    }
    /// The payload body's MuJoCo id, if the model has it.
    pub(super) fn payload_body_id(&self) -> Option<usize> {
        self.payload_body
    }
    /// The simulation data, read-only (for diagnostics: body positions, forces).
    pub fn data(&self) -> &Data<Arc<Model>> {
        &self.data
    }

    fn check_vec(&self, what: &'static str, v: &[f64]) -> Result<(), EnvError> {
        if v.len() != self.joints.len() {
            return Err(EnvError::Length {
                what,
                expected: self.joints.len(),
                got: v.len(),
                joints: self.joint_names().join(", "),
            });
        }
        if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(EnvError::NonFinite { what, index, value });
        }
        Ok(())
    }

    /// Clips an action to the bounds.
    pub fn clip_action(&self, action: &[f64]) -> Vec<f64> {
        action
            .iter()
            .zip(&self.joints)
            .map(|(a, j)| a.clamp(j.action_bounds.0, j.action_bounds.1))
            .collect()
    }

    /// Clips `action` to the action bounds, holds it for one control period and returns the new
    /// state. On an error (a MuJoCo error or a simulation fault) the arm is put back in its home
    /// pose at time 0 and the error returned; the process carries on.
    pub fn step(&mut self, action: &[f64]) -> Result<Vec<f64>, EnvError> {
        self.check_vec("action", action)?;
        let a = self.clip_action(action);
        self.run_period(&a, None)?;
        Ok(self.state())
    }

    /// Runs one control period with action `a` (already clipped). With `watch`, stops early and
    /// reports `LeftRange` as soon as joint `i` leaves `watch[i]` (a `None` entry is unwatched).
    pub(crate) fn run_period(
        &mut self,
        a: &[f64],
        watch: Option<&[Option<(f64, f64)>]>,
    ) -> Result<PeriodOutcome, EnvError> {
        let r = self.run_period_inner(a, watch);
        if r.is_err() {
            self.reset_home();
        }
        r
    }

    fn run_period_inner(
        &mut self,
        a: &[f64],
        watch: Option<&[Option<(f64, f64)>]>,
    ) -> Result<PeriodOutcome, EnvError> {
        self.run_substeps(self.substeps, watch, |i, _, _| a[i])
    }

    /// Runs `steps` physics substeps, the command of joint `i` (action units, before the bounds
    /// and the safety controller) being `command(i, q_i, qd_i)` at each substep: a constant action
    /// for [`Arm::step`], a feedback law for [`Arm::run_pid`]. Records the mean applied effort;
    /// with `watch`, stops as soon as a joint leaves its interval.
    pub(crate) fn run_substeps(
        &mut self,
        steps: usize,
        watch: Option<&[Option<(f64, f64)>]>,
        mut command: impl FnMut(usize, f64, f64) -> f64,
    ) -> Result<PeriodOutcome, EnvError> {
        let n = self.joints.len();
        let mut sum_tau = vec![0.0; n];
        let mut limited = vec![false; n];
        let rk4 = self.data.model().is_rk4();
        for _ in 0..steps {
            if rk4 {
                // mj_step1/mj_step2 do not support RK4: compute the positions ourselves, then a
                // full mj_step (which recomputes them).
                self.data.kinematics()?;
                self.data.com_pos()?;
            } else {
                // Positions, com_pos and velocities for this substep; actuation comes in step2.
                self.data.step1()?;
            }
            if self.cfg.gravity_compensation {
                self.compute_gravity_compensation()?;
            }
            for (i, j) in self.joints.iter().enumerate() {
                let (q, qd) = (self.data.qpos()[j.qpos_adr], self.data.qvel()[j.dof_adr]);
                let a = command(i, q, qd).clamp(j.action_bounds.0, j.action_bounds.1);
                let tau = clamp_effort(j, a, q, qd, self.cfg.velocity_limit_rad_s);
                limited[i] |= tau != clamp_effort(j, a, q, qd, None);
                sum_tau[i] += tau;
                self.data.ctrl_mut()[j.actuator_id] = tau / j.effort_per_ctrl;
            }
            if rk4 {
                self.data.step()?;
            } else {
                self.data.step2()?;
            }
            if let Some(w) = watch {
                let qpos = self.data.qpos();
                let out: Vec<usize> = self
                    .joints
                    .iter()
                    .zip(w)
                    .enumerate()
                    .filter(|(_, (j, r))| {
                        r.is_some_and(|(lo, hi)| {
                            let q = qpos[j.qpos_adr];
                            q < lo || q > hi
                        })
                    })
                    .map(|(i, _)| i)
                    .collect();
                if !out.is_empty() {
                    return Ok(PeriodOutcome::LeftRange(out));
                }
            }
        }
        let k = steps.max(1) as f64;
        self.last_torque = sum_tau.into_iter().map(|t| t / k).collect();
        self.last_limited = limited;
        Ok(PeriodOutcome::Done)
    }

    /// `qfrc_applied = -sum_b J_com(b)^T m_b g` over the arm's own bodies (payload excluded).
    /// Needs current kinematics and `subtree_com` (after `mj_step1` or kinematics + comPos).
    fn compute_gravity_compensation(&mut self) -> Result<(), EnvError> {
        let g = self.data.model().gravity();
        let nv = self.qfrc.len();
        self.qfrc.iter_mut().for_each(|x| *x = 0.0);
        for &b in &self.comp_bodies {
            let m = self.data.model().body_mass(b);
            self.data.jac_body_com(b, &mut self.jac, None)?;
            let (r0, rest) = self.jac.split_at(nv);
            let (r1, r2) = rest.split_at(nv);
            for k in 0..nv {
                self.qfrc[k] -= m * (r0[k] * g[0] + r1[k] * g[1] + r2[k] * g[2]);
            }
        }
        self.data.qfrc_applied_mut().copy_from_slice(&self.qfrc);
        Ok(())
    }

    /// After a MuJoCo error mid-period: the home pose at time 0 (as [`Arm::step`] does).
    pub(crate) fn reset_after_error(&mut self) {
        self.reset_home();
    }

    /// Puts the arm in its home pose (keyframe or qpos0), at rest, time 0.
    fn reset_home(&mut self) {
        self.data.reset();
        let home = self.home_qpos.clone();
        self.data.qpos_mut().copy_from_slice(&home);
        self.last_torque.iter_mut().for_each(|x| *x = 0.0);
    }

    /// Per controlled joint, the usable effort (joint units: N·m or N): the constant effort that
    /// takes the joint from rest to the velocity limit `v` within one control period `T`, for the
    /// joint alone as a first-order system `I qdd = tau - b qd` (`I` the joint-space inertia at the
    /// home pose, armature included; `b` its damping): `tau = b v / (1 - exp(-b T / I))`, or
    /// `I v / T` without damping; capped by the larger side of the joint's effort bounds. Without
    /// a velocity limit, the bound. The a-priori babbling draw
    /// [`super::BabbleDraw::UsableEffort`] draws within it.
    pub fn usable_effort(&self) -> Result<Vec<f64>, EnvError> {
        let mut home = self.fork()?;
        home.reset_home();
        home.data.forward()?;
        let period = self.control_period();
        let m = home.data.model();
        Ok(self
            .joints
            .iter()
            .map(|j| {
                let s = j.effort_per_ctrl.abs();
                let bound = s * j.action_bounds.0.abs().max(j.action_bounds.1.abs());
                let Some(v) = self.cfg.velocity_limit_rad_s else {
                    return bound;
                };
                let inertia = home.data.mass_diag(j.dof_adr);
                let b = m.dof_damping(j.dof_adr);
                let tau = if b > 0.0 {
                    b * v / -(-b * period / inertia).exp_m1()
                } else {
                    inertia * v / period
                };
                tau.min(bound)
            })
            .collect())
    }

    /// The home pose of the controlled joints.
    pub fn home(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| self.home_qpos[j.qpos_adr])
            .collect()
    }

    /// Controlled joints to `q`, all velocities 0, time 0; joints without an actuator to their
    /// held (home) pose. Fails if `q` has the wrong length, is not finite, or puts a joint outside
    /// its range.
    pub fn reset(&mut self, q: &[f64]) -> Result<(), EnvError> {
        self.check_vec("reset pose", q)?;
        for (j, &x) in self.joints.iter().zip(q) {
            if let Some((lo, hi)) = j.range {
                if x < lo - 1e-9 || x > hi + 1e-9 {
                    return Err(EnvError::OutOfRange {
                        joint: j.name.clone(),
                        q: x,
                        lo,
                        hi,
                    });
                }
            }
        }
        self.reset_home();
        let adrs: Vec<usize> = self.joints.iter().map(|j| j.qpos_adr).collect();
        let qpos = self.data.qpos_mut();
        for (adr, &x) in adrs.into_iter().zip(q) {
            qpos[adr] = x;
        }
        Ok(())
    }

    /// Sets the payload mass (kg, 0 ..= 2), modelled as a solid sphere of radius 3 cm on the
    /// payload body. The state is kept; the simulation continues with the new mass. The model is
    /// copied first, so no other arm sharing nothing with this one is affected.
    pub fn set_payload(&mut self, kg: f64) -> Result<(), EnvError> {
        if !(kg.is_finite() && (0.0..=PAYLOAD_MAX_KG).contains(&kg)) {
            return Err(EnvError::PayloadRange {
                kg,
                max: PAYLOAD_MAX_KG,
            });
        }
        let b = self.check_payload(kg)?;
        let mut m = self.base_model.try_clone()?;
        let i = 0.4 * kg * PAYLOAD_RADIUS_M * PAYLOAD_RADIUS_M;
        m.set_body_mass(b, kg, [i, i, i])?;
        let mut data = Data::new(Arc::new(m))?;
        data.copy_state_from(&self.data)?;
        self.data = data;
        self.payload_kg = kg;
        Ok(())
    }

    /// Checks that [`Arm::set_payload`]`(kg)` would change the arm: the payload body exists, some
    /// controlled joint carries it, and `kg` differs from its current mass. Returns the body's
    /// id. A study calls it before running, so a payload that changes nothing fails up front.
    pub fn check_payload(&self, kg: f64) -> Result<usize, EnvError> {
        let name = &self.cfg.payload_body;
        let b = self
            .payload_body
            .ok_or_else(|| EnvError::NoPayloadBody { name: name.clone() })?;
        if self.joints_carrying(b).is_empty() {
            return Err(EnvError::PayloadNotCarried {
                name: name.clone(),
                joints: self.joint_names().join(", "),
            });
        }
        if kg == self.payload_kg {
            return Err(EnvError::PayloadUnchanged {
                name: name.clone(),
                kg,
            });
        }
        Ok(b)
    }

    /// A second arm on the same current model (payload included), in the same state: scratch for
    /// trying actions without touching this one (the true-model baseline, `super::TrueModel`).
    pub fn fork(&self) -> Result<Arm, EnvError> {
        let mut data = Data::new(Arc::clone(self.data.model_ref()))?;
        data.copy_state_from(&self.data)?;
        Ok(Arm {
            cfg: self.cfg.clone(),
            base_model: Arc::clone(&self.base_model),
            data,
            joints: self.joints.clone(),
            home_qpos: self.home_qpos.clone(),
            comp_bodies: self.comp_bodies.clone(),
            payload_body: self.payload_body,
            payload_kg: self.payload_kg,
            substeps: self.substeps,
            last_torque: self.last_torque.clone(),
            last_limited: self.last_limited.clone(),
            jac: self.jac.clone(),
            qfrc: self.qfrc.clone(),
            // A scratch copy's work is part of its owner's.
            work: None,
        })
    }

    /// As [`Arm::fork`], simulating with a physics timestep `factor` times this arm's (and
    /// `1/factor` as many substeps per control period; `factor` must divide the substeps): a
    /// cheaper, approximate copy of the simulator for the true-model baseline.
    pub fn fork_coarse(&self, factor: usize) -> Result<Arm, EnvError> {
        if factor == 0 || self.substeps % factor != 0 {
            return Err(EnvError::Config {
                key: "true_model_step_factor",
                reason: format!(
                    "{factor} must be >= 1 and divide the {} physics steps of a control period",
                    self.substeps
                ),
            });
        }
        let mut arm = self.fork()?;
        if factor > 1 {
            let mut m = self.data.model().try_clone()?;
            m.set_timestep(self.timestep() * factor as f64)?;
            let mut data = Data::new(Arc::new(m))?;
            data.copy_state_from(&self.data)?;
            arm.data = data;
            arm.substeps = self.substeps / factor;
        }
        Ok(arm)
    }

    /// An identity of the model this arm simulates now: a payload change makes a new model, so
    /// a new key.
    pub fn model_key(&self) -> usize {
        Arc::as_ptr(self.data.model_ref()) as usize
    }

    /// Sets the controlled joints' positions and velocities to `s = [q, qd]`, leaving every other
    /// part of the simulation state as it is.
    pub(crate) fn set_state(&mut self, s: &[f64]) {
        let n = self.joints.len();
        for (i, j) in self.joints.iter().enumerate() {
            self.data.qpos_mut()[j.qpos_adr] = s[i];
            self.data.qvel_mut()[j.dof_adr] = s[n + i];
        }
    }

    /// Saves the full simulation state (for trying an action and rolling it back).
    pub(crate) fn save(&self) -> Snapshot {
        Snapshot {
            data: self.data.save_state(),
            torque: self.last_torque.clone(),
            limited: self.last_limited.clone(),
        }
    }

    /// Restores a state from [`Arm::save`].
    pub(crate) fn restore(&mut self, s: &Snapshot) -> Result<(), EnvError> {
        self.data.restore_state(&s.data)?;
        self.last_torque.clone_from(&s.torque);
        self.last_limited.clone_from(&s.limited);
        Ok(())
    }
}

/// The id of hinge or slide joint `name`, or an error for config key `key` listing the valid ones.
fn hinge_or_slide(model: &Model, key: &'static str, name: &str) -> Result<usize, EnvError> {
    let ok = |j: usize| matches!(model.jnt_type(j), JointType::Hinge | JointType::Slide);
    model
        .id(ObjType::Joint, name)
        .filter(|&j| ok(j))
        .ok_or_else(|| EnvError::Config {
            key,
            reason: format!(
                "`{name}` is not a hinge or slide joint of the model; valid joints: {}",
                (0..model.njnt())
                    .filter(|&j| ok(j))
                    .filter_map(|j| model.name(ObjType::Joint, j))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })
}

/// The controlled joints: hinge/slide joints driven by motor actuators, in actuator order.
pub(super) fn controlled_joints(m: &Model) -> Result<Vec<JointInfo>, EnvError> {
    let mut out: Vec<JointInfo> = Vec::new();
    for a in 0..m.nu() {
        let Some(jid) = m.actuator_motor_joint(a) else {
            continue;
        };
        let actuator_name = m.name_or_id(ObjType::Actuator, a);
        let name = m.name_or_id(ObjType::Joint, jid);
        let kind = match m.jnt_type(jid) {
            JointType::Hinge => JointKind::Hinge,
            JointType::Slide => JointKind::Slide,
            other => {
                return Err(EnvError::BadActuator {
                    actuator: actuator_name,
                    reason: format!(
                        "drives joint '{name}' of type {other:?}; controlled joints must be hinge or slide joints"
                    ),
                })
            }
        };
        if let Some(prev) = out.iter().find(|j| j.joint_id == jid) {
            return Err(EnvError::BadActuator {
                actuator: actuator_name,
                reason: format!(
                    "joint '{name}' is already driven by actuator '{}'; use one motor per controlled joint",
                    prev.actuator_name
                ),
            });
        }
        let Some(action_bounds) = m.actuator_ctrlrange(a) else {
            return Err(EnvError::BadActuator {
                actuator: actuator_name,
                reason: "has no control range; add ctrllimited=\"true\" ctrlrange=\"lo hi\" (the action bounds)".into(),
            });
        };
        if action_bounds.0.partial_cmp(&action_bounds.1) != Some(std::cmp::Ordering::Less) {
            return Err(EnvError::BadActuator {
                actuator: actuator_name,
                reason: format!("empty control range {action_bounds:?}"),
            });
        }
        let effort_per_ctrl = m.actuator_effort_per_ctrl(a);
        if effort_per_ctrl == 0.0 || !effort_per_ctrl.is_finite() {
            return Err(EnvError::BadActuator {
                actuator: actuator_name,
                reason: "has zero gain or gear, so it applies no effort".into(),
            });
        }
        out.push(JointInfo {
            name,
            range: m.jnt_range(jid),
            action_bounds,
            kind,
            joint_id: jid,
            actuator_id: a,
            actuator_name,
            qpos_adr: m.jnt_qposadr(jid),
            dof_adr: m.jnt_dofadr(jid),
            effort_per_ctrl,
            safety: JointSafety::velocity_only(1.0),
            usable_range: m.jnt_range(jid),
        });
    }
    if out.is_empty() {
        return Err(EnvError::NoMotorActuators);
    }
    Ok(out)
}
