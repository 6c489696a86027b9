//! Claims: a threshold and a comparison from the spec, applied to the value each seed's study
//! measured. A claim passes only if it passes on **every** seed; the reported value is the
//! worst case over seeds (the maximum for `<`/`<=`, the minimum for `>`/`>=`), with the range.
//!
//! A seed whose value is censored (the measure hit its "never" value, e.g. a target that never
//! settled, counted as `iterations + 1`) fails the claim whatever the threshold: a bound is not a
//! measurement. A description's `{name}` placeholders are filled from the threshold and the
//! settings the study measured with (see [`fill_description`]), so overrides cannot make the
//! printed words disagree with what was measured.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// How a measured value is compared with the threshold: `value <op> threshold` passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Comparison {
    /// `value < threshold`
    #[serde(rename = "<")]
    Lt,
    /// `value <= threshold`
    #[serde(rename = "<=")]
    Le,
    /// `value > threshold`
    #[serde(rename = ">")]
    Gt,
    /// `value >= threshold`
    #[serde(rename = ">=")]
    Ge,
}

impl Comparison {
    /// Parses `"<"`, `"<="`, `">"`, `">="`.
    pub fn parse(s: &str) -> Option<Comparison> {
        match s.trim() {
            "<" => Some(Comparison::Lt),
            "<=" => Some(Comparison::Le),
            ">" => Some(Comparison::Gt),
            ">=" => Some(Comparison::Ge),
            _ => None,
        }
    }

    /// The operator as written in specs.
    pub fn as_str(&self) -> &'static str {
        match self {
            Comparison::Lt => "<",
            Comparison::Le => "<=",
            Comparison::Gt => ">",
            Comparison::Ge => ">=",
        }
    }

    /// Whether `value <op> threshold` holds (NaN never passes).
    pub fn holds(&self, value: f64, threshold: f64) -> bool {
        match self {
            Comparison::Lt => value < threshold,
            Comparison::Le => value <= threshold,
            Comparison::Gt => value > threshold,
            Comparison::Ge => value >= threshold,
        }
    }

    /// The worse of two values for this comparison (NaN is the worst).
    pub fn worse(&self, a: f64, b: f64) -> f64 {
        if a.is_nan() || b.is_nan() {
            return f64::NAN;
        }
        match self {
            Comparison::Lt | Comparison::Le => a.max(b),
            Comparison::Gt | Comparison::Ge => a.min(b),
        }
    }
}

/// A claim as declared in a spec (`[claims.<ID>]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimSpec {
    /// What the claim asserts, in words.
    pub description: String,
    /// The threshold.
    pub threshold: f64,
    /// `value <comparison> threshold` passes.
    pub comparison: Comparison,
    /// Where in the paper (figure, section), if given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paper: Option<String>,
    /// A claim on a metric the study writes (`metrics.csv`'s column of that name), instead of a
    /// claim the study measures under this id: any spec can put a threshold on any metric.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metric: Option<String>,
    /// What the value is, short and with its unit ("worst settle iterations", "overshoot
    /// [rad]"): the y-axis label of the sweep and `compare` figures (default: the metric's
    /// name for a claim on a metric, else the claim id).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
}

impl ClaimSpec {
    /// The claim's words where no run's settings are at hand (`list`, a figure of many runs):
    /// `{threshold}` filled, every other placeholder shown as its setting's name (`tolerance`).
    pub fn words(&self) -> String {
        let (text, unknown) = fill_description(&self.description, self.threshold, &BTreeMap::new());
        unknown.iter().fold(text, |t, name| {
            t.replace(&format!("{{{name}}}"), &format!("`{name}`"))
        })
    }

    /// The axis label of the claim `id`'s value.
    pub fn quantity_of(&self, id: &str) -> String {
        match (&self.quantity, &self.metric) {
            (Some(q), _) => q.clone(),
            (None, Some(m)) => m.clone(),
            (None, None) => format!("claim {id} value"),
        }
    }
}

/// The claims whose `metric` names no metric in `written` (the metrics the study wrote): per
/// claim, its id, the metric and up to five written names closest to it (edit distance).
pub fn unknown_metrics(
    claims: &BTreeMap<String, ClaimSpec>,
    written: &std::collections::BTreeSet<&String>,
) -> Vec<(String, String, Vec<String>)> {
    claims
        .iter()
        .filter_map(|(id, c)| {
            let m = c.metric.as_ref()?;
            if written.contains(m) {
                return None;
            }
            let mut near: Vec<(usize, &String)> = written
                .iter()
                .map(|w| (strsim::levenshtein(m, w), *w))
                .collect();
            near.sort();
            let close = near.iter().take(5).map(|(_, w)| w.to_string()).collect();
            Some((id.clone(), m.clone(), close))
        })
        .collect()
}

/// A claim's value on one seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedValue {
    /// The seed.
    pub seed: u64,
    /// The measured value (None: the study did not measure it, or it was not finite).
    pub value: Option<f64>,
    /// Whether the claim held on this seed.
    pub passed: bool,
    /// The value is censored (the measure's "never" value): the seed fails.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub censored: bool,
}

/// A claim evaluated over all seeds of a run: one object of `claims.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClaimResult {
    /// Claim id (`C1` ...).
    pub id: String,
    /// What the claim asserts.
    pub description: String,
    /// Worst case over seeds (None when some seed did not measure it).
    pub value: Option<f64>,
    /// The threshold.
    pub threshold: f64,
    /// Passed on every seed.
    pub passed: bool,
    /// The comparison (`value <op> threshold`).
    pub comparison: Comparison,
    /// Smallest and largest value over the seeds that measured it.
    pub range: Option<[f64; 2]>,
    /// Per-seed values.
    pub per_seed: Vec<SeedValue>,
    /// Where in the paper.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paper: Option<String>,
    /// The studies' notes ("not measured" if a seed did not report the claim).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
    /// Reference values beside the claim (not claims): e.g. the same measure on the true model.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub references: Vec<Reference>,
}

/// A reference value beside a claim, over the seeds that reported it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// What it is (`true model`, `PR2 PID, s`).
    pub label: String,
    /// Worst over the seeds in the claim's own sense (the largest for a `<`/`<=` claim).
    pub value: f64,
    /// Smallest and largest value over the seeds.
    pub range: [f64; 2],
    /// Seeds that reported it.
    pub seeds: Vec<u64>,
}

/// One seed's claim values and notes (from [`super::study::RunOutput`]).
#[derive(Debug, Clone, Default)]
pub struct SeedClaims {
    /// The seed.
    pub seed: u64,
    /// `claim_values`.
    pub values: BTreeMap<String, f64>,
    /// `claim_notes`.
    pub notes: BTreeMap<String, String>,
    /// `references`.
    pub references: BTreeMap<String, BTreeMap<String, f64>>,
    /// `claim_censored`: claim id -> why its value is censored on this seed.
    pub censored: BTreeMap<String, String>,
    /// `claim_params`: claim id -> the settings it was measured with.
    pub params: BTreeMap<String, BTreeMap<String, f64>>,
    /// `metrics`: the values of claims on a metric (`[claims.<ID>] metric = "..."`).
    pub metrics: BTreeMap<String, f64>,
}

impl SeedClaims {
    /// One seed's claims as its study reported them.
    pub fn of(seed: u64, o: &super::study::RunOutput) -> SeedClaims {
        SeedClaims {
            seed,
            values: o.claim_values.clone(),
            notes: o.claim_notes.clone(),
            references: o.references.clone(),
            censored: o.claim_censored.clone(),
            params: o.claim_params.clone(),
            metrics: o.metrics.clone(),
        }
    }
}

/// Fills a description's placeholders: `{threshold}` with the claim's threshold, `{name}` with
/// the setting `name` the study measured with, and `{threshold_s}` with the threshold times the
/// setting `period_s` (an iteration budget in seconds). Returns the text and the placeholders
/// it could not fill (left as written).
pub fn fill_description(
    template: &str,
    threshold: f64,
    params: &BTreeMap<String, f64>,
) -> (String, Vec<String>) {
    let mut out = String::with_capacity(template.len());
    let mut unknown = Vec::new();
    let mut rest = template;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let after = &rest[open + 1..];
        let Some(close) = after.find('}') else {
            out.push_str(&rest[open..]);
            rest = "";
            break;
        };
        let name = &after[..close];
        let value = match name {
            "threshold" => Some(threshold),
            "threshold_s" => params.get("period_s").map(|p| threshold * p),
            _ => params.get(name).copied(),
        };
        match value {
            Some(v) => out.push_str(&fmt_setting(v)),
            None => {
                out.push_str(&rest[open..open + close + 2]);
                unknown.push(name.to_string());
            }
        }
        rest = &after[close + 1..];
    }
    out.push_str(rest);
    (out, unknown)
}

/// Evaluates every claim of the spec over the seeds' values.
pub fn evaluate(claims: &BTreeMap<String, ClaimSpec>, seeds: &[SeedClaims]) -> Vec<ClaimResult> {
    claims
        .iter()
        .map(|(id, c)| evaluate_one(id, c, seeds))
        .collect()
}

fn evaluate_one(id: &str, c: &ClaimSpec, seeds: &[SeedClaims]) -> ClaimResult {
    let mut per_seed = Vec::with_capacity(seeds.len());
    let mut worst: Option<f64> = None;
    let mut any_missing = seeds.is_empty();
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut notes: Vec<(u64, String)> = Vec::new();
    for s in seeds {
        // A claim on a metric takes that metric's value; the study's own measure of an id is
        // then not this claim's (and a metric is never censored).
        let source = match &c.metric {
            Some(m) => s.metrics.get(m),
            None => s.values.get(id),
        };
        let v = source.copied().filter(|v| v.is_finite());
        let censored = s.censored.get(id).filter(|_| c.metric.is_none());
        let passed = censored.is_none() && v.is_some_and(|v| c.comparison.holds(v, c.threshold));
        if let Some(why) = censored {
            notes.push((s.seed, format!("censored, fails: {why}")));
        }
        match v {
            Some(v) => {
                lo = lo.min(v);
                hi = hi.max(v);
                worst = Some(match worst {
                    None => v,
                    Some(w) => c.comparison.worse(w, v),
                });
            }
            None => {
                any_missing = true;
                let why = if source.is_some() {
                    "value is not finite"
                } else {
                    "not measured"
                };
                notes.push((s.seed, why.to_string()));
            }
        }
        if let Some(n) = s.notes.get(id) {
            notes.push((s.seed, n.clone()));
        }
        per_seed.push(SeedValue {
            seed: s.seed,
            value: v,
            passed,
            censored: censored.is_some(),
        });
    }
    let passed = !per_seed.is_empty() && per_seed.iter().all(|p| p.passed);
    let mut references: Vec<Reference> = Vec::new();
    for s in seeds {
        for (label, &v) in s.references.get(id).into_iter().flatten() {
            if !v.is_finite() {
                continue;
            }
            match references.iter_mut().find(|r| &r.label == label) {
                Some(r) => {
                    r.value = c.comparison.worse(r.value, v);
                    r.range = [r.range[0].min(v), r.range[1].max(v)];
                    r.seeds.push(s.seed);
                }
                None => references.push(Reference {
                    label: label.clone(),
                    value: v,
                    range: [v, v],
                    seeds: vec![s.seed],
                }),
            }
        }
    }
    let params = seeds
        .iter()
        .find_map(|s| s.params.get(id))
        .cloned()
        .unwrap_or_default();
    let (description, unknown) = fill_description(&c.description, c.threshold, &params);
    for name in unknown {
        notes.push((
            seeds.first().map_or(0, |s| s.seed),
            format!("the description's `{{{name}}}` names no setting this study reports"),
        ));
    }
    ClaimResult {
        id: id.to_string(),
        description,
        value: if any_missing { None } else { worst },
        threshold: c.threshold,
        passed,
        comparison: c.comparison,
        range: if lo <= hi { Some([lo, hi]) } else { None },
        per_seed,
        paper: c.paper.clone(),
        note: join_notes(&notes, seeds.len()),
        references,
    }
}

/// A setting as written in a spec: `10`, `0.05`, `1e-4` (the shortest form that reads back).
fn fmt_setting(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Checks that a `claims.json` read back is consistent: no claim id twice, no seed twice within
/// a claim, every seed's `passed` agreeing with its value and the threshold (a censored or
/// missing value never passes), and the claim's `passed` agreeing with its seeds and with its
/// worst value. The error names the claim and what contradicts what.
pub fn check_consistent(claims: &[ClaimResult]) -> std::result::Result<(), String> {
    let mut ids = std::collections::BTreeSet::new();
    for c in claims {
        if !ids.insert(c.id.as_str()) {
            return Err(format!("lists claim {} twice", c.id));
        }
        let mut seeds = std::collections::BTreeSet::new();
        for p in &c.per_seed {
            if !seeds.insert(p.seed) {
                return Err(format!("claim {}: lists seed {} twice", c.id, p.seed));
            }
            let holds = !p.censored && p.value.is_some_and(|v| c.comparison.holds(v, c.threshold));
            if p.passed != holds {
                return Err(format!(
                    "claim {}, seed {}: `passed` is {} but value {}{} {} {} {}",
                    c.id,
                    p.seed,
                    p.passed,
                    p.value.map(fmt_value).unwrap_or_else(|| "null".into()),
                    if p.censored { " (censored)" } else { "" },
                    if holds { "meets" } else { "does not meet" },
                    c.comparison.as_str(),
                    fmt_value(c.threshold)
                ));
            }
        }
        let all = !c.per_seed.is_empty() && c.per_seed.iter().all(|p| p.passed);
        if c.passed != all {
            return Err(format!(
                "claim {}: `passed` is {} but its seeds say {}",
                c.id, c.passed, all
            ));
        }
        if let Some(v) = c.value {
            if c.passed && !c.comparison.holds(v, c.threshold) {
                return Err(format!(
                    "claim {}: `passed` is true but its value {} does not meet {} {}",
                    c.id,
                    fmt_value(v),
                    c.comparison.as_str(),
                    fmt_value(c.threshold)
                ));
            }
        }
    }
    Ok(())
}

/// Reads a `claims.json` written by `run` and checks it with [`check_consistent`].
pub fn read_json(path: &std::path::Path) -> super::Result<Vec<ClaimResult>> {
    let text = super::read_file(path)?;
    let claims: Vec<ClaimResult> =
        serde_json::from_str(&text).map_err(|source| super::ExperimentError::BadJson {
            path: path.to_path_buf(),
            what: "a claims.json written by `run`",
            source,
        })?;
    check_consistent(&claims).map_err(|reason| super::ExperimentError::InconsistentClaims {
        path: path.to_path_buf(),
        reason,
    })?;
    Ok(claims)
}

/// Joins per-seed notes: a note shared by every seed is written once.
fn join_notes(notes: &[(u64, String)], n_seeds: usize) -> String {
    if notes.is_empty() {
        return String::new();
    }
    let first = &notes[0].1;
    if notes.len() == n_seeds && notes.iter().all(|(_, n)| n == first) {
        return first.clone();
    }
    notes
        .iter()
        .map(|(s, n)| format!("seed {s}: {n}"))
        .collect::<Vec<_>>()
        .join("; ")
}

/// Formats a value compactly for tables (4 significant digits).
pub fn fmt_value(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.3e}")
    }
}

/// The claims table printed after a run. A `reference` column appears when some claim has
/// reference values (e.g. the true model's), each `label value` (worst over its seeds).
pub fn format_table(results: &[ClaimResult]) -> String {
    let with_refs = results.iter().any(|r| !r.references.is_empty());
    let mut header = vec![
        "id",
        "what",
        "value (worst)",
        "range over seeds",
        "threshold",
        "result",
    ];
    if with_refs {
        header.push("reference (worst)");
    }
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|r| {
            let mut row = vec![
                r.id.clone(),
                r.description.clone(),
                match r.value {
                    Some(v) if r.per_seed.iter().any(|p| p.censored) => {
                        format!("{} (censored)", fmt_value(v))
                    }
                    Some(v) => fmt_value(v),
                    None => "-".into(),
                },
                r.range
                    .map(|[a, b]| format!("[{}, {}]", fmt_value(a), fmt_value(b)))
                    .unwrap_or_else(|| "-".into()),
                format!("{} {}", r.comparison.as_str(), fmt_value(r.threshold)),
                if r.passed {
                    "PASS".into()
                } else {
                    "FAIL".into()
                },
            ];
            if with_refs {
                row.push(
                    r.references
                        .iter()
                        .map(|x| format!("{} {}", x.label, fmt_value(x.value)))
                        .collect::<Vec<_>>()
                        .join("; "),
                );
            }
            row
        })
        .collect();
    let mut out = crate::util::text_table(&header, &rows);
    for r in results.iter().filter(|r| !r.note.is_empty()) {
        out.push_str(&format!("  note {}: {}\n", r.id, r.note));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn claim(cmp: Comparison, t: f64) -> BTreeMap<String, ClaimSpec> {
        let mut m = BTreeMap::new();
        m.insert(
            "C1".to_string(),
            ClaimSpec {
                description: "d".into(),
                threshold: t,
                comparison: cmp,
                paper: None,
                metric: None,
                quantity: None,
            },
        );
        m
    }

    fn seeds(vals: &[Option<f64>]) -> Vec<SeedClaims> {
        vals.iter()
            .enumerate()
            .map(|(i, v)| {
                let mut s = SeedClaims {
                    seed: i as u64,
                    ..Default::default()
                };
                if let Some(v) = v {
                    s.values.insert("C1".into(), *v);
                }
                s
            })
            .collect()
    }

    #[test]
    fn passes_only_if_every_seed_passes_and_reports_worst_case() {
        let r = &evaluate(&claim(Comparison::Lt, 1.0), &seeds(&[Some(0.2), Some(0.5)]))[0];
        assert!(r.passed);
        assert_eq!(r.value, Some(0.5));
        assert_eq!(r.range, Some([0.2, 0.5]));
        let r = &evaluate(&claim(Comparison::Lt, 1.0), &seeds(&[Some(0.2), Some(1.0)]))[0];
        assert!(!r.passed);
        assert_eq!(r.value, Some(1.0));
        assert!(!r.per_seed[1].passed && r.per_seed[0].passed);
        let r = &evaluate(
            &claim(Comparison::Ge, 0.9),
            &seeds(&[Some(0.95), Some(0.91)]),
        )[0];
        assert!(r.passed);
        assert_eq!(r.value, Some(0.91));
    }

    #[test]
    fn unmeasured_or_nan_fails_with_a_note() {
        let r = &evaluate(&claim(Comparison::Lt, 1.0), &seeds(&[Some(0.2), None]))[0];
        assert!(!r.passed);
        assert_eq!(r.value, None);
        assert!(r.note.contains("seed 1: not measured"), "{}", r.note);
        let r = &evaluate(&claim(Comparison::Lt, 1.0), &seeds(&[Some(f64::NAN)]))[0];
        assert!(!r.passed);
        assert!(r.note.contains("not finite"));
    }

    #[test]
    fn claims_table_layout() {
        let mut specs = claim(Comparison::Lt, 1.0);
        specs.get_mut("C1").unwrap().description = "error small".into();
        let r = evaluate(&specs, &seeds(&[Some(0.25), Some(1.5)]));
        let t = format_table(&r);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(
            lines[0],
            "id  what         value (worst)  range over seeds  threshold  result"
        );
        assert_eq!(
            lines[2],
            "C1  error small  1.5            [0.25, 1.5]       < 1        FAIL"
        );
    }

    #[test]
    fn comparisons() {
        assert!(Comparison::Le.holds(1.0, 1.0));
        assert!(!Comparison::Lt.holds(1.0, 1.0));
        assert!(Comparison::Ge.holds(1.0, 1.0));
        assert!(!Comparison::Gt.holds(f64::NAN, 0.0));
        for s in ["<", "<=", ">", ">="] {
            assert_eq!(Comparison::parse(s).unwrap().as_str(), s);
        }
        assert_eq!(fmt_value(0.12345), "0.1235");
        assert_eq!(fmt_value(12.0), "12");
    }
}
