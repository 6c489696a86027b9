//! Controlling a subset of the motor-driven joints ([`super::ArmConfig::joints`]): the motor-driven
//! joints left out are locked at their home pose by joint equality constraints
//! (`<equality><joint joint1=".." polycoef="q0 0 0 0 0"/>`) added to the MJCF before it is
//! compiled, so MuJoCo's constraint solver holds them (with the reaction forces a real lock has)
//! instead of the environment overwriting the state.

use std::path::Path;

use super::EnvError;
use crate::mujoco::{Model, ObjType};

/// The joints to lock: motor-driven joints of `model` not in `keep`. Errors name unknown joints and
/// list the valid ones.
pub(crate) fn joints_to_lock(
    model: &Model,
    keep: &[String],
    motor_joints: &[String],
) -> Result<Vec<String>, EnvError> {
    for k in keep {
        if !motor_joints.iter().any(|m| m == k) {
            return Err(EnvError::Config {
                key: "joints",
                reason: format!(
                    "'{k}' is not a motor-driven joint of the model; valid joints: {}",
                    motor_joints.join(", ")
                ),
            });
        }
    }
    let _ = model;
    Ok(motor_joints
        .iter()
        .filter(|m| !keep.contains(m))
        .cloned()
        .collect())
}

/// The MJCF text with equality constraints locking `joints` at `values` (one per joint).
pub(crate) fn inject_locks(
    xml: &str,
    joints: &[String],
    values: &[f64],
) -> Result<String, EnvError> {
    let Some(end) = xml.rfind("</mujoco>") else {
        return Err(EnvError::Config {
            key: "joints",
            reason:
                "the MJCF has no closing </mujoco> tag, so the joints left out cannot be locked"
                    .into(),
        });
    };
    let mut block = String::from("\n  <equality>\n");
    for (j, v) in joints.iter().zip(values) {
        // Rust's `{:e}` round-trips an f64 exactly.
        block.push_str(&format!(
            "    <joint name=\"sensorimotor_lock_{j}\" joint1=\"{j}\" polycoef=\"{v:e} 0 0 0 0\"/>\n"
        ));
    }
    block.push_str("  </equality>\n");
    let mut out = String::with_capacity(xml.len() + block.len());
    out.push_str(&xml[..end]);
    out.push_str(&block);
    out.push_str(&xml[end..]);
    Ok(out)
}

/// Loads `xml` as if it were the file `original` (so relative includes and assets resolve): the
/// text goes to a uniquely named hidden file beside the original, which is removed after loading.
pub(crate) fn load_beside(original: &Path, xml: &str) -> Result<Model, EnvError> {
    let dir = original
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let stem = original
        .file_name()
        .and_then(|s| s.to_str())
        .unwrap_or("model.xml");
    for attempt in 0u32..100 {
        let p = dir.join(format!(
            ".{stem}.locked.{}.{attempt}.xml",
            std::process::id()
        ));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&p)
        {
            Ok(mut f) => {
                use std::io::Write;
                let written = f.write_all(xml.as_bytes());
                drop(f);
                let loaded = written
                    .map_err(|e| EnvError::Config {
                        key: "joints",
                        reason: format!(
                            "cannot write the locked model beside {}: {e}",
                            original.display()
                        ),
                    })
                    .and_then(|_| Model::from_file(&p).map_err(EnvError::from));
                let _ = std::fs::remove_file(&p);
                return loaded;
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(_) => break,
        }
    }
    // A read-only model directory: load from memory (relative assets then do not resolve).
    Ok(Model::from_xml_str(xml)?)
}

/// Names of the joints driven by motor actuators, in actuator order.
pub(crate) fn motor_joint_names(model: &Model) -> Vec<String> {
    (0..model.nu())
        .filter_map(|a| model.actuator_motor_joint(a))
        .map(|j| model.name_or_id(ObjType::Joint, j))
        .collect()
}
