//! Experiment specs (`experiments/<name>.toml`): parsing, validation, and the precedence
//! `study.default_params()` < the spec's `[params]` < `--set key=value` (ripgrep's "last one
//! wins"). The format is documented in `docs/FORMATS.md`.
//!
//! `--set` keys are relative to `[params]`: `--set control.starts=5` sets `params.control.starts`
//! (a leading `params.` is accepted and stripped). A `--set` key must already exist in the merged
//! defaults + file table; the value is parsed as a TOML literal (number, bool, string, array,
//! inline table) and falls back to a plain string, so `--set model=other.xml` works unquoted.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use toml::Value;

use super::claims::{ClaimSpec, Comparison};
use super::{ExperimentError, Result};

/// Minimum number of seeds a spec file must list: claims must hold across seeds, not on one lucky
/// seed (issue 5). `--seed N` still runs a single seed.
pub const MIN_SEEDS: usize = 5;

/// The seeds a spec gets when it lists none.
pub const DEFAULT_SEEDS: [u64; MIN_SEEDS] = [0, 1, 2, 3, 4];

const TOP_KEYS: [&str; 7] = [
    "name",
    "description",
    "study",
    "seeds",
    "params",
    "claims",
    "check",
];
const CLAIM_KEYS: [&str; 4] = ["description", "threshold", "comparison", "paper"];
const CHECK_KEYS: [&str; 3] = ["abs", "rel", "tolerance"];
const TOLERANCE_KEYS: [&str; 3] = ["abs", "rel", "skip"];

/// A metric's tolerance for `check`: `|now - baseline| <= abs + rel * |baseline|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Absolute part (metric units).
    pub abs: f64,
    /// Relative part (fraction of the baseline's magnitude).
    pub rel: f64,
    /// Do not compare this metric at all (e.g. wall-clock timings on a shared machine).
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
    /// The file this spec was read from (None for a string).
    pub source: Option<PathBuf>,
}

/// A spec with its `[params]` resolved (defaults < file < `--set`) and validated by its study.
#[derive(Debug, Clone)]
pub struct ResolvedSpec {
    /// The spec; `spec.params` is the resolved table.
    pub spec: Spec,
    /// The `--set` arguments applied, as given (for provenance).
    pub overrides: Vec<String>,
}

fn origin_of(source: &Option<PathBuf>) -> String {
    match source {
        Some(p) => p.display().to_string(),
        None => "spec".to_string(),
    }
}

fn unknown(origin: &str, key: String, valid: &[&str]) -> ExperimentError {
    ExperimentError::UnknownKey {
        origin: origin.to_string(),
        key,
        valid: valid.iter().map(|s| s.to_string()).collect(),
    }
}

fn invalid(origin: &str, key: impl Into<String>, reason: impl Into<String>) -> ExperimentError {
    ExperimentError::InvalidKey {
        origin: origin.to_string(),
        key: key.into(),
        reason: reason.into(),
    }
}

fn as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The TOML type name of a value (for error messages).
pub fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a datetime",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

fn is_valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

fn parse_tolerance(origin: &str, key: &str, v: &Value, base: Tolerance) -> Result<Tolerance> {
    let t = v.as_table().ok_or_else(|| {
        invalid(
            origin,
            key,
            format!("expected a table, got {}", type_name(v)),
        )
    })?;
    let mut out = base;
    for (k, v) in t {
        let full = format!("{key}.{k}");
        match k.as_str() {
            "abs" | "rel" => {
                let x = as_f64(v).ok_or_else(|| {
                    invalid(
                        origin,
                        &full,
                        format!("expected a number, got {}", type_name(v)),
                    )
                })?;
                if !(x >= 0.0 && x.is_finite()) {
                    return Err(invalid(origin, &full, "must be a finite number >= 0"));
                }
                if k == "abs" {
                    out.abs = x;
                } else {
                    out.rel = x;
                }
            }
            "skip" => {
                out.skip = v.as_bool().ok_or_else(|| {
                    invalid(
                        origin,
                        &full,
                        format!("expected a boolean, got {}", type_name(v)),
                    )
                })?;
            }
            _ => return Err(unknown(origin, full, &TOLERANCE_KEYS)),
        }
    }
    Ok(out)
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
        for k in table.keys() {
            if !TOP_KEYS.contains(&k.as_str()) {
                return Err(unknown(&origin, k.clone(), &TOP_KEYS));
            }
        }
        let get_str = |key: &str| -> Result<Option<String>> {
            match table.get(key) {
                None => Ok(None),
                Some(Value::String(s)) => Ok(Some(s.clone())),
                Some(v) => Err(invalid(
                    &origin,
                    key,
                    format!("expected a string, got {}", type_name(v)),
                )),
            }
        };
        let name = get_str("name")?.ok_or_else(|| {
            invalid(
                &origin,
                "name",
                "missing: every spec needs `name = \"...\"`",
            )
        })?;
        if !is_valid_name(&name) {
            return Err(invalid(
                &origin,
                "name",
                format!("`{name}` is not a valid name: use letters, digits, `_` and `-`"),
            ));
        }
        let description = get_str("description")?.ok_or_else(|| {
            invalid(
                &origin,
                "description",
                "missing: say in one line what the experiment shows",
            )
        })?;
        let study = get_str("study")?.unwrap_or_else(|| name.clone());
        let seeds = match table.get("seeds") {
            None => DEFAULT_SEEDS.to_vec(),
            Some(Value::Array(a)) => {
                let mut seeds = Vec::with_capacity(a.len());
                for (i, v) in a.iter().enumerate() {
                    match v {
                        Value::Integer(s) if *s >= 0 => seeds.push(*s as u64),
                        _ => {
                            return Err(invalid(
                                &origin,
                                format!("seeds[{i}]"),
                                format!("expected an integer >= 0, got {v}"),
                            ))
                        }
                    }
                }
                let mut sorted = seeds.clone();
                sorted.sort_unstable();
                sorted.dedup();
                if sorted.len() != seeds.len() {
                    return Err(invalid(&origin, "seeds", "lists a seed twice"));
                }
                if seeds.len() < MIN_SEEDS {
                    return Err(invalid(
                        &origin,
                        "seeds",
                        format!(
                            "lists {} seed(s); list at least {MIN_SEEDS}: claims must hold across seeds (use `--seed N` for a single run)",
                            seeds.len()
                        ),
                    ));
                }
                seeds
            }
            Some(v) => {
                return Err(invalid(
                    &origin,
                    "seeds",
                    format!("expected an array of integers, got {}", type_name(v)),
                ))
            }
        };
        let params = match table.get("params") {
            None => toml::Table::new(),
            Some(Value::Table(t)) => t.clone(),
            Some(v) => {
                return Err(invalid(
                    &origin,
                    "params",
                    format!("expected a table, got {}", type_name(v)),
                ))
            }
        };
        let mut claims = BTreeMap::new();
        match table.get("claims") {
            None => {}
            Some(Value::Table(t)) => {
                for (id, v) in t {
                    claims.insert(id.clone(), parse_claim(&origin, id, v)?);
                }
            }
            Some(v) => {
                return Err(invalid(
                    &origin,
                    "claims",
                    format!("expected a table of [claims.<ID>], got {}", type_name(v)),
                ))
            }
        }
        let mut check = CheckSpec::default();
        match table.get("check") {
            None => {}
            Some(Value::Table(t)) => {
                for k in t.keys() {
                    if !CHECK_KEYS.contains(&k.as_str()) {
                        return Err(unknown(&origin, format!("check.{k}"), &CHECK_KEYS));
                    }
                }
                let mut top = toml::Table::new();
                for k in ["abs", "rel"] {
                    if let Some(v) = t.get(k) {
                        top.insert(k.to_string(), v.clone());
                    }
                }
                check.default =
                    parse_tolerance(&origin, "check", &Value::Table(top), check.default)?;
                match t.get("tolerance") {
                    None => {}
                    Some(Value::Table(m)) => {
                        for (metric, v) in m {
                            let key = format!("check.tolerance.{metric}");
                            let tol = parse_tolerance(&origin, &key, v, check.default)?;
                            check.tolerance.insert(metric.clone(), tol);
                        }
                    }
                    Some(v) => {
                        return Err(invalid(
                            &origin,
                            "check.tolerance",
                            format!(
                                "expected a table of [check.tolerance.<metric>], got {}",
                                type_name(v)
                            ),
                        ))
                    }
                }
            }
            Some(v) => {
                return Err(invalid(
                    &origin,
                    "check",
                    format!("expected a table, got {}", type_name(v)),
                ))
            }
        }
        Ok(Spec {
            name,
            description,
            study,
            seeds,
            params,
            claims,
            check,
            source,
        })
    }

    /// Reads and parses a spec file.
    pub fn load(path: &Path) -> Result<Spec> {
        let text = super::read_file(path)?;
        Spec::from_toml_str(&text, Some(path.to_path_buf()))
    }

    /// Resolves `[params]`: `defaults` < the spec's `[params]` < `overrides` (`--set` arguments,
    /// `key=value`, keys relative to `[params]`). The study's `validate` is the caller's job (see
    /// [`resolve_with_study`]).
    pub fn resolve(&self, defaults: &Value, overrides: &[String]) -> Result<ResolvedSpec> {
        let mut params = match defaults {
            Value::Table(t) => t.clone(),
            _ => toml::Table::new(),
        };
        merge_tables(&mut params, &self.params);
        for arg in overrides {
            let (key, value) = parse_override(arg)?;
            set_path(&mut params, &key, value)?;
        }
        let mut spec = self.clone();
        spec.params = params;
        Ok(ResolvedSpec {
            spec,
            overrides: overrides.to_vec(),
        })
    }

    /// Serialises the spec back to TOML (a valid spec file).
    pub fn to_toml_string(&self) -> String {
        let mut t = toml::Table::new();
        t.insert("name".into(), Value::String(self.name.clone()));
        t.insert(
            "description".into(),
            Value::String(self.description.clone()),
        );
        t.insert("study".into(), Value::String(self.study.clone()));
        t.insert(
            "seeds".into(),
            Value::Array(
                self.seeds
                    .iter()
                    .map(|s| Value::Integer(*s as i64))
                    .collect(),
            ),
        );
        t.insert("params".into(), Value::Table(self.params.clone()));
        let mut claims = toml::Table::new();
        for (id, c) in &self.claims {
            let mut ct = toml::Table::new();
            ct.insert("description".into(), Value::String(c.description.clone()));
            ct.insert("threshold".into(), Value::Float(c.threshold));
            ct.insert(
                "comparison".into(),
                Value::String(c.comparison.as_str().into()),
            );
            if let Some(p) = &c.paper {
                ct.insert("paper".into(), Value::String(p.clone()));
            }
            claims.insert(id.clone(), Value::Table(ct));
        }
        t.insert("claims".into(), Value::Table(claims));
        let mut check = toml::Table::new();
        check.insert("abs".into(), Value::Float(self.check.default.abs));
        check.insert("rel".into(), Value::Float(self.check.default.rel));
        let mut tol = toml::Table::new();
        for (m, x) in &self.check.tolerance {
            let mut xt = toml::Table::new();
            xt.insert("abs".into(), Value::Float(x.abs));
            xt.insert("rel".into(), Value::Float(x.rel));
            if x.skip {
                xt.insert("skip".into(), Value::Boolean(true));
            }
            tol.insert(m.clone(), Value::Table(xt));
        }
        check.insert("tolerance".into(), Value::Table(tol));
        t.insert("check".into(), Value::Table(check));
        toml::to_string(&t).unwrap_or_else(|e| format!("# could not serialise the spec: {e}\n"))
    }
}

/// Resolves a spec against its study: looks the study up in the registry, merges
/// `default_params()` < `[params]` < `--set`, and runs `study.validate`.
pub fn resolve_with_study(
    spec: &Spec,
    study: &dyn super::study::Study,
    overrides: &[String],
) -> Result<ResolvedSpec> {
    let resolved = spec.resolve(&study.default_params(), overrides)?;
    study
        .validate(&Value::Table(resolved.spec.params.clone()))
        .map_err(|message| ExperimentError::InvalidParams {
            experiment: spec.name.clone(),
            message,
        })?;
    Ok(resolved)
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

    /// A short stable hash (16 hex digits, FNV-1a 64) of the resolved spec's TOML body.
    pub fn hash(&self) -> String {
        super::provenance::fnv1a_hex(self.spec.to_toml_string().as_bytes())
    }
}

/// Deep-merges `over` into `base`: tables merge key by key, anything else is replaced.
pub fn merge_tables(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => merge_tables(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// Parses a `--set` value as a TOML literal (number, bool, string, array, inline table);
/// anything that is not a TOML literal is taken as a plain string.
pub fn parse_value(s: &str) -> Value {
    let s = s.trim();
    let doc = format!("v = {s}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| Value::String(s.to_string())),
        Err(_) => Value::String(s.to_string()),
    }
}

/// Splits `key=value` and parses the value ([`parse_value`]). A leading `params.` is stripped.
pub fn parse_override(arg: &str) -> Result<(String, Value)> {
    let (key, value) = arg
        .split_once('=')
        .ok_or_else(|| ExperimentError::BadOverride {
            arg: arg.to_string(),
        })?;
    let key = normalise_key(key.trim());
    if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
        return Err(ExperimentError::BadOverride {
            arg: arg.to_string(),
        });
    }
    Ok((key, parse_value(value)))
}

/// Strips a leading `params.` from a `--set` key.
pub fn normalise_key(key: &str) -> String {
    key.strip_prefix("params.").unwrap_or(key).to_string()
}

/// Sets the dotted `key` (relative to `[params]`) in `params`. The key must exist; the value
/// must have the existing value's type (an integer is accepted for a float).
pub fn set_path(params: &mut toml::Table, key: &str, value: Value) -> Result<()> {
    let origin = "--set";
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = params;
    for (i, part) in parts.iter().enumerate() {
        let so_far = parts[..=i].join(".");
        let valid: Vec<String> = table.keys().cloned().collect();
        let Some(slot) = table.get_mut(*part) else {
            return Err(ExperimentError::UnknownKey {
                origin: origin.to_string(),
                key: format!("params.{so_far}"),
                valid: if valid.is_empty() {
                    vec!["(none)".to_string()]
                } else {
                    valid
                },
            });
        };
        if i + 1 == parts.len() {
            *slot = coerce(origin, &format!("params.{key}"), slot, value)?;
            return Ok(());
        }
        match slot {
            Value::Table(t) => table = t,
            other => {
                return Err(invalid(
                    origin,
                    format!("params.{so_far}"),
                    format!(
                        "is {} (`{other}`), not a table, so `{key}` does not exist",
                        type_name(other)
                    ),
                ))
            }
        }
    }
    Ok(())
}

fn coerce(origin: &str, key: &str, old: &Value, new: Value) -> Result<Value> {
    match (old, new) {
        (Value::Float(_), Value::Integer(i)) => Ok(Value::Float(i as f64)),
        (Value::Table(_), v @ Value::Table(_)) => Ok(v),
        (o, n) if std::mem::discriminant(o) == std::mem::discriminant(&n) => Ok(n),
        (o, n) => Err(invalid(
            origin,
            key,
            format!(
                "expected {} (like `{o}`), got {} `{n}`",
                type_name(o),
                type_name(&n)
            ),
        )),
    }
}

fn parse_claim(origin: &str, id: &str, v: &Value) -> Result<ClaimSpec> {
    let t = v.as_table().ok_or_else(|| {
        invalid(
            origin,
            format!("claims.{id}"),
            format!("expected a table, got {}", type_name(v)),
        )
    })?;
    for k in t.keys() {
        if !CLAIM_KEYS.contains(&k.as_str()) {
            return Err(unknown(origin, format!("claims.{id}.{k}"), &CLAIM_KEYS));
        }
    }
    let key = |k: &str| format!("claims.{id}.{k}");
    let description = match t.get("description") {
        Some(Value::String(s)) => s.clone(),
        Some(v) => {
            return Err(invalid(
                origin,
                key("description"),
                format!("expected a string, got {}", type_name(v)),
            ))
        }
        None => {
            return Err(invalid(
                origin,
                key("description"),
                "missing: say what the claim asserts",
            ))
        }
    };
    let threshold = match t.get("threshold") {
        Some(v) => as_f64(v).ok_or_else(|| {
            invalid(
                origin,
                key("threshold"),
                format!("expected a number, got {}", type_name(v)),
            )
        })?,
        None => {
            return Err(invalid(
                origin,
                key("threshold"),
                "missing: the claim's threshold (a number)",
            ))
        }
    };
    if !threshold.is_finite() {
        return Err(invalid(origin, key("threshold"), "must be finite"));
    }
    let comparison = match t.get("comparison") {
        Some(Value::String(s)) => Comparison::parse(s).ok_or_else(|| {
            invalid(
                origin,
                key("comparison"),
                format!("`{s}` is not one of \"<\", \"<=\", \">\", \">=\""),
            )
        })?,
        Some(v) => {
            return Err(invalid(
                origin,
                key("comparison"),
                format!(
                    "expected a string (\"<\", \"<=\", \">\", \">=\"), got {}",
                    type_name(v)
                ),
            ))
        }
        None => {
            return Err(invalid(
                origin,
                key("comparison"),
                "missing: one of \"<\", \"<=\", \">\", \">=\" (value <op> threshold passes)",
            ))
        }
    };
    let paper = match t.get("paper") {
        None => None,
        Some(Value::String(s)) => Some(s.clone()),
        Some(v) => {
            return Err(invalid(
                origin,
                key("paper"),
                format!("expected a string, got {}", type_name(v)),
            ))
        }
    };
    Ok(ClaimSpec {
        description,
        threshold,
        comparison,
        paper,
    })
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
pub fn spec_files(dir: &Path) -> Result<Vec<PathBuf>> {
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

/// Finds a spec: `target` is a path to a `.toml` file, or the name of `<dir>/<target>.toml`.
pub fn locate(target: &str, dir: &Path) -> Result<PathBuf> {
    let as_path = Path::new(target);
    if target.ends_with(".toml") || target.contains('/') {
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
        let e = Spec::from_toml_str("name = \"x\"\ndescription = \"d\"\nsede = [1]\n", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`sede`"), "{e}");
        assert!(
            e.contains("seeds") && e.contains("params") && e.contains("claims"),
            "{e}"
        );
    }

    #[test]
    fn wrong_types_name_the_key() {
        let e = Spec::from_toml_str(
            "name = \"x\"\ndescription = \"d\"\nseeds = \"0..5\"\n",
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("`seeds`") && e.contains("array"), "{e}");
        let e = Spec::from_toml_str(
            "name = \"x\"\ndescription = \"d\"\n[claims.C1]\ndescription = \"d\"\nthreshold = \"1\"\ncomparison = \"<\"\n",
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("claims.C1.threshold") && e.contains("number"),
            "{e}"
        );
        let e = Spec::from_toml_str(
            "name = \"x\"\ndescription = \"d\"\n[claims.C1]\ndescription = \"d\"\nthreshold = 1\ncomparison = \"=\"\n",
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("claims.C1.comparison"), "{e}");
        let e = Spec::from_toml_str(
            "name = \"x\"\ndescription = \"d\"\n[check.tolerance.m]\nabsolute = 1\n",
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("check.tolerance.m.absolute") && e.contains("rel"),
            "{e}"
        );
    }

    #[test]
    fn too_few_seeds_is_an_error() {
        let e = Spec::from_toml_str("name = \"x\"\ndescription = \"d\"\nseeds = [1, 2]\n", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least 5"), "{e}");
    }

    #[test]
    fn precedence_defaults_file_set() {
        let s = Spec::from_toml_str(SPEC, None).unwrap();
        let defaults: Value =
            toml::from_str("gain = 1.0\nrate = 7\n[control]\nstarts = 1\niters = 20\n").unwrap();
        let r = s
            .resolve(
                &defaults,
                &["control.iters=40".into(), "params.rate=9".into()],
            )
            .unwrap();
        let p = &r.spec.params;
        assert_eq!(p["gain"].as_float(), Some(2.0)); // file over default
        assert_eq!(p["control"]["starts"].as_integer(), Some(3)); // file over default
        assert_eq!(p["control"]["iters"].as_integer(), Some(40)); // --set over default
        assert_eq!(p["rate"].as_integer(), Some(9));
        // Last --set wins; integers become floats for float keys.
        let r = s
            .resolve(&defaults, &["gain=3".into(), "gain=4".into()])
            .unwrap();
        assert_eq!(r.spec.params["gain"].as_float(), Some(4.0));
    }

    #[test]
    fn set_unknown_key_names_key_and_valid_keys() {
        let s = Spec::from_toml_str(SPEC, None).unwrap();
        let defaults: Value = toml::from_str("[control]\nstarts = 1\niters = 20\n").unwrap();
        let e = s
            .resolve(&defaults, &["control.strats=2".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("params.control.strats"), "{e}");
        assert!(e.contains("iters") && e.contains("starts"), "{e}");
        let e = s
            .resolve(&defaults, &["gain.x=2".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a table"), "{e}");
        let e = s
            .resolve(&defaults, &["gain=fast".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("params.gain") && e.contains("float"), "{e}");
        assert!(s.resolve(&defaults, &["gain".into()]).is_err());
    }

    #[test]
    fn set_values_are_toml_literals_with_string_fallback() {
        assert_eq!(parse_value("5"), Value::Integer(5));
        assert_eq!(parse_value("2.5"), Value::Float(2.5));
        assert_eq!(parse_value("true"), Value::Boolean(true));
        assert_eq!(parse_value("\"a b\""), Value::String("a b".into()));
        assert_eq!(
            parse_value("models/x.xml"),
            Value::String("models/x.xml".into())
        );
        assert_eq!(
            parse_value("[1, 2]"),
            Value::Array(vec![Value::Integer(1), Value::Integer(2)])
        );
    }

    #[test]
    fn resolved_spec_round_trips() {
        let s = Spec::from_toml_str(SPEC, None).unwrap();
        let r = s.resolve(&Value::Table(Default::default()), &[]).unwrap();
        let text = r.to_toml_string();
        let back = Spec::from_toml_str(&text, None).unwrap();
        assert_eq!(back.params, r.spec.params);
        assert_eq!(back.claims, r.spec.claims);
        assert_eq!(back.check, r.spec.check);
        assert_eq!(r.hash().len(), 16);
    }
}
