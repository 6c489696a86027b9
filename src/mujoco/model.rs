//! [`Model`]: an `mjModel` loaded from MJCF, with typed read access.

use std::ffi::{c_char, CStr, CString};
use std::path::Path;
use std::ptr::NonNull;

use super::error::{self, guard, one_line, MjError};
use super::sys;

/// Size of the buffer MuJoCo writes load errors and warnings into.
const ERR_LEN: usize = 1000;

/// MuJoCo object kinds used for name look-ups (`mjtObj`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ObjType {
    /// `mjOBJ_BODY`
    Body,
    /// `mjOBJ_JOINT`
    Joint,
    /// `mjOBJ_GEOM`
    Geom,
    /// `mjOBJ_SITE`
    Site,
    /// `mjOBJ_ACTUATOR`
    Actuator,
    /// `mjOBJ_SENSOR`
    Sensor,
    /// `mjOBJ_KEY`
    Key,
    /// `mjOBJ_NUMERIC` (`<custom><numeric>`: named arrays of numbers a model carries for its
    /// user, e.g. per-joint controller settings)
    Numeric,
}

impl ObjType {
    fn raw(self) -> i32 {
        (match self {
            ObjType::Body => sys::mjtObj__mjOBJ_BODY,
            ObjType::Joint => sys::mjtObj__mjOBJ_JOINT,
            ObjType::Geom => sys::mjtObj__mjOBJ_GEOM,
            ObjType::Site => sys::mjtObj__mjOBJ_SITE,
            ObjType::Actuator => sys::mjtObj__mjOBJ_ACTUATOR,
            ObjType::Sensor => sys::mjtObj__mjOBJ_SENSOR,
            ObjType::Key => sys::mjtObj__mjOBJ_KEY,
            ObjType::Numeric => sys::mjtObj__mjOBJ_NUMERIC,
        }) as i32
    }

    /// Lower-case name of the kind, for messages.
    pub fn label(self) -> &'static str {
        match self {
            ObjType::Body => "body",
            ObjType::Joint => "joint",
            ObjType::Geom => "geom",
            ObjType::Site => "site",
            ObjType::Actuator => "actuator",
            ObjType::Sensor => "sensor",
            ObjType::Key => "keyframe",
            ObjType::Numeric => "numeric",
        }
    }

    fn count(self, m: &sys::mjModel) -> i32 {
        match self {
            ObjType::Body => m.nbody,
            ObjType::Joint => m.njnt,
            ObjType::Geom => m.ngeom,
            ObjType::Site => m.nsite,
            ObjType::Actuator => m.nu,
            ObjType::Sensor => m.nsensor,
            ObjType::Key => m.nkey,
            ObjType::Numeric => m.nnumeric,
        }
    }
}

/// Joint kinds (`mjtJoint`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Free joint (7 qpos, 6 dofs).
    Free,
    /// Ball joint (4 qpos, 3 dofs).
    Ball,
    /// Prismatic joint (1 qpos, 1 dof).
    Slide,
    /// Revolute joint (1 qpos, 1 dof).
    Hinge,
}

/// A compiled MuJoCo model. Immutable once shared; `Send + Sync`: many threads may simulate the
/// same model at once, each with its own [`super::Data`].
pub struct Model {
    ptr: NonNull<sys::mjModel>,
    warnings: Vec<String>,
}

// SAFETY: an mjModel is a plain heap block with no thread affinity; MuJoCo only reads it during
// simulation (the maintainers' recommended pattern is one model shared by threads, one data each).
// Mutation needs `&mut Model`, which excludes concurrent readers.
unsafe impl Send for Model {}
// SAFETY: see above; `&Model` only permits reads.
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: ptr came from mj_loadXML/mj_copyModel and is freed exactly once; no Data can
        // outlive it (Data holds a borrow or an Arc of the Model).
        unsafe { sys::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let m = self.raw();
        f.debug_struct("Model")
            .field("nq", &m.nq)
            .field("nv", &m.nv)
            .field("nu", &m.nu)
            .field("nbody", &m.nbody)
            .field("timestep", &m.opt.timestep)
            .finish()
    }
}

fn load(filename: &CString, vfs: *const sys::mjVFS, source_name: &str) -> Result<Model, MjError> {
    let mut err = vec![0 as c_char; ERR_LEN];
    let _ = error::take_warnings();
    // SAFETY: filename is NUL-terminated; vfs is null or a valid VFS; err has ERR_LEN bytes.
    let p = guard("mj_loadXML", || unsafe {
        sys::mj_loadXML(filename.as_ptr(), vfs, err.as_mut_ptr(), ERR_LEN as i32)
    });
    // SAFETY: MuJoCo NUL-terminates within ERR_LEN (the buffer was zeroed).
    let msg = unsafe { CStr::from_ptr(err.as_ptr()) }
        .to_string_lossy()
        .into_owned();
    let mut handler_warnings = error::take_warnings();
    let p = match p {
        Ok(p) => p,
        Err(MjError::Engine { message, .. }) => {
            return Err(MjError::Load {
                source_name: source_name.to_string(),
                message: one_line(&message),
            })
        }
        Err(e) => return Err(e),
    };
    // Test the pointer, not the buffer: a warning leaves a model *and* a message.
    match NonNull::new(p) {
        None => Err(MjError::Load {
            source_name: source_name.to_string(),
            message: if msg.trim().is_empty() {
                "MuJoCo gave no message".to_string()
            } else {
                one_line(&msg)
            },
        }),
        Some(ptr) => {
            let mut warnings = Vec::new();
            if !msg.trim().is_empty() {
                warnings.push(one_line(&msg));
            }
            warnings.append(&mut handler_warnings);
            Ok(Model { ptr, warnings })
        }
    }
}

/// Frees a heap-allocated VFS on drop.
struct Vfs(NonNull<sys::mjVFS>);

impl Vfs {
    fn new() -> Result<Self, MjError> {
        let layout = std::alloc::Layout::new::<sys::mjVFS>();
        // SAFETY: mjVFS is plain old data (ints, chars, pointers); all-zero is valid, and
        // mj_defaultVFS initialises it. It is ~2 MB, hence the heap.
        let p = unsafe { std::alloc::alloc_zeroed(layout) } as *mut sys::mjVFS;
        let Some(p) = NonNull::new(p) else {
            std::alloc::handle_alloc_error(layout)
        };
        let vfs = Vfs(p);
        // SAFETY: p points to a zeroed mjVFS.
        guard("mj_defaultVFS", || unsafe {
            sys::mj_defaultVFS(p.as_ptr())
        })?;
        Ok(vfs)
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        let p = self.0.as_ptr();
        // SAFETY: frees the file buffers MuJoCo allocated (mj_deleteVFS only calls mju_free),
        // then our block, once.
        let _ = guard("mj_deleteVFS", || unsafe { sys::mj_deleteVFS(p) });
        // SAFETY: the block came from alloc_zeroed with this layout and is freed once.
        unsafe {
            std::alloc::dealloc(
                self.0.as_ptr() as *mut u8,
                std::alloc::Layout::new::<sys::mjVFS>(),
            );
        }
    }
}

impl Model {
    /// Loads and compiles an MJCF file. MuJoCo's message on failure; its warnings in
    /// [`Model::load_warnings`].
    pub fn from_file(path: impl AsRef<Path>) -> Result<Model, MjError> {
        error::init()?;
        let path = path.as_ref();
        let shown = path.display().to_string();
        match std::fs::metadata(path) {
            Ok(md) if md.is_file() => {}
            Ok(_) => {
                return Err(MjError::Io {
                    path: shown,
                    reason: "not a regular file".into(),
                })
            }
            Err(e) => {
                return Err(MjError::Io {
                    path: shown,
                    reason: e.to_string(),
                })
            }
        }
        use std::os::unix::ffi::OsStrExt;
        let c = CString::new(path.as_os_str().as_bytes()).map_err(|_| MjError::Io {
            path: shown.clone(),
            reason: "path contains a NUL byte".into(),
        })?;
        load(&c, std::ptr::null(), &shown)
    }

    /// Loads and compiles an MJCF document given as a string (through a MuJoCo VFS; 2.2.2 has no
    /// `mj_loadXMLString`). Relative `file=` references resolve against the working directory.
    pub fn from_xml_str(xml: &str) -> Result<Model, MjError> {
        let name = CString::new("model_from_string.xml").expect("static name has no NUL");
        Model::from_xml_named(xml, &name, "<string>")
    }

    /// Compiles `xml`, the text of the file at `path` read earlier, as if MuJoCo read it from
    /// `path`: the text comes from memory (a VFS file named by the path), while relative
    /// `file=` references (includes, meshes) resolve beside `path` on disk, and MuJoCo's
    /// messages name `path`. A run reads each input once and compiles those bytes for every seed,
    /// so a file edited during the run changes nothing.
    pub fn from_xml_at(xml: &str, path: &Path) -> Result<Model, MjError> {
        use std::os::unix::ffi::OsStrExt;
        let shown = path.display().to_string();
        let name = CString::new(path.as_os_str().as_bytes()).map_err(|_| MjError::Io {
            path: shown.clone(),
            reason: "path contains a NUL byte".into(),
        })?;
        Model::from_xml_named(xml, &name, &shown)
    }

    fn from_xml_named(xml: &str, name: &CString, source: &str) -> Result<Model, MjError> {
        error::init()?;
        let bytes = xml.as_bytes();
        let len = i32::try_from(bytes.len())
            .map_err(|_| MjError::InvalidArgument("MJCF string longer than 2 GiB".into()))?;
        if xml.trim().is_empty() {
            return Err(MjError::Load {
                source_name: source.into(),
                message: "empty MJCF document".into(),
            });
        }
        let vfs = Vfs::new()?;
        let vp = vfs.0.as_ptr();
        // SAFETY: vfs is initialised; name is NUL-terminated.
        let rc = guard("mj_makeEmptyFileVFS", || unsafe {
            sys::mj_makeEmptyFileVFS(vp, name.as_ptr(), len)
        })?;
        if rc != 0 {
            return Err(MjError::Load {
                source_name: source.into(),
                message: format!("VFS error {rc}"),
            });
        }
        // SAFETY: the file just made is the last one, with a buffer of `len` bytes.
        unsafe {
            let v = &mut *vp;
            let i = (v.nfile - 1) as usize;
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), v.filedata[i] as *mut u8, bytes.len());
        }
        load(name, vfs.0.as_ptr(), source)
    }

    /// A deep copy (`mj_copyModel`), e.g. to change masses without touching a shared model.
    pub fn try_clone(&self) -> Result<Model, MjError> {
        // SAFETY: self.ptr is a valid model; dest NULL makes MuJoCo allocate.
        let p = guard("mj_copyModel", || unsafe {
            sys::mj_copyModel(std::ptr::null_mut(), self.ptr.as_ptr())
        })?;
        let ptr = NonNull::new(p).ok_or_else(|| MjError::Engine {
            call: "mj_copyModel",
            message: "out of memory".into(),
        })?;
        Ok(Model {
            ptr,
            warnings: self.warnings.clone(),
        })
    }

    /// MuJoCo's warnings from loading (empty when it compiled cleanly).
    pub fn load_warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The raw `mjModel`, read-only.
    pub fn raw(&self) -> &sys::mjModel {
        // SAFETY: valid for the lifetime of self.
        unsafe { self.ptr.as_ref() }
    }

    /// The raw pointer, for FFI calls that take `const mjModel*`.
    pub fn as_ptr(&self) -> *const sys::mjModel {
        self.ptr.as_ptr()
    }

    /// Number of generalised coordinates.
    pub fn nq(&self) -> usize {
        self.raw().nq as usize
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        self.raw().nv as usize
    }
    /// Number of actuators.
    pub fn nu(&self) -> usize {
        self.raw().nu as usize
    }
    /// Number of bodies, including the world (body 0).
    pub fn nbody(&self) -> usize {
        self.raw().nbody as usize
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        self.raw().njnt as usize
    }
    /// Number of keyframes.
    pub fn nkey(&self) -> usize {
        self.raw().nkey as usize
    }
    /// Simulation timestep (s).
    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }
    /// Sets the simulation timestep (s, finite and > 0). Needs exclusive access, as
    /// [`Model::set_body_mass`].
    pub fn set_timestep(&mut self, dt: f64) -> Result<(), MjError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MjError::InvalidArgument(format!(
                "timestep {dt} must be finite and > 0"
            )));
        }
        // SAFETY: exclusive access (&mut self).
        unsafe { self.ptr.as_mut().opt.timestep = dt };
        Ok(())
    }
    /// Gravity vector (m/s²).
    pub fn gravity(&self) -> [f64; 3] {
        self.raw().opt.gravity
    }
    /// Whether the integrator is RK4 (which `mj_step1`/`mj_step2` do not support).
    pub fn is_rk4(&self) -> bool {
        self.raw().opt.integrator == sys::mjtIntegrator__mjINT_RK4 as i32
    }

    /// Id of the named object, if present (`mj_name2id`).
    pub fn id(&self, kind: ObjType, name: &str) -> Option<usize> {
        let c = CString::new(name).ok()?;
        // SAFETY: valid model, NUL-terminated name, valid type.
        let id = unsafe { sys::mj_name2id(self.as_ptr(), kind.raw(), c.as_ptr()) };
        (id >= 0).then_some(id as usize)
    }

    /// Like [`Model::id`], with [`MjError::NotFound`] when absent.
    pub fn require_id(&self, kind: ObjType, name: &str) -> Result<usize, MjError> {
        self.id(kind, name).ok_or_else(|| MjError::NotFound {
            kind: kind.label(),
            name: name.to_string(),
        })
    }

    /// Name of object `id` (`mj_id2name`); `None` if unnamed or out of range.
    pub fn name(&self, kind: ObjType, id: usize) -> Option<String> {
        if id >= kind.count(self.raw()) as usize {
            return None;
        }
        // SAFETY: id in range; MuJoCo returns NULL or a pointer into the model's names.
        let p = unsafe { sys::mj_id2name(self.as_ptr(), kind.raw(), id as i32) };
        if p.is_null() {
            return None;
        }
        // SAFETY: NUL-terminated, lives as long as the model.
        let s = unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
        (!s.is_empty()).then_some(s)
    }

    /// Name of object `id`, or `<kind>#<id>` when unnamed.
    pub fn name_or_id(&self, kind: ObjType, id: usize) -> String {
        self.name(kind, id)
            .unwrap_or_else(|| format!("{}#{id}", kind.label()))
    }

    // ----- joints -----

    /// Type of joint `j`.
    pub fn jnt_type(&self, j: usize) -> JointType {
        match self.jnt_i32(self.raw().jnt_type, j) as u32 {
            sys::mjtJoint__mjJNT_FREE => JointType::Free,
            sys::mjtJoint__mjJNT_BALL => JointType::Ball,
            sys::mjtJoint__mjJNT_SLIDE => JointType::Slide,
            _ => JointType::Hinge,
        }
    }
    /// First qpos address of joint `j`.
    pub fn jnt_qposadr(&self, j: usize) -> usize {
        self.jnt_i32(self.raw().jnt_qposadr, j) as usize
    }
    /// First dof address of joint `j`.
    pub fn jnt_dofadr(&self, j: usize) -> usize {
        self.jnt_i32(self.raw().jnt_dofadr, j) as usize
    }
    /// Body that joint `j` moves.
    pub fn jnt_bodyid(&self, j: usize) -> usize {
        self.jnt_i32(self.raw().jnt_bodyid, j) as usize
    }
    /// The joint's range if it is limited.
    pub fn jnt_range(&self, j: usize) -> Option<(f64, f64)> {
        assert!(j < self.njnt(), "joint id out of range");
        let m = self.raw();
        // SAFETY: arrays of njnt (x2) entries; j checked.
        unsafe {
            if *m.jnt_limited.add(j) == 0 {
                return None;
            }
            Some((*m.jnt_range.add(2 * j), *m.jnt_range.add(2 * j + 1)))
        }
    }
    /// Damping of dof `i` (N·m·s/rad or N·s/m).
    pub fn dof_damping(&self, i: usize) -> f64 {
        assert!(i < self.nv(), "dof id out of range");
        // SAFETY: nv entries; i checked.
        unsafe { *self.raw().dof_damping.add(i) }
    }

    /// Dry friction of dof `i` (`frictionloss`, N·m or N).
    pub fn dof_frictionloss(&self, i: usize) -> f64 {
        assert!(i < self.nv(), "dof id out of range");
        // SAFETY: nv entries; i checked.
        unsafe { *self.raw().dof_frictionloss.add(i) }
    }

    /// Sets the dry friction (`frictionloss`, N·m or N) of dof `dof`. Needs exclusive access, as
    /// [`Model::set_body_mass`]; nothing compiled depends on it.
    pub fn set_dof_frictionloss(&mut self, dof: usize, friction: f64) -> Result<(), MjError> {
        if dof >= self.nv() {
            return Err(MjError::InvalidArgument(format!(
                "dof {dof} is not a degree of freedom of this model (nv = {})",
                self.nv()
            )));
        }
        if !(friction.is_finite() && friction >= 0.0) {
            return Err(MjError::InvalidArgument(format!(
                "frictionloss {friction} must be finite and >= 0"
            )));
        }
        // SAFETY: exclusive access (&mut self); dof < nv checked.
        unsafe {
            *self.ptr.as_mut().dof_frictionloss.add(dof) = friction;
        }
        Ok(())
    }

    fn jnt_i32(&self, p: *const i32, j: usize) -> i32 {
        assert!(j < self.njnt(), "joint id out of range");
        // SAFETY: a joint array of njnt entries; j checked.
        unsafe { *p.add(j) }
    }

    // ----- actuators -----

    /// Whether actuator `a` is a plain motor on a joint: joint transmission, no activation
    /// dynamics, fixed gain, no bias (what MJCF `<motor joint=..>` compiles to). Returns the joint id.
    pub fn actuator_motor_joint(&self, a: usize) -> Option<usize> {
        assert!(a < self.nu(), "actuator id out of range");
        let m = self.raw();
        // SAFETY: nu-sized arrays (trnid x2); a checked.
        unsafe {
            let motor = *m.actuator_trntype.add(a) as u32 == sys::mjtTrn__mjTRN_JOINT
                && *m.actuator_dyntype.add(a) as u32 == sys::mjtDyn__mjDYN_NONE
                && *m.actuator_gaintype.add(a) as u32 == sys::mjtGain__mjGAIN_FIXED
                && *m.actuator_biastype.add(a) as u32 == sys::mjtBias__mjBIAS_NONE;
            motor.then(|| *m.actuator_trnid.add(2 * a) as usize)
        }
    }
    /// Control range of actuator `a`, if `ctrllimited`.
    pub fn actuator_ctrlrange(&self, a: usize) -> Option<(f64, f64)> {
        assert!(a < self.nu(), "actuator id out of range");
        let m = self.raw();
        // SAFETY: nu-sized arrays; a checked.
        unsafe {
            if *m.actuator_ctrllimited.add(a) == 0 {
                return None;
            }
            Some((
                *m.actuator_ctrlrange.add(2 * a),
                *m.actuator_ctrlrange.add(2 * a + 1),
            ))
        }
    }
    /// Generalised force per unit control of actuator `a` on its joint: `gainprm[0] * gear[0]`.
    pub fn actuator_effort_per_ctrl(&self, a: usize) -> f64 {
        assert!(a < self.nu(), "actuator id out of range");
        let m = self.raw();
        // SAFETY: gainprm has mjNGAIN per actuator, gear 6; a checked.
        unsafe { *m.actuator_gainprm.add(a * sys::mjNGAIN as usize) * *m.actuator_gear.add(6 * a) }
    }

    // ----- bodies -----

    /// Mass of body `b` (kg).
    pub fn body_mass(&self, b: usize) -> f64 {
        assert!(b < self.nbody(), "body id out of range");
        // SAFETY: nbody entries; b checked.
        unsafe { *self.raw().body_mass.add(b) }
    }
    /// Diagonal inertia of body `b` in its inertial frame (kg·m²).
    pub fn body_inertia(&self, b: usize) -> [f64; 3] {
        assert!(b < self.nbody(), "body id out of range");
        // SAFETY: 3 per body; b checked.
        unsafe {
            let p = self.raw().body_inertia.add(3 * b);
            [*p, *p.add(1), *p.add(2)]
        }
    }
    /// Parent of body `b` (the world's parent is the world).
    pub fn body_parentid(&self, b: usize) -> usize {
        assert!(b < self.nbody(), "body id out of range");
        // SAFETY: nbody entries; b checked.
        unsafe { *self.raw().body_parentid.add(b) as usize }
    }
    /// The body that `b` is welded to (0 = rigidly attached to the world).
    pub fn body_weldid(&self, b: usize) -> usize {
        assert!(b < self.nbody(), "body id out of range");
        // SAFETY: nbody entries; b checked.
        unsafe { *self.raw().body_weldid.add(b) as usize }
    }
    /// Whether body `b` is `ancestor` or lies in its subtree.
    pub fn body_in_subtree(&self, mut b: usize, ancestor: usize) -> bool {
        loop {
            if b == ancestor {
                return true;
            }
            if b == 0 {
                return false;
            }
            b = self.body_parentid(b);
        }
    }

    /// Sets the mass of body `b` (kg) and its diagonal inertia (kg·m²). Needs exclusive access;
    /// to change a shared model, [`Model::try_clone`] it first. The compiled constants that depend
    /// on masses (`mj_setConst`) are recomputed.
    pub fn set_body_mass(&mut self, b: usize, mass: f64, inertia: [f64; 3]) -> Result<(), MjError> {
        if b >= self.nbody() || b == 0 {
            return Err(MjError::InvalidArgument(format!(
                "body id {b} is not a body of this model"
            )));
        }
        if !(mass.is_finite() && mass >= 0.0 && inertia.iter().all(|x| x.is_finite() && *x >= 0.0))
        {
            return Err(MjError::InvalidArgument(format!(
                "mass {mass} / inertia {inertia:?} must be finite and >= 0"
            )));
        }
        // SAFETY: exclusive access (&mut self); indices checked.
        unsafe {
            let m = self.ptr.as_mut();
            *m.body_mass.add(b) = mass;
            for (k, v) in inertia.iter().enumerate() {
                *m.body_inertia.add(3 * b + k) = *v;
            }
        }
        self.set_const()
    }

    /// Sets the armature (reflected rotor inertia, kg·m² or kg) of DoF `dof`, replacing the
    /// compiled value, and recomputes the constants that depend on it (`mj_setConst`). Needs
    /// exclusive access, as [`Model::set_body_mass`].
    pub fn set_dof_armature(&mut self, dof: usize, armature: f64) -> Result<(), MjError> {
        if dof >= self.nv() {
            return Err(MjError::InvalidArgument(format!(
                "dof {dof} is not a degree of freedom of this model (nv = {})",
                self.nv()
            )));
        }
        if !(armature.is_finite() && armature >= 0.0) {
            return Err(MjError::InvalidArgument(format!(
                "armature {armature} must be finite and >= 0"
            )));
        }
        // SAFETY: exclusive access (&mut self); dof < nv checked.
        unsafe {
            *self.ptr.as_mut().dof_armature.add(dof) = armature;
        }
        self.set_const()
    }

    /// The armature of DoF `dof` (kg·m² or kg).
    pub fn dof_armature(&self, dof: usize) -> f64 {
        assert!(dof < self.nv(), "dof {dof} out of range");
        // SAFETY: dof < nv.
        unsafe { *self.raw().dof_armature.add(dof) }
    }

    /// `mj_setConst`: recomputes the compiled constants after a change of masses or armature.
    fn set_const(&mut self) -> Result<(), MjError> {
        // mj_setConst needs a data for its computations.
        let ptr = self.ptr.as_ptr();
        // SAFETY: valid model; the data is freed below even on a MuJoCo error.
        let d = guard("mj_makeData", || unsafe { sys::mj_makeData(ptr) })?;
        if d.is_null() {
            return Err(MjError::Engine {
                call: "mj_makeData",
                message: "out of memory".into(),
            });
        }
        // SAFETY: d is valid for this model.
        let r = guard("mj_setConst", || unsafe { sys::mj_setConst(ptr, d) });
        // SAFETY: d from mj_makeData, freed once.
        unsafe { sys::mj_deleteData(d) };
        r
    }

    /// qpos of keyframe `k` (nq values).
    pub fn key_qpos(&self, k: usize) -> Option<&[f64]> {
        if k >= self.nkey() {
            return None;
        }
        let nq = self.nq();
        // SAFETY: key_qpos has nkey*nq entries; k checked.
        Some(unsafe { std::slice::from_raw_parts(self.raw().key_qpos.add(k * nq), nq) })
    }

    /// The numbers of the model's `<custom><numeric name="..">` element `name`, if present.
    pub fn numeric(&self, name: &str) -> Option<&[f64]> {
        let id = self.id(ObjType::Numeric, name)?;
        let m = self.raw();
        // SAFETY: id < nnumeric (from mj_name2id); numeric_adr/size index into numeric_data.
        unsafe {
            let adr = *m.numeric_adr.add(id) as usize;
            let size = *m.numeric_size.add(id) as usize;
            Some(slice(m.numeric_data.add(adr), size))
        }
    }

    /// Names of the model's `<custom><numeric>` elements, in model order.
    pub fn numeric_names(&self) -> Vec<String> {
        (0..self.raw().nnumeric as usize)
            .filter_map(|i| self.name(ObjType::Numeric, i))
            .collect()
    }

    /// The reference configuration `qpos0` (nq values).
    pub fn qpos0(&self) -> &[f64] {
        // SAFETY: nq entries.
        unsafe { slice(self.raw().qpos0, self.nq()) }
    }
}

/// A slice from a MuJoCo array pointer; empty when `n == 0` (the pointer may be null then).
///
/// # Safety
/// `p` must point to `n` valid elements living as long as `'a`.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> &'a [T] {
    if n == 0 || p.is_null() {
        &[]
    } else {
        std::slice::from_raw_parts(p, n)
    }
}

/// Mutable counterpart of [`slice`].
///
/// # Safety
/// As [`slice`], plus exclusive access.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> &'a mut [T] {
    if n == 0 || p.is_null() {
        &mut []
    } else {
        std::slice::from_raw_parts_mut(p, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ONE_LINK: &str = r#"<mujoco><compiler angle="radian"/><worldbody>
        <body name="link"><joint name="hinge" type="hinge" axis="0 1 0" limited="true" range="-1 2"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
        <body name="tip" pos="0.3 0 0"><inertial pos="0 0 0" mass="0.5" diaginertia="0.001 0.001 0.001"/></body>
        </body></worldbody>
        <actuator><motor name="m" joint="hinge" ctrllimited="true" ctrlrange="-2 3" gear="2"/></actuator>
        <keyframe><key name="home" qpos="0.5"/></keyframe></mujoco>"#;

    #[test]
    fn loads_from_a_string_with_typed_access() {
        let m = Model::from_xml_str(ONE_LINK).unwrap();
        assert_eq!(
            (m.nq(), m.nv(), m.nu(), m.nbody(), m.njnt()),
            (1, 1, 1, 3, 1)
        );
        let j = m.require_id(ObjType::Joint, "hinge").unwrap();
        assert_eq!(m.jnt_type(j), JointType::Hinge);
        assert_eq!(m.jnt_range(j), Some((-1.0, 2.0)));
        assert_eq!(m.actuator_motor_joint(0), Some(j));
        assert_eq!(m.actuator_ctrlrange(0), Some((-2.0, 3.0)));
        assert_eq!(m.actuator_effort_per_ctrl(0), 2.0);
        assert_eq!(m.key_qpos(0), Some(&[0.5][..]));
        assert_eq!(m.key_qpos(1), None);
        assert_eq!(m.name_or_id(ObjType::Body, 0), "world");
        let tip = m.require_id(ObjType::Body, "tip").unwrap();
        assert!(m.body_in_subtree(tip, 1) && !m.body_in_subtree(1, tip));
    }

    #[test]
    fn text_compiled_at_a_path_ignores_the_file_there_but_finds_its_includes() {
        let dir = tempfile::tempdir().unwrap();
        // The file on disk says one thing (two actuators, an include that does not exist) ...
        let main = dir.path().join("arm.xml");
        std::fs::write(&main, "<mujoco><include file=\"gone.xml\"/></mujoco>").unwrap();
        // ... the text read earlier another: its include beside the path is found on disk.
        std::fs::write(
            dir.path().join("part.xml"),
            "<mujoco><option timestep=\"0.004\"/></mujoco>",
        )
        .unwrap();
        let text = ONE_LINK.replacen("<mujoco>", "<mujoco><include file=\"part.xml\"/>", 1);
        let m = Model::from_xml_at(&text, &main).unwrap();
        assert_eq!((m.nu(), m.timestep()), (1, 0.004));
        // A message names the path, not a VFS name.
        let e = Model::from_xml_at("<mujoco><bogus/></mujoco>", &main)
            .unwrap_err()
            .to_string();
        assert!(e.contains("arm.xml"), "{e}");
    }

    #[test]
    fn a_clone_with_another_mass_leaves_the_original() {
        let m = Model::from_xml_str(ONE_LINK).unwrap();
        let tip = m.require_id(ObjType::Body, "tip").unwrap();
        let mut c = m.try_clone().unwrap();
        c.set_body_mass(tip, 1.5, [0.002; 3]).unwrap();
        assert_eq!(c.body_mass(tip), 1.5);
        assert_eq!(c.body_inertia(tip), [0.002; 3]);
        assert_eq!(m.body_mass(tip), 0.5);
        assert!(
            c.set_body_mass(0, 1.0, [0.0; 3]).is_err(),
            "the world has no mass to set"
        );
        assert!(c.set_body_mass(tip, -1.0, [0.0; 3]).is_err());
    }

    #[test]
    fn a_bad_string_fails_with_mujocos_message() {
        let e = Model::from_xml_str("<mujoco><worldbody><body></mujoco>").unwrap_err();
        assert!(matches!(e, MjError::Load { .. }), "{e:?}");
        let e = Model::from_xml_str("").unwrap_err();
        assert!(matches!(e, MjError::Load { .. }), "{e:?}");
    }
}
