//! Named sets of defaults (`--profile`): `ours` (the crate's defaults) and `paper`, which switches
//! every setting where this crate's default differs from the paper's method back to the paper's
//! choice (the README's "Where we differ from the paper" table, row for row).
//!
//! A profile sits between a spec's `[params]` and the command line's `--set`: study defaults <
//! spec file < profile < `--set`. So a spec that keeps one of our choices on purpose (the planning
//! specs' greedy starts) gets the paper's under `--profile paper`, and a `--set` still wins. Each
//! setting applies where the study has the key (the optimisation study has no planner, for one):
//! a profile names a method, not a change to one study. It travels in the run's overrides as one
//! entry, `@profile=<name>` ([`PROFILE_PREFIX`]), so provenance records it as given and every
//! consumer of the overrides (runs, checks, sweep cells) resolves it the same way.

use std::fmt;
use std::str::FromStr;

use super::{ExperimentError, Result};

/// How a profile travels in a list of `--set` overrides: `@profile=paper`.
pub const PROFILE_PREFIX: &str = "@profile=";

/// A named set of defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Profile {
    /// The crate's defaults (nothing changes).
    #[default]
    Ours,
    /// The paper's method wherever our default differs.
    Paper,
}

impl Profile {
    /// Every profile, in the order of the docs.
    pub const ALL: [Profile; 2] = [Profile::Ours, Profile::Paper];

    /// The name used on the command line and in provenance.
    pub fn as_str(self) -> &'static str {
        match self {
            Profile::Ours => "ours",
            Profile::Paper => "paper",
        }
    }

    /// The settings the profile applies, as `(key relative to [params], TOML value)`.
    pub fn settings(self) -> &'static [(&'static str, &'static str)] {
        match self {
            Profile::Ours => &[],
            // The paper's choices, one per row of the README's "Where we differ" table.
            Profile::Paper => &[
                ("arm.env.babble_draw", "\"uniform\""),
                ("arm.env.babble_center", "\"zero\""),
                ("arm.env.babble_lookahead", "\"stop\""),
                ("agent.select.cost", "\"mean\""),
                ("agent.planner.select.cost", "\"mean\""),
                ("agent.select.extra_starts", "[]"),
                ("agent.planner.select.extra_starts", "[]"),
                ("agent.model.replace", "\"nearest\""),
                ("agent.model.retest_on_change", "0"),
                ("baselines.true_model_gradient", "\"exact\""),
            ],
        }
    }

    /// The override entry that carries the profile (none for [`Profile::Ours`]).
    pub fn overrides(self) -> Vec<String> {
        match self {
            Profile::Ours => Vec::new(),
            p => vec![format!("{PROFILE_PREFIX}{}", p.as_str())],
        }
    }

    /// Whether an override entry is a profile's rather than a `--set`.
    pub fn is_profile_entry(arg: &str) -> bool {
        arg.starts_with(PROFILE_PREFIX)
    }

    /// Applies the profile's settings to resolved `params`, each where its key exists and is not
    /// at or below one of the `inert` keys (a part of the study that does not run).
    pub fn apply(self, params: &mut toml::Table, inert: &[String]) -> Result<()> {
        let is_inert = |key: &str| {
            inert.iter().any(|i| {
                key.strip_prefix(i.as_str())
                    .is_some_and(|rest| rest.is_empty() || rest.starts_with('.'))
            })
        };
        for (key, value) in self.settings() {
            if super::overrides::has_path(params, key) && !is_inert(key) {
                let value = super::overrides::parse_value(value);
                super::overrides::set_path(params, key, value)?;
            }
        }
        Ok(())
    }
}

impl fmt::Display for Profile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Profile {
    type Err = ExperimentError;

    fn from_str(s: &str) -> Result<Profile> {
        Profile::ALL
            .into_iter()
            .find(|p| p.as_str() == s)
            .ok_or_else(|| ExperimentError::UnknownProfile {
                name: s.to_string(),
                known: Profile::ALL.map(|p| format!("`{p}`")).join(", "),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(s: &str) -> toml::Table {
        s.parse().unwrap()
    }

    #[test]
    fn the_paper_profile_sets_the_papers_choices_where_the_study_has_the_key() {
        let mut p = table(
            "[agent.select]\ncost = \"expected\"\nextra_starts = [\"zero\"]\n[agent.model]\nreplace = \"interfering\"\nretest_on_change = 10\n",
        );
        Profile::Paper
            .apply(&mut p, &["agent.model.replace".into()])
            .unwrap();
        assert_eq!(p["agent"]["select"]["cost"].as_str(), Some("mean"));
        assert_eq!(
            p["agent"]["select"]["extra_starts"]
                .as_array()
                .map(Vec::len),
            Some(0)
        );
        // An inert key (a part the study does not run) keeps its value.
        assert_eq!(p["agent"]["model"]["replace"].as_str(), Some("interfering"));
        assert_eq!(
            p["agent"]["model"]["retest_on_change"].as_integer(),
            Some(0)
        );
        // No planner, no arm in this study: nothing is added.
        assert!(p["agent"].get("planner").is_none());
        assert!(p.get("arm").is_none());
    }

    #[test]
    fn ours_changes_nothing_and_names_parse_both_ways() {
        let before = table("[agent.select]\ncost = \"expected\"\n");
        let mut p = before.clone();
        Profile::Ours.apply(&mut p, &[]).unwrap();
        assert_eq!(p, before);
        assert!(Profile::Ours.overrides().is_empty());
        for profile in Profile::ALL {
            assert_eq!(profile.as_str().parse::<Profile>().unwrap(), profile);
        }
        let e = "papers".parse::<Profile>().unwrap_err().to_string();
        assert!(e.contains("`ours`, `paper`"), "{e}");
    }
}
