//! What a figure says about the run it draws: each joint's kind (so axes carry rad or m, N m or
//! N), the seed, and the reaching tolerance of the spec. Read from the run directory
//! (`provenance.toml`'s MJCF input, `spec.resolved.toml`) when it is there; a bare directory of
//! CSVs gets the generic units ("rad or m") and the default tolerance.

use std::collections::BTreeMap;
use std::path::Path;

use crate::env::JointKind;
use crate::mujoco::{JointType, Model, ObjType};

/// The reaching tolerance when the run names none (`targets.tolerance`'s default, rad).
const DEFAULT_TOLERANCE: f64 = 0.05;
/// The same for slide joints (`targets.tolerance_m`'s default, m).
const DEFAULT_TOLERANCE_M: f64 = 0.02;

#[derive(Debug, Clone, Default)]
pub(super) struct RunInfo {
    /// Kinds of the model's hinge and slide joints, by name.
    kinds: BTreeMap<String, JointKind>,
    /// The seed whose CSVs are drawn (from the `seed-<n>` directory name).
    pub(super) seed: Option<u64>,
    /// `params.targets.tolerance` of the run's resolved spec.
    tolerance: Option<f64>,
    /// `params.targets.tolerance_m`.
    tolerance_m: Option<f64>,
}

impl RunInfo {
    /// What `data` (a seed directory, or a directory of CSVs) and its parent say about the run.
    pub(super) fn read(data: &Path) -> RunInfo {
        let seed = data
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_prefix("seed-"))
            .and_then(|n| n.parse().ok());
        let toml_of = |name: &str| {
            [Some(data), data.parent()]
                .into_iter()
                .flatten()
                .map(|d| d.join(name))
                .find(|p| p.is_file())
                .and_then(|p| std::fs::read_to_string(p).ok())
                .and_then(|s| s.parse::<toml::Table>().ok())
        };
        let spec = toml_of("spec.resolved.toml");
        let target_setting = |key: &str| {
            spec.as_ref()?
                .get("params")?
                .get("targets")?
                .get(key)?
                .as_float()
        };
        let (tolerance, tolerance_m) = (target_setting("tolerance"), target_setting("tolerance_m"));
        let mut kinds = BTreeMap::new();
        let inputs = toml_of("provenance.toml")
            .and_then(|t| t.get("inputs").and_then(|i| i.as_array()).cloned())
            .unwrap_or_default();
        let models = inputs
            .iter()
            .filter_map(|i| i.get("path")?.as_str())
            .filter(|p| p.ends_with(".xml"));
        for path in models {
            // A model that moved or no longer loads leaves the units generic.
            let Ok(m) = Model::from_file(path) else {
                continue;
            };
            for j in 0..m.njnt() {
                let kind = match m.jnt_type(j) {
                    JointType::Hinge => JointKind::Hinge,
                    JointType::Slide => JointKind::Slide,
                    _ => continue,
                };
                kinds.insert(m.name_or_id(ObjType::Joint, j), kind);
            }
        }
        RunInfo {
            kinds,
            seed,
            tolerance,
            tolerance_m,
        }
    }

    /// A run whose joints are of the given kinds (for tests and bare CSV directories).
    #[cfg(test)]
    pub(super) fn with_kinds(kinds: &[(&str, JointKind)]) -> RunInfo {
        RunInfo {
            kinds: kinds.iter().map(|(n, k)| (n.to_string(), *k)).collect(),
            ..RunInfo::default()
        }
    }

    /// The kinds of `joints` if every one is known.
    fn kinds_of<'a>(&self, joints: impl IntoIterator<Item = &'a String>) -> Option<Vec<JointKind>> {
        joints
            .into_iter()
            .map(|j| self.kinds.get(j).copied())
            .collect()
    }

    /// The unit of a position axis shared by `joints`: rad, m, or "rad or m" when they mix kinds
    /// or a kind is unknown.
    pub(super) fn position_unit<'a>(
        &self,
        joints: impl IntoIterator<Item = &'a String>,
    ) -> &'static str {
        self.unit(joints, ["rad", "m", "rad or m"])
    }

    /// The unit of a velocity axis shared by `joints`.
    pub(super) fn velocity_unit<'a>(
        &self,
        joints: impl IntoIterator<Item = &'a String>,
    ) -> &'static str {
        self.unit(joints, ["rad/s", "m/s", "rad/s or m/s"])
    }

    /// The unit of an effort axis shared by `joints`.
    pub(super) fn effort_unit<'a>(
        &self,
        joints: impl IntoIterator<Item = &'a String>,
    ) -> &'static str {
        self.unit(joints, ["N m", "N", "N m or N"])
    }

    fn unit<'a>(
        &self,
        joints: impl IntoIterator<Item = &'a String>,
        [hinge, slide, either]: [&'static str; 3],
    ) -> &'static str {
        match self.kinds_of(joints) {
            Some(k) if !k.is_empty() && k.iter().all(|k| *k == JointKind::Hinge) => hinge,
            Some(k) if !k.is_empty() && k.iter().all(|k| *k == JointKind::Slide) => slide,
            _ => either,
        }
    }

    /// The reaching tolerance of `joint` in the run's spec and its unit: `targets.tolerance`
    /// (rad) for a hinge or a joint of unknown kind, `targets.tolerance_m` (m) for a slide.
    pub(super) fn tolerance(&self, joint: &str) -> (f64, &'static str) {
        match self.kinds.get(joint) {
            Some(JointKind::Slide) => (self.tolerance_m.unwrap_or(DEFAULT_TOLERANCE_M), "m"),
            _ => (self.tolerance.unwrap_or(DEFAULT_TOLERANCE), "rad"),
        }
    }

    /// " (seed N)" when the seed is known, else "".
    pub(super) fn seed_note(&self) -> String {
        self.seed
            .map(|s| format!(" (seed {s})"))
            .unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_follow_the_joint_kinds() {
        let r = RunInfo::with_kinds(&[
            ("a", JointKind::Hinge),
            ("b", JointKind::Hinge),
            ("s", JointKind::Slide),
        ]);
        let n = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(r.position_unit(&n(&["a", "b"])), "rad");
        assert_eq!(r.position_unit(&n(&["s"])), "m");
        assert_eq!(r.effort_unit(&n(&["a"])), "N m");
        assert_eq!(r.effort_unit(&n(&["s"])), "N");
        assert_eq!(r.velocity_unit(&n(&["a", "s"])), "rad/s or m/s");
        assert_eq!(r.position_unit(&n(&["unknown"])), "rad or m");
        assert_eq!(r.tolerance("a"), (0.05, "rad"));
        assert_eq!(r.tolerance("s"), (0.02, "m"));
    }
}
