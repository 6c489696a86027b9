//! [`MjError`], the error and warning handlers, and the `catch_unwind` guard.

use std::any::Any;
use std::cell::RefCell;
use std::ffi::{c_char, CStr};
use std::panic::{self, AssertUnwindSafe};
use std::sync::OnceLock;

use super::sys;

/// Errors of the MuJoCo wrapper.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MjError {
    /// MuJoCo could not load or compile a model; `message` is MuJoCo's own message.
    #[error("cannot load MJCF {source_name}: {message}")]
    Load {
        /// The file path, or `<string>` for a model given as text.
        source_name: String,
        /// MuJoCo's error message, on one line.
        message: String,
    },
    /// The model file does not exist or cannot be read.
    #[error("cannot read MJCF {path}: {reason}")]
    Io {
        /// The path given.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// The run-time `libmujoco` is not the version the crate was built against.
    #[error(
        "libmujoco version mismatch: built against headers {header}, loaded library {library}; \
         install the matching libmujoco-dev (2.2.2) and rebuild (`cargo clean && cargo build --release`)"
    )]
    Version {
        /// `mjVERSION_HEADER` of the headers used at build time.
        header: i32,
        /// `mj_version()` of the library loaded at run time.
        library: i32,
    },
    /// MuJoCo raised an error (`mju_error`) inside a call; the call was abandoned, the process lives,
    /// and the `mjData` involved was reset.
    #[error("MuJoCo error in {call}: {message} (the simulation state was reset)")]
    Engine {
        /// The wrapper call during which MuJoCo failed (e.g. `mj_step`).
        call: &'static str,
        /// MuJoCo's message.
        message: String,
    },
    /// The simulation became invalid: MuJoCo raised the named warnings during a step (for bad
    /// `qpos`/`qvel`/`qacc` it silently resets the state, which this reports instead).
    #[error(
        "simulation fault at t = {time:.4} s: {} (the state is no longer valid; reset it, and \
         check the model's timestep, gains and the actions)",
        warnings.join(", ")
    )]
    Physics {
        /// Names and MuJoCo's messages of the warnings raised (e.g. `mjWARN_BADQACC: ...`).
        warnings: Vec<String>,
        /// Simulated time at the start of the failing step.
        time: f64,
    },
    /// A named object was not found in the model.
    #[error("no {kind} named '{name}' in the model")]
    NotFound {
        /// Object kind (body, joint, actuator, ...).
        kind: &'static str,
        /// The name looked up.
        name: String,
    },
    /// A call was given an argument it cannot use (wrong length, id out of range, ...).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
}

/// The payload of the panic raised by [`error_handler`]; private so no other panic is mistaken for
/// it. Outside a [`guard`] (a bug: an unguarded MuJoCo call) the panic is reported as usual.
struct MjPanic(String);

thread_local! {
    /// Messages passed to the warning handler on this thread since the last [`take_warnings`].
    static WARNINGS: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
    /// How many [`guard`]s are active on this thread (the panic hook stays quiet only inside one).
    static GUARD_DEPTH: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

fn cstr_lossy(msg: *const c_char) -> String {
    if msg.is_null() {
        return String::new();
    }
    // SAFETY: MuJoCo passes a NUL-terminated buffer valid for the duration of the call.
    unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .trim()
        .to_string()
}

/// `mju_user_error`: must not return; unwinds to the wrapper's `catch_unwind`.
extern "C-unwind" fn error_handler(msg: *const c_char) {
    let m = cstr_lossy(msg);
    panic::panic_any(MjPanic(m));
}

/// `mju_user_warning`: records the message for the current thread and returns.
extern "C-unwind" fn warning_handler(msg: *const c_char) {
    let m = cstr_lossy(msg);
    WARNINGS.with(|w| {
        let mut w = w.borrow_mut();
        if w.len() < 64 {
            w.push(m);
        }
    });
}

/// Takes the warnings recorded on this thread.
pub(crate) fn take_warnings() -> Vec<String> {
    WARNINGS.with(|w| std::mem::take(&mut *w.borrow_mut()))
}

static INIT: OnceLock<Result<(), MjError>> = OnceLock::new();

pub(crate) fn init() -> Result<(), MjError> {
    INIT.get_or_init(|| {
        // Silence the default panic message for our private payload only; every other panic
        // goes to the previous hook unchanged.
        let prev = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            let ours = info.payload().downcast_ref::<MjPanic>().is_some();
            if !(ours && GUARD_DEPTH.with(|d| d.get()) > 0) {
                prev(info);
            }
        }));
        // SAFETY: the handlers are plain function pointers written once, before any other
        // MuJoCo call of this process (OnceLock), so no MuJoCo thread can read them concurrently.
        unsafe {
            sys::mju_user_error = Some(error_handler);
            sys::mju_user_warning = Some(warning_handler);
        }
        // SAFETY: no preconditions.
        let library = unsafe { sys::mj_version() };
        let header = sys::mjVERSION_HEADER as i32;
        if library != header {
            return Err(MjError::Version { header, library });
        }
        Ok(())
    })
    .clone()
}

/// Runs `f`, turning a MuJoCo error raised inside it into [`MjError::Engine`]. Any other panic is
/// resumed unchanged. The caller must reset the `mjData` involved after an `Err`.
pub(crate) fn guard<R>(call: &'static str, f: impl FnOnce() -> R) -> Result<R, MjError> {
    GUARD_DEPTH.with(|d| d.set(d.get() + 1));
    let r = panic::catch_unwind(AssertUnwindSafe(f));
    GUARD_DEPTH.with(|d| d.set(d.get() - 1));
    match r {
        Ok(r) => Ok(r),
        Err(payload) => Err(engine_error(call, payload)),
    }
}

fn engine_error(call: &'static str, payload: Box<dyn Any + Send>) -> MjError {
    match payload.downcast::<MjPanic>() {
        Ok(p) => MjError::Engine { call, message: p.0 },
        Err(other) => panic::resume_unwind(other),
    }
}

/// MuJoCo's name for warning index `i` (`mjtWarning`).
pub fn warning_name(i: usize) -> &'static str {
    match i as u32 {
        sys::mjtWarning__mjWARN_INERTIA => "mjWARN_INERTIA (inertia matrix too close to singular)",
        sys::mjtWarning__mjWARN_CONTACTFULL => "mjWARN_CONTACTFULL (too many contacts)",
        sys::mjtWarning__mjWARN_CNSTRFULL => "mjWARN_CNSTRFULL (too many constraints)",
        sys::mjtWarning__mjWARN_VGEOMFULL => "mjWARN_VGEOMFULL (too many visual geoms)",
        sys::mjtWarning__mjWARN_BADQPOS => "mjWARN_BADQPOS (bad qpos: NaN/Inf or huge)",
        sys::mjtWarning__mjWARN_BADQVEL => "mjWARN_BADQVEL (bad qvel: NaN/Inf or huge)",
        sys::mjtWarning__mjWARN_BADQACC => "mjWARN_BADQACC (bad qacc: NaN/Inf or huge)",
        sys::mjtWarning__mjWARN_BADCTRL => "mjWARN_BADCTRL (bad ctrl: NaN/Inf or huge)",
        _ => "unknown MuJoCo warning",
    }
}

/// Turns MuJoCo's multi-line message into one line.
pub(crate) fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_joins_mujocos_lines() {
        assert_eq!(
            one_line("XML Error: bad\n\nElement 'joint', line 5\n"),
            "XML Error: bad; Element 'joint', line 5"
        );
    }

    #[test]
    fn guard_passes_other_panics_through() {
        init().unwrap();
        let r = panic::catch_unwind(|| guard("test", || panic!("not MuJoCo")));
        let payload = r.unwrap_err();
        assert_eq!(payload.downcast_ref::<&str>(), Some(&"not MuJoCo"));
        assert_eq!(guard("test", || 3).unwrap(), 3);
    }

    #[test]
    fn guard_turns_the_handler_panic_into_an_engine_error() {
        init().unwrap();
        let msg = CString::new("boom").unwrap();
        let e = guard("test", || error_handler(msg.as_ptr())).unwrap_err();
        assert_eq!(
            e,
            MjError::Engine {
                call: "test",
                message: "boom".into()
            }
        );
    }

    #[test]
    fn real_mju_error_is_caught() {
        init().unwrap();
        let msg = CString::new("raised from a test").unwrap();
        // SAFETY: mju_error takes a NUL-terminated message; our handler unwinds out of it.
        let e = guard("mju_error", || unsafe { sys::mju_error(msg.as_ptr()) }).unwrap_err();
        assert!(e.to_string().contains("raised from a test"), "{e}");
    }

    #[test]
    fn warnings_are_recorded_per_thread() {
        init().unwrap();
        let _ = take_warnings();
        let msg = CString::new("careful").unwrap();
        // SAFETY: NUL-terminated message; our handler returns.
        unsafe { sys::mju_warning(msg.as_ptr()) };
        assert_eq!(take_warnings(), vec!["careful".to_string()]);
        assert!(take_warnings().is_empty());
        assert!(!std::path::Path::new("MUJOCO_LOG.TXT").exists());
    }

    #[test]
    fn every_warning_has_a_name() {
        for i in 0..sys::mjtWarning__mjNWARNING as usize {
            assert!(warning_name(i).starts_with("mjWARN_"));
        }
    }

    use std::ffi::CString;
}
