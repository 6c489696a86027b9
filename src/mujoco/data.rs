//! [`Data`]: an `mjData` tied to its [`Model`], freed on drop.

use std::ops::Deref;
use std::ptr::NonNull;
use std::sync::Arc;

use super::error::{self, guard, warning_name, MjError};
use super::model::{slice, slice_mut, Model};
use super::sys;

mod sealed {
    pub trait Sealed {}
    impl Sealed for &super::Model {}
    impl Sealed for std::sync::Arc<super::Model> {}
}

/// How a [`Data`] holds its model: a borrow (`&Model`) or a shared owner (`Arc<Model>`). Sealed:
/// both dereference to the same model for their whole life, which the raw calls rely on.
pub trait ModelRef: Deref<Target = Model> + sealed::Sealed {}
impl ModelRef for &Model {}
impl ModelRef for Arc<Model> {}

type StageFn = unsafe extern "C-unwind" fn(*const sys::mjModel, *mut sys::mjData);

/// Simulation state of one [`Model`]: `Send` (move it to a worker thread), not `Sync`.
///
/// Every call that runs the engine is guarded: a MuJoCo error becomes [`MjError::Engine`] and
/// the data is reset (`mj_resetData`); new warnings during the call become [`MjError::Physics`].
pub struct Data<M: ModelRef> {
    model: M,
    ptr: NonNull<sys::mjData>,
}

// SAFETY: an mjData has no thread affinity; moving it together with its model handle is sound
// when the handle itself may move (`&Model` needs `Model: Sync`, `Arc<Model>` needs Send + Sync;
// both hold).
unsafe impl<M: ModelRef + Send> Send for Data<M> {}

impl<M: ModelRef> Drop for Data<M> {
    fn drop(&mut self) {
        // SAFETY: ptr from mj_makeData, freed once; the model outlives it (held in self).
        unsafe { sys::mj_deleteData(self.ptr.as_ptr()) }
    }
}

impl<M: ModelRef> std::fmt::Debug for Data<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data")
            .field("time", &self.time())
            .field("qpos", &self.qpos())
            .finish()
    }
}

impl<M: ModelRef> Data<M> {
    /// Allocates the data of `model` (`mj_makeData`), in the reference configuration.
    pub fn new(model: M) -> Result<Self, MjError> {
        error::init()?;
        let m = model.as_ptr();
        // SAFETY: valid model.
        let p = guard("mj_makeData", || unsafe { sys::mj_makeData(m) })?;
        let ptr = NonNull::new(p).ok_or_else(|| MjError::Engine {
            call: "mj_makeData",
            message:
                "could not allocate mjData (out of memory, or the model's <size> is too large)"
                    .into(),
        })?;
        Ok(Data { model, ptr })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The model handle.
    pub fn model_ref(&self) -> &M {
        &self.model
    }

    /// The raw `mjData`, read-only.
    pub fn raw(&self) -> &sys::mjData {
        // SAFETY: valid while self lives.
        unsafe { self.ptr.as_ref() }
    }

    /// The raw pointer, for FFI calls beyond this wrapper. Engine calls made through it are not
    /// guarded.
    pub fn as_mut_ptr(&mut self) -> *mut sys::mjData {
        self.ptr.as_ptr()
    }

    fn d(&self) -> &sys::mjData {
        self.raw()
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.d().time
    }
    /// Sets the simulated time (s).
    pub fn set_time(&mut self, t: f64) {
        // SAFETY: exclusive access.
        unsafe { self.ptr.as_mut().time = t }
    }

    /// Generalised positions (nq).
    pub fn qpos(&self) -> &[f64] {
        // SAFETY: nq entries, valid while self lives.
        unsafe { slice(self.d().qpos, self.model.nq()) }
    }
    /// Generalised positions (nq), writable.
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        let n = self.model.nq();
        // SAFETY: exclusive access; nq entries.
        unsafe { slice_mut(self.d().qpos, n) }
    }
    /// Generalised velocities (nv).
    pub fn qvel(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { slice(self.d().qvel, self.model.nv()) }
    }
    /// Generalised velocities (nv), writable.
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        let n = self.model.nv();
        // SAFETY: exclusive access; nv entries.
        unsafe { slice_mut(self.d().qvel, n) }
    }
    /// Generalised accelerations (nv), as computed by the last forward pass.
    pub fn qacc(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { slice(self.d().qacc, self.model.nv()) }
    }
    /// Accelerations given to [`Data::inverse`] (same array as `qacc`), writable.
    pub fn qacc_mut(&mut self) -> &mut [f64] {
        let n = self.model.nv();
        // SAFETY: exclusive access; nv entries.
        unsafe { slice_mut(self.d().qacc, n) }
    }
    /// Actuator controls (nu).
    pub fn ctrl(&self) -> &[f64] {
        // SAFETY: nu entries.
        unsafe { slice(self.d().ctrl, self.model.nu()) }
    }
    /// Actuator controls (nu), writable.
    pub fn ctrl_mut(&mut self) -> &mut [f64] {
        let n = self.model.nu();
        // SAFETY: exclusive access; nu entries.
        unsafe { slice_mut(self.d().ctrl, n) }
    }
    /// Applied generalised forces (nv).
    pub fn qfrc_applied(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { slice(self.d().qfrc_applied, self.model.nv()) }
    }
    /// Applied generalised forces (nv), writable.
    pub fn qfrc_applied_mut(&mut self) -> &mut [f64] {
        let n = self.model.nv();
        // SAFETY: exclusive access; nv entries.
        unsafe { slice_mut(self.d().qfrc_applied, n) }
    }
    /// Bias forces: Coriolis, centrifugal, gravity (nv).
    pub fn qfrc_bias(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { slice(self.d().qfrc_bias, self.model.nv()) }
    }
    /// Actuator forces in generalised coordinates (nv).
    pub fn qfrc_actuator(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { slice(self.d().qfrc_actuator, self.model.nv()) }
    }
    /// Inverse-dynamics result of [`Data::inverse`] (nv).
    pub fn qfrc_inverse(&self) -> &[f64] {
        // SAFETY: nv entries.
        unsafe { slice(self.d().qfrc_inverse, self.model.nv()) }
    }
    /// Diagonal entry of the joint-space inertia matrix for dof `dof` (`qM[dof_Madr[dof]]`,
    /// armature included; kg·m² or kg). Current after [`Data::forward`] or [`Data::step1`].
    pub fn mass_diag(&self, dof: usize) -> f64 {
        assert!(dof < self.model.nv(), "dof id out of range");
        // SAFETY: dof_Madr has nv entries (dof checked); each is an index into qM (nM entries).
        unsafe {
            let adr = *self.model.raw().dof_Madr.add(dof) as usize;
            *self.d().qM.add(adr)
        }
    }
    /// Actuator forces in actuator space (nu).
    pub fn actuator_force(&self) -> &[f64] {
        // SAFETY: nu entries.
        unsafe { slice(self.d().actuator_force, self.model.nu()) }
    }
    /// Cartesian position of body `b`'s frame (world frame, m).
    pub fn xpos(&self, b: usize) -> [f64; 3] {
        self.vec3(self.d().xpos, b)
    }
    /// Cartesian position of body `b`'s centre of mass (world frame, m).
    pub fn xipos(&self, b: usize) -> [f64; 3] {
        self.vec3(self.d().xipos, b)
    }
    fn vec3(&self, p: *const f64, b: usize) -> [f64; 3] {
        assert!(b < self.model.nbody(), "body id out of range");
        // SAFETY: 3 per body; b checked.
        unsafe { [*p.add(3 * b), *p.add(3 * b + 1), *p.add(3 * b + 2)] }
    }

    /// MuJoCo's warning counters (`d->warning[i].number`, `mjNWARNING` = 8 entries).
    pub fn warning_counts(&self) -> [i32; sys::mjtWarning__mjNWARNING as usize] {
        let mut out = [0; sys::mjtWarning__mjNWARNING as usize];
        for (o, w) in out.iter_mut().zip(self.d().warning.iter()) {
            *o = w.number;
        }
        out
    }

    /// Runs one engine stage, guarded: a MuJoCo error resets the data and returns
    /// [`MjError::Engine`]; new warnings return [`MjError::Physics`].
    fn run(&mut self, call: &'static str, f: StageFn) -> Result<(), MjError> {
        let before = self.warning_counts();
        let time = self.time();
        let _ = error::take_warnings();
        let m = self.model.as_ptr();
        let d = self.ptr.as_ptr();
        // SAFETY: m and d are valid and belong together; d is exclusively borrowed.
        if let Err(e) = guard(call, || unsafe { f(m, d) }) {
            // SAFETY: as above; resetting drops the stack marks leaked by the unwind.
            unsafe { sys::mj_resetData(m, d) };
            return Err(e);
        }
        let after = self.warning_counts();
        let new: Vec<usize> = (0..after.len()).filter(|&i| after[i] > before[i]).collect();
        if new.is_empty() {
            return Ok(());
        }
        let messages = error::take_warnings();
        let mut warnings: Vec<String> = new.iter().map(|&i| warning_name(i).to_string()).collect();
        if !messages.is_empty() {
            warnings.push(format!("MuJoCo said: {}", messages.join(" | ")));
        }
        Err(MjError::Physics { warnings, time })
    }

    /// One physics step (`mj_step`), guarded.
    pub fn step(&mut self) -> Result<(), MjError> {
        self.run("mj_step", sys::mj_step)
    }
    /// First half of a step (`mj_step1`: positions and velocities), guarded. Between `step1`
    /// and `step2` the kinematics, `subtree_com` and velocities are current, so controls and applied
    /// forces can depend on them.
    pub fn step1(&mut self) -> Result<(), MjError> {
        self.run("mj_step1", sys::mj_step1)
    }
    /// Second half of a step (`mj_step2`: actuation, acceleration, integration; Euler or
    /// implicit — RK4 falls back to Euler), guarded.
    pub fn step2(&mut self) -> Result<(), MjError> {
        self.run("mj_step2", sys::mj_step2)
    }
    /// Forward dynamics without integration (`mj_forward`), guarded.
    pub fn forward(&mut self) -> Result<(), MjError> {
        self.run("mj_forward", sys::mj_forward)
    }
    /// Inverse dynamics (`mj_inverse`): from `qpos`, `qvel`, `qacc` to `qfrc_inverse`, guarded.
    pub fn inverse(&mut self) -> Result<(), MjError> {
        self.run("mj_inverse", sys::mj_inverse)
    }
    /// Forward kinematics only (`mj_kinematics`), guarded.
    pub fn kinematics(&mut self) -> Result<(), MjError> {
        self.run("mj_kinematics", sys::mj_kinematics)
    }
    /// Centres of mass of subtrees and com-based motion quantities (`mj_comPos`); needs
    /// [`Data::kinematics`] first.
    pub fn com_pos(&mut self) -> Result<(), MjError> {
        self.run("mj_comPos", sys::mj_comPos)
    }

    /// Resets to the model's reference state (`mj_resetData`).
    pub fn reset(&mut self) {
        // SAFETY: valid pair; exclusive access.
        unsafe { sys::mj_resetData(self.model.as_ptr(), self.ptr.as_ptr()) }
    }

    /// Resets to keyframe `k` (`mj_resetDataKeyframe`).
    pub fn reset_keyframe(&mut self, k: usize) -> Result<(), MjError> {
        if k >= self.model.nkey() {
            return Err(MjError::InvalidArgument(format!(
                "keyframe {k} out of range (the model has {})",
                self.model.nkey()
            )));
        }
        let m = self.model.as_ptr();
        let d = self.ptr.as_ptr();
        // SAFETY: valid pair; k checked.
        guard("mj_resetDataKeyframe", || unsafe {
            sys::mj_resetDataKeyframe(m, d, k as i32)
        })
        .inspect_err(|_| {
            // SAFETY: as above.
            unsafe { sys::mj_resetData(m, d) }
        })
    }

    fn check_body(&self, b: usize) -> Result<(), MjError> {
        if b >= self.model.nbody() {
            return Err(MjError::InvalidArgument(format!(
                "body id {b} out of range (the model has {} bodies)",
                self.model.nbody()
            )));
        }
        Ok(())
    }

    fn jac_check(&self, jacp: &[f64], jacr: &Option<&mut [f64]>) -> Result<(), MjError> {
        let n = 3 * self.model.nv();
        if jacp.len() != n || jacr.as_ref().is_some_and(|r| r.len() != n) {
            return Err(MjError::InvalidArgument(format!(
                "Jacobian buffers must hold 3 x nv = {n} values"
            )));
        }
        Ok(())
    }

    /// Translational (and optionally rotational) Jacobian of body `b`'s centre of mass
    /// (`mj_jacBodyCom`), row-major 3 x nv each. Needs kinematics and `mj_comPos` to be current
    /// (e.g. after [`Data::forward`] or [`Data::step1`]).
    pub fn jac_body_com(
        &self,
        b: usize,
        jacp: &mut [f64],
        mut jacr: Option<&mut [f64]>,
    ) -> Result<(), MjError> {
        self.check_body(b)?;
        self.jac_check(jacp, &jacr)?;
        let r = jacr
            .as_mut()
            .map_or(std::ptr::null_mut(), |r| r.as_mut_ptr());
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        // SAFETY: buffers hold 3*nv; b checked; mj_jacBodyCom only reads d.
        guard("mj_jacBodyCom", || unsafe {
            sys::mj_jacBodyCom(m, d, jacp.as_mut_ptr(), r, b as i32)
        })
    }

    /// Jacobian of body `b`'s frame origin (`mj_jacBody`), row-major 3 x nv each.
    pub fn jac_body(
        &self,
        b: usize,
        jacp: &mut [f64],
        mut jacr: Option<&mut [f64]>,
    ) -> Result<(), MjError> {
        self.check_body(b)?;
        self.jac_check(jacp, &jacr)?;
        let r = jacr
            .as_mut()
            .map_or(std::ptr::null_mut(), |r| r.as_mut_ptr());
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        // SAFETY: as jac_body_com.
        guard("mj_jacBody", || unsafe {
            sys::mj_jacBody(m, d, jacp.as_mut_ptr(), r, b as i32)
        })
    }

    /// Jacobian of site `s` (`mj_jacSite`), row-major 3 x nv each.
    pub fn jac_site(
        &self,
        s: usize,
        jacp: &mut [f64],
        mut jacr: Option<&mut [f64]>,
    ) -> Result<(), MjError> {
        if s >= self.model.raw().nsite as usize {
            return Err(MjError::InvalidArgument(format!(
                "site id {s} out of range"
            )));
        }
        self.jac_check(jacp, &jacr)?;
        let r = jacr
            .as_mut()
            .map_or(std::ptr::null_mut(), |r| r.as_mut_ptr());
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        // SAFETY: as jac_body_com; s checked.
        guard("mj_jacSite", || unsafe {
            sys::mj_jacSite(m, d, jacp.as_mut_ptr(), r, s as i32)
        })
    }

    /// Copies the dynamic state (time, qpos, qvel, act, ctrl, qfrc_applied, qacc_warmstart) from
    /// another data of a model with the same sizes (e.g. a copy of this model with other masses).
    pub fn copy_state_from<N: ModelRef>(&mut self, other: &Data<N>) -> Result<(), MjError> {
        let (a, b) = (self.model.raw(), other.model.raw());
        if (a.nq, a.nv, a.na, a.nu) != (b.nq, b.nv, b.na, b.nu) {
            return Err(MjError::InvalidArgument(
                "copy_state_from: models differ in nq/nv/na/nu".into(),
            ));
        }
        let (nq, nv, na, nu) = (a.nq as usize, a.nv as usize, a.na as usize, a.nu as usize);
        let s = other.raw();
        // SAFETY: sizes equal; the two datas are distinct allocations (self is &mut).
        unsafe {
            let d = self.ptr.as_mut();
            d.time = s.time;
            for (dst, src, n) in [
                (d.qpos, s.qpos, nq),
                (d.qvel, s.qvel, nv),
                (d.act, s.act, na),
                (d.ctrl, s.ctrl, nu),
                (d.qfrc_applied, s.qfrc_applied, nv),
                (d.qacc_warmstart, s.qacc_warmstart, nv),
            ] {
                if n > 0 {
                    std::ptr::copy_nonoverlapping(src, dst, n);
                }
            }
        }
        Ok(())
    }

    /// Saves the dynamic state (time, qpos, qvel, act, ctrl, qfrc_applied, qacc_warmstart), e.g.
    /// to try an action and roll it back with [`Data::restore_state`]; restoring reproduces the
    /// same trajectory bit for bit.
    pub fn save_state(&self) -> DataState {
        let (nq, nv, na, nu) = {
            let m = self.model.raw();
            (m.nq as usize, m.nv as usize, m.na as usize, m.nu as usize)
        };
        let d = self.d();
        // SAFETY: sizes from the model of this data.
        unsafe {
            DataState {
                time: d.time,
                qpos: slice(d.qpos, nq).to_vec(),
                qvel: slice(d.qvel, nv).to_vec(),
                act: slice(d.act, na).to_vec(),
                ctrl: slice(d.ctrl, nu).to_vec(),
                qfrc_applied: slice(d.qfrc_applied, nv).to_vec(),
                qacc_warmstart: slice(d.qacc_warmstart, nv).to_vec(),
            }
        }
    }

    /// Restores a state saved by [`Data::save_state`] of a data of the same model sizes.
    pub fn restore_state(&mut self, s: &DataState) -> Result<(), MjError> {
        let m = self.model.raw();
        let (nq, nv, na, nu) = (m.nq as usize, m.nv as usize, m.na as usize, m.nu as usize);
        if (s.qpos.len(), s.qvel.len(), s.act.len(), s.ctrl.len()) != (nq, nv, na, nu) {
            return Err(MjError::InvalidArgument(
                "restore_state: state of a model with other sizes".into(),
            ));
        }
        // SAFETY: exclusive access; sizes checked.
        unsafe {
            let d = self.ptr.as_mut();
            d.time = s.time;
            slice_mut(d.qpos, nq).copy_from_slice(&s.qpos);
            slice_mut(d.qvel, nv).copy_from_slice(&s.qvel);
            slice_mut(d.act, na).copy_from_slice(&s.act);
            slice_mut(d.ctrl, nu).copy_from_slice(&s.ctrl);
            slice_mut(d.qfrc_applied, nv).copy_from_slice(&s.qfrc_applied);
            slice_mut(d.qacc_warmstart, nv).copy_from_slice(&s.qacc_warmstart);
        }
        Ok(())
    }
}

/// A saved dynamic state of a [`Data`] (see [`Data::save_state`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DataState {
    /// Simulated time (s).
    pub time: f64,
    /// Generalised positions (nq).
    pub qpos: Vec<f64>,
    /// Generalised velocities (nv).
    pub qvel: Vec<f64>,
    /// Actuator activations (na).
    pub act: Vec<f64>,
    /// Controls (nu).
    pub ctrl: Vec<f64>,
    /// Applied generalised forces (nv).
    pub qfrc_applied: Vec<f64>,
    /// Warm start of the constraint solver (nv).
    pub qacc_warmstart: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    const PENDULUM: &str = r#"<mujoco><worldbody><body><joint name="j" type="hinge" axis="0 1 0" damping="0.1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/></body></worldbody>
        <actuator><motor joint="j" ctrllimited="true" ctrlrange="-1 1"/></actuator></mujoco>"#;

    #[test]
    fn save_and_restore_reproduce_the_trajectory_bit_for_bit() {
        let m = Model::from_xml_str(PENDULUM).unwrap();
        let mut d = Data::new(&m).unwrap();
        d.ctrl_mut()[0] = 0.3;
        for _ in 0..10 {
            d.step().unwrap();
        }
        let saved = d.save_state();
        let run = |d: &mut Data<&Model>| {
            for _ in 0..50 {
                d.step().unwrap();
            }
            (d.qpos().to_vec(), d.qvel().to_vec(), d.time())
        };
        let a = run(&mut d);
        d.restore_state(&saved).unwrap();
        assert_eq!(a, run(&mut d));
    }

    #[test]
    fn state_copies_across_a_model_copy() {
        let m = Arc::new(Model::from_xml_str(PENDULUM).unwrap());
        let mut d = Data::new(Arc::clone(&m)).unwrap();
        d.qpos_mut()[0] = 0.4;
        d.step().unwrap();
        let mut e = Data::new(Arc::new(m.try_clone().unwrap())).unwrap();
        e.copy_state_from(&d).unwrap();
        assert_eq!(
            (e.qpos(), e.qvel(), e.time()),
            (d.qpos(), d.qvel(), d.time())
        );
        d.step().unwrap();
        e.step().unwrap();
        assert_eq!(e.qpos(), d.qpos());
    }

    #[test]
    fn bad_control_is_a_physics_fault() {
        let m = Model::from_xml_str(PENDULUM).unwrap();
        let mut d = Data::new(&m).unwrap();
        d.ctrl_mut()[0] = f64::NAN;
        let e = d.step().unwrap_err();
        assert!(matches!(e, MjError::Physics { .. }), "{e}");
        assert!(d.reset_keyframe(0).is_err(), "no keyframes");
    }
}
