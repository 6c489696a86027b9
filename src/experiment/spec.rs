//! Experiment specs (`experiments/<name>.toml`): the file as a serde type (unknown keys and
//! wrong types are errors that name the key), the checks serde cannot make (names, seeds,
//! thresholds, tolerances), and finding spec files. The precedence defaults < file < `--set`
//! is [`super::overrides`]. The format is documented in `docs/FORMATS.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::claims::ClaimSpec;
use super::{ExperimentError, Result};

/// Minimum number of seeds a spec file must list: claims must hold across seeds, not on one lucky
/// seed. `--seed N` still runs a single seed.
pub const MIN_SEEDS: usize = 5;

/// The seeds a spec gets when it lists none.
pub const DEFAULT_SEEDS: [u64; MIN_SEEDS] = [0, 1, 2, 3, 4];

/// A metric's tolerance for `check`: `|now - baseline| <= abs + rel * |baseline|`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerance {
    /// Absolute part (metric units).
    pub abs: f64,
    /// Relative part (fraction of the baseline's magnitude).
    pub rel: f64,
    /// Do not compare this metric at all (e.g. wall-clock timings on a shared machine).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub skip: bool,
}

impl Tolerance {
    /// Whether `now` is within tolerance of `baseline`. NaN equals NaN; ±inf equals itself.
    pub fn accepts(&self, baseline: f64, now: f64) -> bool {
        if self.skip {
            return true;
        }
        if baseline.is_nan() || now.is_nan() {
            return baseline.is_nan() && now.is_nan();
        }
        if baseline.is_infinite() || now.is_infinite() {
            return baseline == now;
        }
        (now - baseline).abs() <= self.abs + self.rel * baseline.abs()
    }
}

/// The spec's `[check]` table: the default tolerance and per-metric ones.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckSpec {
    /// Default tolerance (default: `abs = 1e-9`, `rel = 1e-6`: a deterministic study reproduces
    /// its metrics up to libm differences; wall-clock metrics need their own entry).
    pub default: Tolerance,
    /// Per-metric tolerances (`[check.tolerance.<metric>]`); omitted fields take the default's.
    pub tolerance: BTreeMap<String, Tolerance>,
}

impl Default for CheckSpec {
    fn default() -> Self {
        CheckSpec {
            default: Tolerance {
                abs: 1e-9,
                rel: 1e-6,
                skip: false,
            },
            tolerance: BTreeMap::new(),
        }
    }
}

impl CheckSpec {
    /// The tolerance for one metric.
    pub fn for_metric(&self, metric: &str) -> Tolerance {
        self.tolerance.get(metric).copied().unwrap_or(self.default)
    }
}

/// A parsed spec file.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// Experiment name (`[A-Za-z0-9_-]+`); the run directory is `DIR/<name>/`.
    pub name: String,
    /// One line on what the experiment shows.
    pub description: String,
    /// The study to run (a name in the [`super::Registry`]); default: `name`.
    pub study: String,
    /// Seeds to run (at least [`MIN_SEEDS`]; default [`DEFAULT_SEEDS`]).
    pub seeds: Vec<u64>,
    /// The spec's `[params]` table, as written (merged over the study's defaults by
    /// [`Spec::resolve`]).
    pub params: toml::Table,
    /// `[claims.<ID>]`, by id.
    pub claims: BTreeMap<String, ClaimSpec>,
    /// `[check]`.
    pub check: CheckSpec,
    /// `no_claims = true`: the spec measures without claims on purpose. Without it, `run`
    /// refuses a spec that declares no claims (it would pass on nothing).
    pub no_claims: bool,
    /// The file this spec was read from (None for a string).
    pub source: Option<PathBuf>,
}

/// A spec with its `[params]` resolved (defaults < file < `--set`).
#[derive(Debug, Clone)]
pub struct ResolvedSpec {
    /// The spec; `spec.params` is the resolved table.
    pub spec: Spec,
    /// The `--set` arguments applied, as given (for provenance).
    pub overrides: Vec<String>,
}

// ---------------------------------------------------------------- the file, as serde sees it

/// A spec file as written: every key optional that has a default.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    name: String,
    description: String,
    study: Option<String>,
    seeds: Option<Vec<u64>>,
    #[serde(default)]
    params: toml::Table,
    #[serde(default)]
    claims: BTreeMap<String, ClaimSpec>,
    #[serde(default)]
    check: CheckFile,
    #[serde(default)]
    no_claims: bool,
}

/// `[check]` as written: `abs`, `rel` and per-metric tables whose omitted fields take the
/// default's.
#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CheckFile {
    abs: Option<f64>,
    rel: Option<f64>,
    #[serde(default)]
    tolerance: BTreeMap<String, ToleranceFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ToleranceFile {
    abs: Option<f64>,
    rel: Option<f64>,
    skip: Option<bool>,
}

/// A spec as written back (`spec.resolved.toml`): every key explicit.
#[derive(Serialize)]
struct SpecOut<'a> {
    name: &'a str,
    description: &'a str,
    study: &'a str,
    seeds: &'a [u64],
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    no_claims: bool,
    params: &'a toml::Table,
    claims: &'a BTreeMap<String, ClaimSpec>,
    check: CheckOut<'a>,
}

#[derive(Serialize)]
struct CheckOut<'a> {
    abs: f64,
    rel: f64,
    tolerance: &'a BTreeMap<String, Tolerance>,
}

fn origin_of(source: &Option<PathBuf>) -> String {
    match source {
        Some(p) => p.display().to_string(),
        None => "spec".to_string(),
    }
}

fn invalid(origin: &str, key: impl Into<String>, reason: impl Into<String>) -> ExperimentError {
    ExperimentError::InvalidKey {
        origin: origin.to_string(),
        key: key.into(),
        reason: reason.into(),
    }
}

fn is_valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

fn tolerance(origin: &str, key: &str, t: &ToleranceFile, base: Tolerance) -> Result<Tolerance> {
    let mut out = base;
    for (k, v, slot) in [("abs", t.abs, &mut out.abs), ("rel", t.rel, &mut out.rel)] {
        if let Some(x) = v {
            if !(x >= 0.0 && x.is_finite()) {
                return Err(invalid(
                    origin,
                    format!("{key}.{k}"),
                    "must be a finite number >= 0",
                ));
            }
            *slot = x;
        }
    }
    if let Some(skip) = t.skip {
        out.skip = skip;
    }
    Ok(out)
}

impl SpecFile {
    /// The checks serde cannot make, and the defaults.
    fn into_spec(self, origin: &str, source: Option<PathBuf>) -> Result<Spec> {
        if !is_valid_name(&self.name) {
            return Err(invalid(
                origin,
                "name",
                format!(
                    "`{}` is not a valid name: use letters, digits, `_` and `-`",
                    self.name
                ),
            ));
        }
        let seeds = match self.seeds {
            None => DEFAULT_SEEDS.to_vec(),
            Some(seeds) => {
                let mut sorted = seeds.clone();
                sorted.sort_unstable();
                sorted.dedup();
                if sorted.len() != seeds.len() {
                    return Err(invalid(origin, "seeds", "lists a seed twice"));
                }
                if seeds.len() > crate::util::limits::MAX_SEEDS {
                    return Err(invalid(
                        origin,
                        "seeds",
                        format!(
                            "lists {} seeds, above MAX_SEEDS = {}: each seed is a whole run of the study (see docs/FORMATS.md, Bounds)",
                            seeds.len(),
                            crate::util::limits::MAX_SEEDS
                        ),
                    ));
                }
                if seeds.len() < MIN_SEEDS {
                    return Err(invalid(
                        origin,
                        "seeds",
                        format!(
                            "lists {} seed(s); list at least {MIN_SEEDS}: claims must hold across seeds (use `--seed N` for a single run)",
                            seeds.len()
                        ),
                    ));
                }
                seeds
            }
        };
        for (id, c) in &self.claims {
            if !c.threshold.is_finite() {
                return Err(invalid(
                    origin,
                    format!("claims.{id}.threshold"),
                    "must be finite",
                ));
            }
        }
        let mut check = CheckSpec::default();
        let top = ToleranceFile {
            abs: self.check.abs,
            rel: self.check.rel,
            skip: None,
        };
        check.default = tolerance(origin, "check", &top, check.default)?;
        for (metric, t) in &self.check.tolerance {
            let key = format!("check.tolerance.{metric}");
            let tol = tolerance(origin, &key, t, check.default)?;
            check.tolerance.insert(metric.clone(), tol);
        }
        Ok(Spec {
            study: self.study.unwrap_or_else(|| self.name.clone()),
            name: self.name,
            description: self.description,
            seeds,
            params: self.params,
            claims: self.claims,
            check,
            no_claims: self.no_claims,
            source,
        })
    }
}

impl Spec {
    /// Parses a spec from TOML text. `source` is the file it came from (used in error messages;
    /// None for a string).
    ///
    /// ```
    /// # use sensorimotor::experiment::Spec;
    /// let spec = Spec::from_toml_str(r#"
    ///     name = "demo"
    ///     description = "a demo"
    ///     [params]
    ///     starts = 3
    ///     [claims.C4]
    ///     description = "Rprop finds the minimum"
    ///     threshold = 0.01
    ///     comparison = "<="
    /// "#, None).unwrap();
    /// assert_eq!(spec.study, "demo");
    /// assert_eq!(spec.seeds, vec![0, 1, 2, 3, 4]);
    /// assert!(Spec::from_toml_str("name = \"x\"\ndescription = \"\"\nsede = [1]", None).is_err());
    /// ```
    pub fn from_toml_str(text: &str, source: Option<PathBuf>) -> Result<Spec> {
        let origin = origin_of(&source);
        let table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| ExperimentError::Toml {
                    origin: origin.clone(),
                    message: e.message().to_string(),
                })?;
        let file: SpecFile =
            serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
                ExperimentError::SpecSchema {
                    origin: origin.clone(),
                    key: e.path().to_string(),
                    source: super::TomlError(Box::new(e.into_inner())),
                }
            })?;
        file.into_spec(&origin, source)
    }

    /// Reads and parses a spec file.
    pub fn load(path: &Path) -> Result<Spec> {
        let text = super::read_file(path)?;
        Spec::from_toml_str(&text, Some(path.to_path_buf()))
    }

    /// Resolves `[params]`: `defaults` < the spec's `[params]` < `overrides` (`--set` arguments,
    /// `key=value`, keys relative to `[params]`; see [`super::overrides`]).
    pub fn resolve(&self, defaults: &toml::Table, overrides: &[String]) -> Result<ResolvedSpec> {
        self.resolve_with_inert(defaults, overrides, &|_| Vec::new())
    }

    /// [`Spec::resolve`], with the keys a profile must leave alone ([`super::overrides::resolve_with_inert`]).
    pub fn resolve_with_inert(
        &self,
        defaults: &toml::Table,
        overrides: &[String],
        inert: &dyn Fn(&toml::Table) -> Vec<String>,
    ) -> Result<ResolvedSpec> {
        let params =
            super::overrides::resolve_with_inert(defaults, &self.params, overrides, inert)?;
        let mut spec = self.clone();
        spec.params = params;
        Ok(ResolvedSpec {
            spec,
            overrides: overrides.to_vec(),
        })
    }

    /// Serialises the spec back to TOML (a valid spec file).
    pub fn to_toml_string(&self) -> String {
        let out = SpecOut {
            name: &self.name,
            description: &self.description,
            study: &self.study,
            seeds: &self.seeds,
            no_claims: self.no_claims,
            params: &self.params,
            claims: &self.claims,
            check: CheckOut {
                abs: self.check.default.abs,
                rel: self.check.default.rel,
                tolerance: &self.check.tolerance,
            },
        };
        // Through a `toml::Value`, whose tables keep their keys sorted: the text (and so the
        // spec hash) does not depend on the order of the fields above.
        toml::Value::try_from(&out)
            .and_then(|v| toml::to_string(&v))
            .unwrap_or_else(|e| format!("# could not serialise the spec: {e}\n"))
    }
}

impl ResolvedSpec {
    /// The resolved spec as TOML, with a header saying where it came from. This is what a run
    /// writes to `spec.resolved.toml`; it is itself a valid spec file.
    pub fn to_toml_string(&self) -> String {
        let mut s = String::from("# Resolved spec: study defaults < spec file < --set.\n");
        if let Some(src) = &self.spec.source {
            s.push_str(&format!("# source: {}\n", src.display()));
        }
        for o in &self.overrides {
            s.push_str(&format!("# --set {o}\n"));
        }
        s.push_str(&self.spec.to_toml_string());
        s
    }

    /// [`ResolvedSpec::to_toml_string`] with the result's identity in the header: `--model`, each
    /// input file's path and SHA-256, the identity hash (comments: the file stays a valid spec).
    /// This is what a run writes to `spec.resolved.toml`.
    pub fn to_toml_string_with(&self, identity: &super::identity::Identity) -> String {
        let mut s = String::from("# Resolved spec: study defaults < spec file < --set.\n");
        if let Some(src) = &self.spec.source {
            s.push_str(&format!("# source: {}\n", src.display()));
        }
        for o in &self.overrides {
            s.push_str(&format!("# --set {o}\n"));
        }
        s.push_str(&identity.header());
        s.push_str(&self.spec.to_toml_string());
        s
    }

    /// A short stable hash of the resolved spec's TOML body ([`crate::util::short_hash`]).
    pub fn hash(&self) -> String {
        crate::util::short_hash(self.spec.to_toml_string().as_bytes())
    }
}

/// Orders specs as the paper presents its claims: by each spec's first claim id, compared as
/// (prefix, number, suffix), so `C2 < C4a < C10`; specs without claims last; ties by name.
pub fn sort_in_claim_order(specs: &mut [Spec]) {
    fn key(id: &str) -> (String, u64, String) {
        let head: String = id.chars().take_while(|c| !c.is_ascii_digit()).collect();
        let rest = &id[head.len()..];
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        let tail = rest[digits.len()..].to_string();
        (head, digits.parse().unwrap_or(u64::MAX), tail)
    }
    specs.sort_by(|a, b| {
        let first = |s: &Spec| s.claims.keys().map(|k| key(k)).min();
        match (first(a), first(b)) {
            (Some(x), Some(y)) => x.cmp(&y),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => std::cmp::Ordering::Equal,
        }
        .then_with(|| a.name.cmp(&b.name))
    });
}

/// The spec files in an experiments directory (`*.toml`), sorted by file name.
/// Refuses two specs of one `name`: their run directories and baselines (`DIR/<name>/`) would
/// be the same, so one would overwrite or be compared with the other's. The error names both.
pub fn refuse_duplicate_names(specs: &[Spec]) -> Result<()> {
    let mut seen: BTreeMap<&str, &Spec> = BTreeMap::new();
    for s in specs {
        if let Some(first) = seen.insert(&s.name, s) {
            return Err(invalid(
                &origin_of(&s.source),
                "name",
                format!(
                    "`{}` is also the name of {}: every experiment needs its own name (its run directories and baseline are <dir>/{}/); rename one",
                    s.name,
                    origin_of(&first.source),
                    s.name
                ),
            ));
        }
    }
    Ok(())
}

/// The experiment root of the spec file `source`: the folder its relative paths (`arm.model`)
/// and the defaults' resolve against. It is the file's folder, as for Cargo's manifests; for a
/// file in a folder named `experiments`, the folder above it, where a tree laid out as this
/// repository (and the tree the binary ships) keeps `models/` beside `experiments/`: the specs
/// there name `models/pr2_right_arm.xml`, whichever folder the command runs in. Absolute; the
/// folder where the file is seen (a symbolic link to a spec file is not followed).
pub fn root_of(source: &Path) -> PathBuf {
    let file = std::path::absolute(source).unwrap_or_else(|_| source.to_path_buf());
    let dir = file.parent().map(Path::to_path_buf).unwrap_or(file);
    match (dir.file_name(), dir.parent()) {
        (Some(name), Some(above)) if name == "experiments" => above.to_path_buf(),
        _ => dir,
    }
}

/// The spec files (`*.toml`) of the experiments directory `dir`, sorted; a missing `dir` is
/// [`ExperimentError::NoExperimentsDir`].
pub fn spec_files(dir: &Path) -> Result<Vec<PathBuf>> {
    if !dir.is_dir() {
        return Err(ExperimentError::NoExperimentsDir {
            dir: dir.to_path_buf(),
        });
    }
    let rd = std::fs::read_dir(dir)
        .map_err(|e| ExperimentError::io("listing experiments in", dir, e))?;
    let mut out = Vec::new();
    for entry in rd {
        let entry = entry.map_err(|e| ExperimentError::io("listing experiments in", dir, e))?;
        let p = entry.path();
        if p.extension().and_then(|e| e.to_str()) == Some("toml") && p.is_file() {
            out.push(p);
        }
    }
    out.sort();
    Ok(out)
}

/// Whether a `run`/`sweep` target names a spec file (it ends in `.toml` or has a `/`) rather
/// than an experiment of the experiments directory.
pub fn is_path_target(target: &str) -> bool {
    target.ends_with(".toml") || target.contains('/')
}

/// Finds a spec: `target` is a path to a `.toml` file, or the name of `<dir>/<target>.toml`.
pub fn locate(target: &str, dir: &Path) -> Result<PathBuf> {
    let as_path = Path::new(target);
    if is_path_target(target) {
        if as_path.is_file() {
            return Ok(as_path.to_path_buf());
        }
        return Err(ExperimentError::io(
            "reading spec",
            as_path,
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        ));
    }
    let p = dir.join(format!("{target}.toml"));
    if p.is_file() {
        return Ok(p);
    }
    if !dir.is_dir() {
        return Err(ExperimentError::NoExperimentsDir {
            dir: dir.to_path_buf(),
        });
    }
    let available = spec_files(dir)
        .unwrap_or_default()
        .iter()
        .filter_map(|p| p.file_stem().and_then(|s| s.to_str()).map(str::to_string))
        .collect();
    Err(ExperimentError::UnknownExperiment {
        name: target.to_string(),
        dir: dir.to_path_buf(),
        available,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::claims::Comparison;

    const SPEC: &str = r#"
name = "demo"
description = "demo experiment"
seeds = [0, 1, 2, 3, 4]
[params]
gain = 2.0
[params.control]
starts = 3
[claims.C1]
description = "error small"
threshold = 0.5
comparison = "<"
paper = "Fig. 3"
[check]
rel = 0.01
[check.tolerance.time_s]
skip = true
"#;

    /// The error and its sources, as the CLI prints them.
    fn chain(e: &dyn std::error::Error) -> String {
        let mut s = e.to_string();
        let mut cur = e.source();
        while let Some(c) = cur {
            s.push_str(": ");
            s.push_str(&c.to_string());
            cur = c.source();
        }
        s
    }

    fn err(text: &str) -> String {
        chain(&Spec::from_toml_str(text, None).unwrap_err())
    }

    #[test]
    fn claim_order_compares_claim_numbers_not_strings() {
        let spec = |name: &str, ids: &[&str]| {
            let mut t = format!("name = \"{name}\"\ndescription = \"d\"\n");
            for id in ids {
                t += &format!(
                    "[claims.{id}]\ndescription = \"c\"\nthreshold = 1.0\ncomparison = \"<\"\n"
                );
            }
            Spec::from_toml_str(&t, None).unwrap()
        };
        let mut v = vec![
            spec("none", &[]),
            spec("ten", &["C10"]),
            spec("four", &["C4b", "C4a"]),
            spec("two", &["C2", "C11"]),
            spec("also_none", &[]),
        ];
        sort_in_claim_order(&mut v);
        let names: Vec<&str> = v.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["two", "four", "ten", "also_none", "none"]);
    }

    #[test]
    fn parses_a_full_spec() {
        let s = Spec::from_toml_str(SPEC, None).unwrap();
        assert_eq!(s.name, "demo");
        assert_eq!(s.study, "demo");
        assert_eq!(s.claims["C1"].comparison, Comparison::Lt);
        assert_eq!(s.check.default.rel, 0.01);
        assert!(s.check.for_metric("time_s").skip);
        assert_eq!(s.check.for_metric("time_s").rel, 0.01);
        assert!(!s.check.for_metric("other").skip);
    }

    #[test]
    fn unknown_top_level_key_names_key_and_valid_keys() {
        let e = err("name = \"x\"\ndescription = \"d\"\nsede = [1]\n");
        assert!(e.contains("`sede`"), "{e}");
        assert!(
            e.contains("seeds") && e.contains("params") && e.contains("claims"),
            "{e}"
        );
    }

    // The messages are serde's (the spec is a serde type): they name the key and what was
    // expected.
    #[test]
    fn wrong_types_name_the_key() {
        let e = err("name = \"x\"\ndescription = \"d\"\nseeds = \"0..5\"\n");
        assert!(e.contains("`seeds`") && e.contains("an array"), "{e}");
        let e = err("name = \"x\"\ndescription = \"d\"\n[claims.C1]\ndescription = \"d\"\nthreshold = \"1\"\ncomparison = \"<\"\n");
        assert!(
            e.contains("claims.C1.threshold") && e.contains("a number"),
            "{e}"
        );
        let e = err("name = \"x\"\ndescription = \"d\"\n[claims.C1]\ndescription = \"d\"\nthreshold = 1\ncomparison = \"=\"\n");
        assert!(
            e.contains("claims.C1.comparison") && e.contains("`<=`"),
            "{e}"
        );
        let e = err("name = \"x\"\ndescription = \"d\"\n[check.tolerance.m]\nabsolute = 1\n");
        assert!(
            e.contains("check.tolerance.m") && e.contains("absolute") && e.contains("rel"),
            "{e}"
        );
        let e = err("description = \"d\"\n");
        assert!(e.contains("name"), "{e}");
        let e = err("name = \"x\"\ndescription = \"d\"\nseeds = [0, 1, 2, 3, -4]\n");
        assert!(e.contains("seeds[4]"), "{e}");
    }

    #[test]
    fn checks_serde_cannot_make_name_the_key() {
        let e = err("name = \"x\"\ndescription = \"d\"\nseeds = [1, 2]\n");
        assert!(e.contains("at least 5"), "{e}");
        let e = err("name = \"x\"\ndescription = \"d\"\nseeds = [1, 2, 3, 4, 1]\n");
        assert!(e.contains("twice"), "{e}");
        let e = err("name = \"a b\"\ndescription = \"d\"\n");
        assert!(
            e.contains("`name`") && e.contains("not a valid name"),
            "{e}"
        );
        let e = err("name = \"x\"\ndescription = \"d\"\n[check.tolerance.m]\nabs = -1\n");
        assert!(
            e.contains("check.tolerance.m.abs") && e.contains(">= 0"),
            "{e}"
        );
        let e = err("name = \"x\"\ndescription = \"d\"\n[claims.C1]\ndescription = \"d\"\nthreshold = inf\ncomparison = \"<\"\n");
        assert!(
            e.contains("claims.C1.threshold") && e.contains("finite"),
            "{e}"
        );
    }

    #[test]
    fn resolved_spec_round_trips() {
        let s = Spec::from_toml_str(SPEC, None).unwrap();
        let r = s.resolve(&toml::Table::new(), &[]).unwrap();
        let text = r.to_toml_string();
        let back = Spec::from_toml_str(&text, None).unwrap();
        assert_eq!(back.params, r.spec.params);
        assert_eq!(back.claims, r.spec.claims);
        assert_eq!(back.check, r.spec.check);
        assert_eq!(r.hash().len(), 16);
    }
}
