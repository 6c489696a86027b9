//! The arms of a comparison, read from what `run`, `sweep` and `merge` wrote: a run directory
//! (one arm), a sweep or merged directory (one arm per cell, labelled by its axis values), or
//! `DIR@cell` (one cell of a sweep).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::experiment::claims::ClaimSpec;
use crate::experiment::identity::InputFile;
use crate::experiment::provenance::Provenance;
use crate::experiment::spec::Spec;
use crate::experiment::sweep::{self, CellStatus, SweepMeta};
use crate::experiment::table::{parse_f64, Csv};
use crate::experiment::{read_file, ExperimentError, Result};

/// One seed of an arm.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedResult {
    /// The seed.
    pub seed: u64,
    /// Whether the seed ran (a failed sweep cell has no values and passes no claim).
    pub ok: bool,
    /// Metrics (a non-finite or missing value is NaN).
    pub metrics: BTreeMap<String, f64>,
    /// Claims: the value and whether it passed, per claim id.
    pub claims: BTreeMap<String, SeedClaim>,
}

/// One claim on one seed of an arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedClaim {
    /// The value (NaN when not measured).
    pub value: f64,
    /// Whether the seed passed the claim.
    pub passed: bool,
    /// The value is censored: the measure's "never" value (a bound, not a measurement).
    pub censored: bool,
}

/// Where an arm's results come from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmKind {
    /// A run directory (`sensorimotor run`).
    Run,
    /// A cell of a sweep or merged directory.
    Cell,
}

/// One arm of a comparison: the seeds of one configuration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Arm {
    /// Its label in tables and `--against` (unique within a comparison).
    pub label: String,
    /// Run or sweep cell.
    pub kind: ArmKind,
    /// The directory it was read from.
    pub source: PathBuf,
    /// The experiment.
    pub experiment: String,
    /// The sweep cell's key (`key=value,...`; empty for a run or a sweep without axes).
    pub cell: String,
    /// The cell's axis values (key → TOML literal; empty for a run).
    pub params: BTreeMap<String, String>,
    /// Seeds, ascending.
    #[serde(skip)]
    pub seeds: Vec<SeedResult>,
    /// The claims as declared in the spec (thresholds and comparisons).
    #[serde(skip)]
    pub claim_specs: BTreeMap<String, ClaimSpec>,
    /// The files the results depend on (the model), by path and SHA-256.
    pub inputs: Vec<InputFile>,
    /// The crate version that computed them ("" when not recorded).
    pub crate_version: String,
}

impl Arm {
    /// The seeds, ascending.
    pub fn seed_list(&self) -> Vec<u64> {
        self.seeds.iter().map(|s| s.seed).collect()
    }
}

fn bad(arg: &str, reason: impl Into<String>) -> ExperimentError {
    ExperimentError::BadArm {
        arg: arg.to_string(),
        reason: reason.into(),
    }
}

/// Whether `dir` is a sweep or merged directory (`cells/` and `sweep.toml` or `merge.toml`).
pub fn is_sweep_dir(dir: &Path) -> bool {
    dir.join("cells").is_dir()
        && (dir.join("sweep.toml").is_file() || dir.join("merge.toml").is_file())
}

/// Whether `dir` is a run directory (`provenance.toml` and `metrics.csv`).
pub fn is_run_dir(dir: &Path) -> bool {
    dir.join("provenance.toml").is_file() && dir.join("metrics.csv").is_file()
}

/// The arms an argument names: a run directory, a sweep directory (every cell), or `DIR@cell`.
pub fn load(arg: &str) -> Result<Vec<Arm>> {
    let path = Path::new(arg);
    if path.is_dir() {
        if is_sweep_dir(path) {
            return load_sweep(arg, path);
        }
        if is_run_dir(path) {
            return Ok(vec![load_run(arg, path)?]);
        }
        return Err(bad(
            arg,
            "is neither a run directory (provenance.toml, metrics.csv, claims.json) nor a sweep directory (cells/ and sweep.toml or merge.toml); give a run directory (runs/<experiment>/<run-id>), a sweep directory, or DIR@cell",
        ));
    }
    // `DIR@cell`: the first `@` after which a sweep directory ends (a cell key may hold `@`).
    for (i, _) in arg.match_indices('@') {
        let dir = Path::new(&arg[..i]);
        if dir.is_dir() && is_sweep_dir(dir) {
            let want = &arg[i + 1..];
            let arms = load_sweep(arg, dir)?;
            let labels: Vec<String> = arms.iter().map(|a| a.cell.clone()).collect();
            let hits: Vec<Arm> = arms
                .into_iter()
                .filter(|a| names_cell(want, &a.cell))
                .collect();
            return match hits.len() {
                1 => Ok(hits),
                0 => Err(bad(
                    arg,
                    format!(
                        "{} has no cell `{want}`; its cells: {}",
                        dir.display(),
                        labels.join(" | ")
                    ),
                )),
                n => Err(bad(
                    arg,
                    format!(
                        "`{want}` names {n} cells of {}: {}; give more of the axis values",
                        dir.display(),
                        hits.iter()
                            .map(|a| a.cell.as_str())
                            .collect::<Vec<_>>()
                            .join(" | ")
                    ),
                )),
            };
        }
    }
    Err(bad(
        arg,
        "no such directory; give a run directory, a sweep directory, or SWEEP_DIR@cell",
    ))
}

/// Whether `want` names the cell `key`: the key itself, or some of its `key=value` pairs
/// (string quotes optional: `kind=gp` for `kind="gp"`).
fn names_cell(want: &str, key: &str) -> bool {
    if want == key || unquoted(key) == want {
        return true;
    }
    let have = unquoted(key);
    let pairs: Vec<&str> = have.split(',').collect();
    !want.is_empty() && unquoted(want).split(',').all(|w| pairs.contains(&w))
}

/// A cell key with TOML's string quotes removed (`kind="gp"` → `kind=gp`), as a shell user
/// types it.
pub fn unquoted(key: &str) -> String {
    key.replace('"', "")
}

/// The claims declared in a directory's `spec.resolved.toml` (none if it has none).
fn claim_specs(arg: &str, dir: &Path) -> Result<BTreeMap<String, ClaimSpec>> {
    let p = dir.join("spec.resolved.toml");
    if !p.is_file() {
        return Err(bad(
            arg,
            format!(
                "{} lacks spec.resolved.toml (every run, sweep and merge writes one): is it complete?",
                dir.display()
            ),
        ));
    }
    Ok(Spec::load(&p)?.claims)
}

/// The input files and crate version in the identity header of a `spec.resolved.toml`
/// (`# input <path> sha256:<hex>`, `# identity <hash> (..., sensorimotor <version>)`).
fn header_identity(text: &str) -> (Vec<InputFile>, String) {
    let mut inputs = Vec::new();
    let mut version = String::new();
    for line in text.lines().take_while(|l| l.starts_with('#')) {
        if let Some(rest) = line.strip_prefix("# input ") {
            if let Some((path, sha)) = rest.rsplit_once(" sha256:") {
                inputs.push(InputFile {
                    path: path.to_string(),
                    sha256: sha.trim().to_string(),
                });
            }
        } else if line.starts_with("# identity ") {
            if let Some(v) = line.rsplit_once("sensorimotor ") {
                version = v.1.trim_end_matches(')').trim().to_string();
            }
        }
    }
    (inputs, version)
}

fn load_sweep(arg: &str, dir: &Path) -> Result<Vec<Arm>> {
    let specs = claim_specs(arg, dir)?;
    let (inputs, crate_version) = match read_file(&dir.join("sweep.toml"))
        .ok()
        .and_then(|t| toml::from_str::<SweepMeta>(&t).ok())
        .and_then(|m| m.identity)
    {
        Some(id) => (id.inputs, id.crate_version),
        None => header_identity(&read_file(&dir.join("spec.resolved.toml"))?),
    };
    let records = sweep::read_cells(dir)?;
    if records.is_empty() {
        return Err(bad(
            arg,
            format!(
                "{} holds no finished cell yet (cells/ is empty)",
                dir.display()
            ),
        ));
    }
    // One arm per cell key, in grid order.
    let mut by_cell: BTreeMap<(usize, String), Vec<&sweep::CellRecord>> = BTreeMap::new();
    for (_, r) in &records {
        by_cell
            .entry((r.cell_index, r.cell.clone()))
            .or_default()
            .push(r);
    }
    let mut arms = Vec::new();
    let mut experiment: Option<&str> = None;
    for ((_, cell), recs) in &by_cell {
        let first = recs[0];
        if let Some(e) = experiment.filter(|e| *e != first.experiment) {
            return Err(bad(
                arg,
                format!(
                    "{} holds cells of two experiments (`{e}`, `{}`)",
                    dir.display(),
                    first.experiment
                ),
            ));
        }
        experiment = Some(&first.experiment);
        let mut seeds: Vec<SeedResult> = Vec::new();
        for r in recs {
            if seeds.iter().any(|s| s.seed == r.seed) {
                return Err(bad(
                    arg,
                    format!(
                        "{} holds two cell files for cell `{cell}` seed {}; remove the stale one (or merge the shards with `sensorimotor merge`)",
                        dir.display(),
                        r.seed
                    ),
                ));
            }
            seeds.push(SeedResult {
                seed: r.seed,
                ok: r.status == CellStatus::Ok,
                metrics: r
                    .metrics
                    .iter()
                    .map(|(k, v)| (k.clone(), v.unwrap_or(f64::NAN)))
                    .collect(),
                claims: r
                    .claims
                    .iter()
                    .map(|(k, c)| {
                        (
                            k.clone(),
                            SeedClaim {
                                value: c.value.unwrap_or(f64::NAN),
                                passed: c.passed,
                                censored: c.censored,
                            },
                        )
                    })
                    .collect(),
            });
        }
        seeds.sort_by_key(|s| s.seed);
        let label = if cell.is_empty() {
            dir_name(dir)
        } else {
            cell.clone()
        };
        arms.push(Arm {
            label,
            kind: ArmKind::Cell,
            source: dir.to_path_buf(),
            experiment: first.experiment.clone(),
            cell: cell.clone(),
            params: first.params.clone(),
            seeds,
            claim_specs: specs.clone(),
            inputs: inputs.clone(),
            crate_version: crate_version.clone(),
        });
    }
    Ok(arms)
}

/// The last component of a directory's name (`.` for none).
pub(crate) fn dir_name(dir: &Path) -> String {
    crate::util::canonical_path(dir)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| ".".into())
}

fn load_run(arg: &str, dir: &Path) -> Result<Arm> {
    let prov_path = dir.join("provenance.toml");
    let prov: Provenance = toml::from_str(&read_file(&prov_path)?).map_err(|e| {
        bad(
            arg,
            format!(
                "{}: not a provenance.toml written by `run` ({})",
                prov_path.display(),
                e.message().trim()
            ),
        )
    })?;
    let specs = claim_specs(arg, dir)?;
    let metrics_path = dir.join("metrics.csv");
    let csv = Csv::read(&metrics_path)?;
    let seed_col = csv
        .index("seed")
        .ok_or_else(|| bad(arg, format!("{}: no `seed` column", metrics_path.display())))?;
    let mut seeds: Vec<SeedResult> = Vec::new();
    for row in &csv.rows {
        let seed: u64 = row
            .get(seed_col)
            .and_then(|s| s.trim().parse().ok())
            .ok_or_else(|| {
                bad(
                    arg,
                    format!(
                        "{}: a row whose seed is not a number",
                        metrics_path.display()
                    ),
                )
            })?;
        if seeds.iter().any(|s| s.seed == seed) {
            return Err(bad(
                arg,
                format!("{}: seed {seed} appears twice", metrics_path.display()),
            ));
        }
        let mut metrics = BTreeMap::new();
        for (i, name) in csv.columns.iter().enumerate() {
            if i == seed_col {
                continue;
            }
            let cell = row.get(i).map(String::as_str).unwrap_or("");
            let v = parse_f64(cell).ok_or_else(|| {
                bad(
                    arg,
                    format!(
                        "{}: seed {seed}, `{name}` = `{cell}` is not a number",
                        metrics_path.display()
                    ),
                )
            })?;
            metrics.insert(name.clone(), v);
        }
        seeds.push(SeedResult {
            seed,
            ok: true,
            metrics,
            claims: BTreeMap::new(),
        });
    }
    let claims_path = dir.join("claims.json");
    let claims = crate::experiment::claims::read_json(&claims_path)?;
    for c in &claims {
        for v in &c.per_seed {
            let Some(s) = seeds.iter_mut().find(|s| s.seed == v.seed) else {
                return Err(bad(
                    arg,
                    format!(
                        "{}: claim {} has seed {}, which metrics.csv lacks",
                        claims_path.display(),
                        c.id,
                        v.seed
                    ),
                ));
            };
            s.claims.insert(
                c.id.clone(),
                SeedClaim {
                    value: v.value.unwrap_or(f64::NAN),
                    passed: v.passed,
                    censored: v.censored,
                },
            );
        }
    }
    seeds.sort_by_key(|s| s.seed);
    Ok(Arm {
        label: dir_name(dir),
        kind: ArmKind::Run,
        source: dir.to_path_buf(),
        experiment: prov.experiment,
        cell: String::new(),
        params: BTreeMap::new(),
        seeds,
        claim_specs: specs,
        inputs: prov.inputs,
        crate_version: prov.crate_version,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_header_is_read_back() {
        let text = "# Resolved spec\n# input /m/a b.xml sha256:abc123\n# identity 0011 (experiment, this spec, the inputs above, sensorimotor 0.1.0)\nname = \"x\"\n# input /not/header sha256:zzz\n";
        let (inputs, v) = header_identity(text);
        assert_eq!(
            inputs,
            vec![InputFile {
                path: "/m/a b.xml".into(),
                sha256: "abc123".into()
            }]
        );
        assert_eq!(v, "0.1.0");
        assert_eq!(unquoted("kind=\"gp\",n=3"), "kind=gp,n=3");
        assert!(names_cell("n=3", "kind=\"gp\",n=3"));
        assert!(names_cell("kind=gp", "kind=\"gp\",n=3"));
        assert!(!names_cell("n=4", "kind=\"gp\",n=3"));
        assert!(!names_cell("n=", "kind=\"gp\",n=3"));
    }
}
