//! `compare` and `plot SWEEP_DIR` on small sweeps of `learning` made here (one target, a few
//! seeds: seconds each), the statistics on hand-made sets with known p-values, and bad input.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use assert_cmd::Command;
use sensorimotor::experiment::sweep::{self, SweepOptions};
use sensorimotor::experiment::table::Csv;
use sensorimotor::experiment::{Registry, Spec};
use sensorimotor::util::stats;

use super::common::root;

/// The sweeps every test here reads, made once per test binary.
struct Fixture {
    /// `agent.babble_samples=10,20`, seeds 0..10: two cells that share every seed (one axis).
    one_axis: PathBuf,
    /// `agent.babble_samples=10,20` x `agent.select.starts=1,3`, seeds 0..2 (two axes).
    two_axes: PathBuf,
    /// `agent.babble_samples=10`, seeds 10..12: no seed in common with the others.
    other_seeds: PathBuf,
}

/// A cheap `learning`: one target of a few iterations after the babbling.
const CHEAP: [&str; 2] = ["targets.count=1", "targets.iterations=6"];

fn run_sweep(out: &Path, axes: &[&str], seeds: Vec<u64>) {
    let spec = Spec::load(&root().join("experiments/learning.toml")).unwrap();
    let registry = sensorimotor::studies::register(Registry::new());
    let opts = SweepOptions {
        axes: axes
            .iter()
            .chain(CHEAP.iter())
            .map(|a| a.to_string())
            .collect(),
        seeds,
        jobs: Some(2),
        out: Some(out.to_path_buf()),
        progress: sensorimotor::experiment::progress::ProgressMode::Quiet,
        base_dir: root(),
        ..SweepOptions::default()
    };
    let r = sweep::sweep(&spec, &registry, &opts).unwrap();
    assert_eq!(r.failed, 0, "{:?}", r.records);
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        // One fixed directory, remade by each run of the tests (no leftovers pile up).
        let base = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("compare-fixture");
        let _ = std::fs::remove_dir_all(&base);
        let f = Fixture {
            one_axis: base.join("one_axis"),
            two_axes: base.join("two_axes"),
            other_seeds: base.join("other_seeds"),
        };
        run_sweep(
            &f.one_axis,
            &["agent.babble_samples=10,20"],
            (0..10).collect(),
        );
        run_sweep(
            &f.two_axes,
            &["agent.babble_samples=10,20", "agent.select.starts=1,3"],
            vec![0, 1],
        );
        run_sweep(&f.other_seeds, &["agent.babble_samples=10"], vec![10, 11]);
        f
    })
}

fn bin() -> Command {
    let mut c = Command::cargo_bin("sensorimotor").unwrap();
    c.current_dir(root());
    c
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// `comparison.csv` as (metric, arm) → column → cell.
fn comparison(dir: &Path) -> BTreeMap<(String, String), BTreeMap<String, String>> {
    let c = Csv::read(&dir.join("comparison.csv")).unwrap();
    c.rows
        .iter()
        .map(|r| {
            let m: BTreeMap<String, String> =
                c.columns.iter().cloned().zip(r.iter().cloned()).collect();
            ((m["metric"].clone(), m["arm"].clone()), m)
        })
        .collect()
}

/// Per-seed values of `column` for the rows of `summary.csv` whose `param_<key>` is `value`.
fn summary_values(dir: &Path, key: &str, value: &str, column: &str) -> BTreeMap<u64, f64> {
    let c = Csv::read(&dir.join("summary.csv")).unwrap();
    let (p, seed, col) = (
        c.index(&format!("param_{key}")).unwrap(),
        c.index("seed").unwrap(),
        c.index(column).unwrap(),
    );
    c.rows
        .iter()
        .filter(|r| r[p] == value)
        .map(|r| (r[seed].parse().unwrap(), r[col].parse().unwrap()))
        .collect()
}

fn num(m: &BTreeMap<String, String>, k: &str) -> f64 {
    m[k].parse().unwrap_or_else(|_| panic!("{k} = {:?}", m[k]))
}

#[test]
fn paired_difference_is_the_mean_of_the_per_seed_differences() {
    let f = fixture();
    let out = tempfile::tempdir().unwrap();
    let o = bin()
        .args(["compare", &s(&f.one_axis), "--metric", "tracking_err_*"])
        .args(["--out", &s(out.path())])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("reference `agent.babble_samples=10`"),
        "{stdout}"
    );
    let rows = comparison(out.path());
    let arm = "agent.babble_samples=20".to_string();
    for (metric, column) in [
        ("C1", "claim_C1"),
        ("C3", "claim_C3"),
        ("tracking_err_mean_rad", "tracking_err_mean_rad"),
    ] {
        let a = summary_values(&f.one_axis, "agent.babble_samples", "10", column);
        let b = summary_values(&f.one_axis, "agent.babble_samples", "20", column);
        let diffs: Vec<f64> = a.iter().map(|(s, x)| b[s] - x).collect();
        let expect = diffs.iter().sum::<f64>() / diffs.len() as f64;
        let row = &rows[&(metric.to_string(), arm.clone())];
        assert_eq!(row["pairing"], "paired", "{row:?}");
        assert_eq!(row["n_shared"], "10");
        // The p-values are those of the per-seed differences.
        assert_eq!(num(row, "p_sign"), stats::sign_test(&diffs).p);
        assert_eq!(
            num(row, "p_wilcoxon"),
            stats::wilcoxon_signed_rank(&diffs).p
        );
        if metric == "C3" {
            // Censored in this fixture (a target that never settled in six iterations): no
            // mean difference (`censored_claims_report_the_median_not_the_mean`).
            assert_eq!(row["diff_mean"], "", "{row:?}");
            continue;
        }
        let got = num(row, "diff_mean");
        assert!(
            (got - expect).abs() <= 1e-12 * expect.abs().max(1.0),
            "{metric}: {got} vs {expect}"
        );
        let (lo, hi) = (num(row, "diff_ci95_lo"), num(row, "diff_ci95_hi"));
        assert!(lo <= got && got <= hi, "{metric}: {lo} {got} {hi}");
        let reference = &rows[&(metric.to_string(), "agent.babble_samples=10".to_string())];
        assert_eq!(reference["pairing"], "reference");
        assert_eq!(reference["resamples"], "10000");
        assert_eq!(reference["bootstrap_seed"], "0");
    }
    for f in [
        "comparison.md",
        "comparison.json",
        "compare_claim_C3.svg",
        "compare_claim_C3.png",
    ] {
        assert!(out.path().join(f).is_file(), "{f} missing");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("comparison.json")).unwrap())
            .unwrap();
    assert_eq!(json["statistics"]["resamples"], 10000);
    assert_eq!(json["arms"].as_array().unwrap().len(), 2);
    // Same inputs, same files.
    let again = tempfile::tempdir().unwrap();
    bin()
        .args(["compare", &s(&f.one_axis), "--metric", "tracking_err_*"])
        .args(["--out", &s(again.path())])
        .assert()
        .success();
    assert_eq!(
        std::fs::read(out.path().join("comparison.csv")).unwrap(),
        std::fs::read(again.path().join("comparison.csv")).unwrap()
    );
}

#[test]
fn the_interval_widens_when_seeds_are_dropped() {
    let f = fixture();
    // Seeds 0 to 4 of every cell, and the same five seeds each counted twice (copied as seeds 5
    // to 9): the same spread, half the seeds, so the intervals must be wider. (Dropping five
    // real seeds need not widen them: the dropped seeds may be the ones that spread.)
    let d = tempfile::tempdir().unwrap();
    let fewer = d.path().join("fewer");
    let doubled = d.path().join("doubled");
    for dir in [&fewer, &doubled] {
        std::fs::create_dir_all(dir.join("cells")).unwrap();
        for name in ["sweep.toml", "spec.resolved.toml"] {
            std::fs::copy(f.one_axis.join(name), dir.join(name)).unwrap();
        }
    }
    for e in std::fs::read_dir(f.one_axis.join("cells")).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_str().unwrap().to_string();
        let Some(k) = (0..5).find(|k| name.ends_with(&format!("-seed{k}.json"))) else {
            continue;
        };
        std::fs::copy(&p, fewer.join("cells").join(&name)).unwrap();
        std::fs::copy(&p, doubled.join("cells").join(&name)).unwrap();
        let mut cell: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        cell["seed"] = serde_json::json!(k + 5);
        let copy = name.replace(&format!("-seed{k}.json"), &format!("-seed{}.json", k + 5));
        std::fs::write(doubled.join("cells").join(copy), cell.to_string()).unwrap();
    }
    let width = |dir: &Path| {
        let out = tempfile::tempdir().unwrap();
        bin()
            .args(["compare", &s(dir), "--metric", "tracking_err_mean_rad"])
            .args(["--out", &s(out.path())])
            .assert()
            .success();
        let rows = comparison(out.path());
        let r = &rows[&(
            "tracking_err_mean_rad".to_string(),
            "agent.babble_samples=20".to_string(),
        )];
        let n = r["n_shared"].clone();
        (
            num(r, "ci95_hi") - num(r, "ci95_lo"),
            num(r, "diff_ci95_hi") - num(r, "diff_ci95_lo"),
            n,
        )
    };
    let (all, all_diff, n_all) = width(&doubled);
    let (few, few_diff, n_few) = width(&fewer);
    assert_eq!((n_all.as_str(), n_few.as_str()), ("10", "5"));
    assert!(
        few > all,
        "interval of the mean: {few} (5 seeds) vs {all} (10 seeds)"
    );
    assert!(
        few_diff > all_diff,
        "interval of the difference: {few_diff} (5 seeds) vs {all_diff} (10 seeds)"
    );
}

#[test]
fn sign_and_signed_rank_tests_on_a_hand_made_set() {
    // Differences 1.5, -0.5, 2, 3, 0, 4, 5, 6: the zero is dropped, 6 of 7 are positive.
    // Sign test: 2 (1 + 7) / 2^7 = 0.125. Signed ranks: the negative one has rank 1, so
    // P(W- <= 1) = 2 / 2^7 and the two-sided p = 4 / 128 = 0.03125 (scipy.stats.wilcoxon agrees).
    let d = [1.5, -0.5, 2.0, 3.0, 0.0, 4.0, 5.0, 6.0];
    let t = stats::sign_test(&d);
    assert_eq!((t.n, t.positive), (7, 6));
    assert!((t.p - 0.125).abs() < 1e-12, "{}", t.p);
    let w = stats::wilcoxon_signed_rank(&d);
    assert!(w.exact && (w.p - 0.03125).abs() < 1e-12, "{w:?}");
    // Ten differences of one sign: both tests give 2 / 2^10.
    let ten = [0.3; 10];
    assert!((stats::sign_test(&ten).p - 2.0 / 1024.0).abs() < 1e-12);
    assert!((stats::wilcoxon_signed_rank(&ten).p - 2.0 / 1024.0).abs() < 1e-12);
}

#[test]
fn arms_without_shared_seeds_are_compared_unpaired() {
    let f = fixture();
    let a = format!(
        "{}@agent.babble_samples=10,agent.select.starts=3",
        s(&f.two_axes)
    );
    let out = tempfile::tempdir().unwrap();
    let o = bin()
        .args(["compare", &a, &s(&f.other_seeds)])
        .args(["--metric", "tracking_err_mean_rad", "--out", &s(out.path())])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("unpaired"), "{stdout}");
    let rows = comparison(out.path());
    let other: Vec<&BTreeMap<String, String>> = rows
        .values()
        .filter(|r| r["pairing"] != "reference")
        .collect();
    assert!(!other.is_empty());
    for r in other {
        assert_eq!(r["pairing"], "unpaired", "{r:?}");
        assert_eq!(r["n_shared"], "");
        assert_eq!(r["p_wilcoxon"], "");
        assert_eq!(r["p_sign"], "");
        let reference = &rows[&(r["metric"].clone(), r["reference"].clone())];
        if [r, reference]
            .iter()
            .any(|x| x["n_censored"].parse::<usize>().unwrap_or(0) > 0)
        {
            // A censored value in either arm: no difference of means.
            assert_eq!(r["diff_mean"], "", "{r:?}");
            continue;
        }
        let expect = num(r, "mean") - num(reference, "mean");
        assert!((num(r, "diff_mean") - expect).abs() < 1e-12, "{r:?}");
    }
}

/// Per-seed `censored` flags of a claim in the cell files of the cell whose `param_<key>` is
/// `value`.
fn censored_seeds(dir: &Path, key: &str, value: &str, claim: &str) -> usize {
    std::fs::read_dir(dir.join("cells"))
        .unwrap()
        .map(|e| {
            let c: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(e.unwrap().path()).unwrap()).unwrap();
            c
        })
        .filter(|c| c["params"][key] == value)
        .filter(|c| c["claims"][claim]["censored"] == true)
        .count()
}

/// `compare DIR --out TMP` (every claim), which must succeed: the output folder and stdout.
fn compare_all(dir: &Path) -> (tempfile::TempDir, String) {
    let out = tempfile::tempdir().unwrap();
    let o = bin()
        .args(["compare", &s(dir), "--out", &s(out.path())])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (out, String::from_utf8_lossy(&o.stdout).into_owned())
}

#[test]
fn censored_claims_report_the_median_not_the_mean() {
    // In this cheap fixture C3 (iterations to settle, `iterations + 1` = never) is censored on
    // every seed of babble_samples=10 and on some of babble_samples=20.
    let f = fixture();
    let c10 = censored_seeds(&f.one_axis, "agent.babble_samples", "10", "C3");
    let c20 = censored_seeds(&f.one_axis, "agent.babble_samples", "20", "C3");
    assert!(
        c10 > 0 && c20 > 0,
        "the fixture has no censored C3: {c10} {c20}"
    );
    let (out, stdout) = compare_all(&f.one_axis);
    let rows = comparison(out.path());
    for (value, censored) in [("10", c10), ("20", c20)] {
        let r = &rows[&("C3".to_string(), format!("agent.babble_samples={value}"))];
        assert_eq!(r["n_censored"], censored.to_string(), "{r:?}");
        // No mean, std or interval of bounds; the median and the pass rate remain.
        for k in ["mean", "std", "ci95_lo", "ci95_hi"] {
            assert_eq!(r[k], "", "{k}: {r:?}");
        }
        let xs: Vec<f64> = summary_values(&f.one_axis, "agent.babble_samples", value, "claim_C3")
            .into_values()
            .collect();
        assert_eq!(num(r, "median"), stats::median(&xs), "{r:?}");
        assert!(!r["pass_rate"].is_empty());
        let line = stdout
            .lines()
            .find(|l| l.starts_with("C3 ") && l.contains(&format!("agent.babble_samples={value} ")))
            .unwrap_or_else(|| panic!("{stdout}"));
        assert!(
            line.contains(&format!("({censored} censored)")) && line.contains("n/a (censored)"),
            "{line}"
        );
    }
    // Its figure draws the medians, and says so.
    let svg = std::fs::read_to_string(out.path().join("compare_claim_C3.svg")).unwrap();
    assert!(svg.contains("median over seeds (censored values"), "{svg}");
    // An uncensored claim keeps its mean.
    let c1 = &rows[&("C1".to_string(), "agent.babble_samples=10".to_string())];
    assert_eq!(c1["n_censored"], "0");
    assert!(!c1["mean"].is_empty() && !c1["ci95_lo"].is_empty());
    // The sweep's own aggregates say the same.
    let wide = Csv::read(&f.one_axis.join("aggregate.csv")).unwrap();
    let cell = wide
        .strings("param_agent.babble_samples")
        .unwrap()
        .iter()
        .position(|v| v == "10")
        .unwrap();
    assert_eq!(wide.strings("claim_C3_mean").unwrap()[cell], "");
    assert_eq!(
        wide.strings("claim_C3_n_censored").unwrap()[cell],
        c10.to_string()
    );
    assert_eq!(
        wide.strings("claim_C3_median").unwrap()[cell],
        rows[&("C3".to_string(), "agent.babble_samples=10".to_string())]["median"]
    );
}

/// `comparison.csv` as (metric, arm) → column → cell.
type Rows = BTreeMap<(String, String), BTreeMap<String, String>>;

/// `compare DIR --metric tracking_err_mean_rad --out TMP`, which must succeed: the output folder
/// and its `comparison.csv`.
fn compare_tracking_error(dir: &Path) -> (tempfile::TempDir, Rows) {
    let out = tempfile::tempdir().unwrap();
    bin()
        .args(["compare", &s(dir), "--metric", "tracking_err_mean_rad"])
        .args(["--out", &s(out.path())])
        .assert()
        .success();
    let rows = comparison(out.path());
    (out, rows)
}

#[test]
fn aggregate_compare_and_plot_give_one_interval() {
    // One method (the expanded percentile bootstrap at its default resamples and seed) for a
    // cell's interval wherever it is read: aggregate.csv, aggregate_long.csv and compare.
    let f = fixture();
    let (_out, rows) = compare_tracking_error(&f.one_axis);
    let long = Csv::read(&f.one_axis.join("aggregate_long.csv")).unwrap();
    let wide = Csv::read(&f.one_axis.join("aggregate.csv")).unwrap();
    let col = |name: &str| long.index(name).unwrap();
    for value in ["10", "20"] {
        let r = &rows[&(
            "tracking_err_mean_rad".to_string(),
            format!("agent.babble_samples={value}"),
        )];
        let l = long
            .rows
            .iter()
            .find(|x| {
                x[col("param_agent.babble_samples")] == value
                    && x[col("metric")] == "tracking_err_mean_rad"
            })
            .unwrap();
        let w = wide
            .strings("param_agent.babble_samples")
            .unwrap()
            .iter()
            .position(|v| v == value)
            .unwrap();
        for end in ["ci95_lo", "ci95_hi"] {
            assert_eq!(l[col(end)], r[end], "{end}, cell {value}");
            assert_eq!(
                wide.strings(&format!("tracking_err_mean_rad_{end}"))
                    .unwrap()[w],
                r[end],
                "{end}, cell {value}"
            );
        }
        // And it is the bootstrap of the seeds' values, as `plot SWEEP_DIR` draws it.
        let xs: Vec<f64> = summary_values(
            &f.one_axis,
            "agent.babble_samples",
            value,
            "tracking_err_mean_rad",
        )
        .into_values()
        .collect();
        let (lo, hi) = stats::Bootstrap::default().mean_ci(&xs);
        assert!(
            (num(r, "ci95_lo") - lo).abs() <= 1e-12 * lo.abs().max(1e-300),
            "{lo}"
        );
        assert!(
            (num(r, "ci95_hi") - hi).abs() <= 1e-12 * hi.abs().max(1e-300),
            "{hi}"
        );
    }
}

#[test]
fn smallest_attainable_p_and_holm_are_reported() {
    let f = fixture();
    let (out, stdout) = compare_all(&f.two_axes);
    let c = Csv::read(&out.path().join("comparison.csv")).unwrap();
    let m = |r: &Vec<String>, k: &str| r[c.index(k).unwrap()].clone();
    let paired_claims: Vec<&Vec<String>> = c
        .rows
        .iter()
        .filter(|r| m(r, "kind") == "claim" && m(r, "pairing") == "paired")
        .collect();
    assert!(paired_claims.len() >= 6, "{:?}", c.rows);
    // Two seeds: whatever the differences, no p below 2 / 2^n, n <= 2 non-zero differences.
    for r in &paired_claims {
        let pmin: f64 = m(r, "p_min").parse().unwrap();
        let p: f64 = m(r, "p_sign").parse().unwrap();
        assert!(pmin >= 0.5 && p >= pmin, "{r:?}");
    }
    assert!(
        stdout.contains("the smallest p-value the exact tests can give is"),
        "{stdout}"
    );
    // Holm over the claims of the comparison, per test, beside the raw p.
    for (raw, adj) in [("p_wilcoxon", "p_wilcoxon_holm"), ("p_sign", "p_sign_holm")] {
        let ps: Vec<f64> = paired_claims
            .iter()
            .map(|r| m(r, raw).parse().unwrap())
            .collect();
        let want = stats::holm(&ps);
        for (r, w) in paired_claims.iter().zip(want) {
            assert_eq!(m(r, adj).parse::<f64>().unwrap(), w, "{r:?}");
        }
    }
    // Metric rows are not part of the family; JSON has the same fields.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("comparison.json")).unwrap())
            .unwrap();
    let row = json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["pairing"] == "paired" && r["kind"] == "claim")
        .unwrap();
    for k in [
        "p_min",
        "p_wilcoxon_holm",
        "p_sign_holm",
        "median",
        "n_censored",
    ] {
        assert!(row.get(k).is_some_and(|v| !v.is_null()), "{k}: {row}");
    }
    assert!(stdout.contains("p signed-rank Holm"), "{stdout}");
}

#[test]
fn holm_on_a_hand_made_family() {
    // Three claims' p-values 0.01, 0.04, 0.03: sorted 0.01 x 3, 0.03 x 2, 0.04 x 1 ->
    // 0.03, 0.06, max(0.06, 0.04) = 0.06.
    let a = stats::holm(&[0.01, 0.04, 0.03]);
    for (x, w) in a.iter().zip([0.03, 0.06, 0.06]) {
        assert!((x - w).abs() < 1e-12, "{a:?}");
    }
    // Five pairs: the exact tests cannot go below 0.0625.
    assert_eq!(stats::min_two_sided_p(5), 0.0625);
}

/// The text of every `<text>` element of an SVG.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

/// Every text of an SVG joined by spaces (a caption or key wrapped over lines reads as one).
fn svg_prose(svg: &str) -> String {
    svg_texts(svg).join(" ")
}

/// Summary markers (radius 5: a cell's or arm's mean or median, a pass rate, a difference) and
/// seed marks drawn as circles (radius 3: a seed's uncensored value) in an SVG.
fn marks(svg: &str) -> (usize, usize) {
    (
        svg.matches(r#"r="5""#).count(),
        svg.matches(r#"r="3""#).count(),
    )
}

/// Seeds of the cell whose `param_<key>` is `value` with a finite value of `column`.
fn finite_seeds(dir: &Path, key: &str, value: &str, column: &str) -> usize {
    summary_values(dir, key, value, column)
        .values()
        .filter(|v| v.is_finite())
        .count()
}

#[test]
fn plot_draws_a_one_axis_sweep() {
    let f = fixture();
    let out = tempfile::tempdir().unwrap();
    let o = bin()
        .args(["plot", &s(&f.one_axis), "--metric", "tracking_err_mean_rad"])
        .args(["--out", &s(out.path())])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (stem, column, quantity) in [
        ("sweep_claim_C1", "claim_C1", "babbling + first fit [s]"),
        ("sweep_claim_C2", "claim_C2", "decision time p99 / period"),
        ("sweep_claim_C3", "claim_C3", "worst settle iterations"),
        (
            "sweep_tracking_err_mean_rad",
            "tracking_err_mean_rad",
            "tracking_err_mean_rad",
        ),
    ] {
        assert!(
            out.path().join(format!("{stem}.png")).is_file(),
            "{stem}.png"
        );
        let svg = std::fs::read_to_string(out.path().join(format!("{stem}.svg"))).unwrap();
        let texts = svg_texts(&svg);
        let prose = svg_prose(&svg);
        assert!(
            texts.iter().any(|t| t == "agent.babble_samples"),
            "x label: {texts:?}"
        );
        // The y axis names the quantity (the claim's `quantity`, a metric's name), not the id.
        assert!(texts.iter().any(|t| t == quantity), "y label: {texts:?}");
        for tick in ["10", "20"] {
            assert!(texts.iter().any(|t| t == tick), "tick {tick}: {texts:?}");
        }
        // One summary per cell (a claim: its pass rate below, one more per cell) and every
        // seed's value beside it: a circle, or a cross when censored.
        let claim = stem.starts_with("sweep_claim");
        let (summaries, seeds) = marks(&svg);
        assert_eq!(summaries, if claim { 4 } else { 2 }, "{stem}");
        let censored = if stem == "sweep_claim_C3" {
            censored_seeds(&f.one_axis, "agent.babble_samples", "10", "C3")
                + censored_seeds(&f.one_axis, "agent.babble_samples", "20", "C3")
        } else {
            0
        };
        let finite = finite_seeds(&f.one_axis, "agent.babble_samples", "10", column)
            + finite_seeds(&f.one_axis, "agent.babble_samples", "20", column);
        assert_eq!(finite, 20, "{stem}: every seed measured it");
        assert_eq!(seeds, finite - censored, "{stem}: seed circles");
        if claim {
            assert!(texts.iter().any(|t| t == "pass rate"), "{texts:?}");
            assert!(prose.contains("95% Wilson score interval"), "{prose}");
            assert!(prose.contains("dashed red line: the threshold"), "{prose}");
        }
        // C3 is censored in this fixture: its medians are drawn, and the caption says so;
        // the others keep their means and intervals.
        let median = prose.contains("median over seeds (censored values");
        assert_eq!(median, stem == "sweep_claim_C3", "{stem}: {prose}");
        assert_eq!(
            prose.contains("crosses: censored seeds"),
            stem == "sweep_claim_C3",
            "{prose}"
        );
    }
}

#[test]
fn plot_draws_a_two_axis_sweep_as_small_multiples() {
    let f = fixture();
    let out = tempfile::tempdir().unwrap();
    bin()
        .args(["plot", &s(&f.two_axes), "--metric", "tracking_err_mean_rad"])
        .args(["--out", &s(out.path())])
        .assert()
        .success();
    let svg = std::fs::read_to_string(out.path().join("sweep_tracking_err_mean_rad.svg")).unwrap();
    let texts = svg_texts(&svg);
    // Both axes have two values: x is the first in key order, one panel per value of the other.
    for panel in ["agent.select.starts=1", "agent.select.starts=3"] {
        assert!(texts.iter().any(|t| t == panel), "panel {panel}: {texts:?}");
    }
    assert_eq!(
        texts
            .iter()
            .filter(|t| *t == "agent.babble_samples")
            .count(),
        2
    );
    assert_eq!(marks(&svg).0, 4);
    let c3 = std::fs::read_to_string(out.path().join("sweep_claim_C3.svg")).unwrap();
    assert_eq!(marks(&c3).0, 8);
    // The two value panels share their y axis: the same tick labels, at the same heights.
    let ticks = |svg: &str| -> Vec<Vec<(String, String)>> {
        // Per panel (split at the panels' titles), the y tick labels (right-anchored texts)
        // with their y positions.
        svg.split("agent.select.starts=")
            .skip(1)
            .map(|panel| {
                panel
                    .split("<text")
                    .skip(1)
                    .filter(|t| t.contains(r#"text-anchor="end""#))
                    .filter_map(|t| {
                        let y = t.split(r#"y=""#).nth(1)?.split('"').next()?.to_string();
                        let body = &t[t.find('>')? + 1..];
                        Some((y, body[..body.find("</text>")?].trim().to_string()))
                    })
                    .collect()
            })
            .collect()
    };
    let panels = ticks(&svg);
    assert!(panels.len() >= 2 && !panels[0].is_empty(), "{panels:?}");
    let labels = |p: &Vec<(String, String)>| p.iter().map(|t| t.1.clone()).collect::<Vec<_>>();
    assert_eq!(labels(&panels[0]), labels(&panels[1]), "shared y axis");
}

#[test]
fn compare_draws_the_paired_difference_it_tests() {
    let f = fixture();
    let (out, rows) = compare_tracking_error(&f.one_axis);
    let arm = "agent.babble_samples=20".to_string();
    let svg =
        std::fs::read_to_string(out.path().join("compare_tracking_err_mean_rad.svg")).unwrap();
    let prose = svg_prose(&svg);
    assert!(
        prose.contains("tracking_err_mean_rad: difference arm − reference"),
        "{prose}"
    );
    // Its p-values are the table's.
    let row = &rows[&("tracking_err_mean_rad".to_string(), arm.clone())];
    let p = sensorimotor::experiment::claims::fmt_value(num(row, "p_wilcoxon"));
    assert!(
        prose.contains(&format!("paired: Wilcoxon p = {p}")),
        "{p}: {prose}"
    );
    // Two arms and one difference; every seed of both arms and each of the ten pairs.
    assert_eq!(marks(&svg), (3, 30));
    // A claim: value, pass rate (with Wilson intervals) and difference.
    let c1 = std::fs::read_to_string(out.path().join("compare_claim_C1.svg")).unwrap();
    assert_eq!(marks(&c1).0, 5);
    let row = &rows[&("C1".to_string(), arm)];
    assert!(
        svg_prose(&c1).contains(&format!(
            "Holm {}",
            sensorimotor::experiment::claims::fmt_value(num(row, "p_wilcoxon_holm"))
        )),
        "{}",
        svg_prose(&c1)
    );
}

/// Runs `sensorimotor <args>` and expects exit 2 with one line on stderr containing `needle`.
fn fails_with_one_line(args: &[&str], needle: &str) {
    let o = bin().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(
        err.starts_with("error: ") && err.contains(needle),
        "{args:?}: {err}"
    );
}

#[test]
fn bad_inputs_exit_2_with_one_line() {
    let f = fixture();
    let (one, other) = (s(&f.one_axis), s(&f.other_seeds));
    fails_with_one_line(&["compare", "/no/such/dir", &one], "no such directory");
    fails_with_one_line(&["compare", "src", &one], "neither a run directory");
    fails_with_one_line(
        &["compare", &format!("{one}@agent.babble_samples=99"), &other],
        "has no cell `agent.babble_samples=99`",
    );
    fails_with_one_line(&["compare", &other], "at least two arms");
    fails_with_one_line(&["compare", &one, "--against", "nope"], "--against `nope`");
    fails_with_one_line(
        &["compare", &one, "--metric", "no_such_*"],
        "matches no metric",
    );
    fails_with_one_line(
        &["compare", &one, "--resamples", "10"],
        "invalid value '10' for '--resamples",
    );
    let inside = f.one_axis.join("cmp");
    fails_with_one_line(&["compare", &one, "--out", &s(&inside)], "would replace it");
    assert!(!inside.exists());
    fails_with_one_line(&["plot", &one, "--metric", "nope"], "plot --metric `nope`");
    fails_with_one_line(&["plot", &one, "--seed", "1"], "--seed and --joint");
    // Arms of another experiment: refused unless --allow-mixed.
    let d = tempfile::tempdir().unwrap();
    let mixed = d.path().join("mixed");
    copy_sweep(&f.other_seeds, &mixed, |t| {
        t.replace(
            "\"experiment\": \"learning\"",
            "\"experiment\": \"renamed\"",
        )
    });
    fails_with_one_line(&["compare", &one, &s(&mixed)], "--allow-mixed");
    bin()
        .args(["compare", &one, &s(&mixed), "--allow-mixed"])
        .assert()
        .success();
}

/// Copies a sweep directory, passing each cell file's text through `edit`.
fn copy_sweep(from: &Path, to: &Path, edit: impl Fn(&str) -> String) {
    std::fs::create_dir_all(to.join("cells")).unwrap();
    for name in ["sweep.toml", "spec.resolved.toml"] {
        std::fs::copy(from.join(name), to.join(name)).unwrap();
    }
    for e in std::fs::read_dir(from.join("cells")).unwrap() {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        std::fs::write(to.join("cells").join(p.file_name().unwrap()), edit(&text)).unwrap();
    }
}

#[test]
fn arms_on_other_model_files_are_compared_with_a_warning() {
    let f = fixture();
    let d = tempfile::tempdir().unwrap();
    let edited = d.path().join("edited");
    copy_sweep(&f.other_seeds, &edited, |t| t.to_string());
    // The copy's sweep.toml records another SHA-256 for the model file.
    let meta = std::fs::read_to_string(edited.join("sweep.toml")).unwrap();
    let at = meta.find("sha256 = \"").unwrap() + "sha256 = \"".len();
    let mut changed = meta.clone();
    changed.replace_range(at..at + 4, "0000");
    assert_ne!(changed, meta);
    std::fs::write(edited.join("sweep.toml"), changed).unwrap();
    let o = bin()
        .args(["compare", &s(&f.other_seeds), &s(&edited)])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning: the arms ran on different model files"),
        "{err}"
    );
    // Same cells in both: the labels are made unique by the directory names.
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("edited@agent.babble_samples=10"), "{out}");
}

#[test]
fn aggregate_long_has_a_row_per_cell_and_quantity() {
    let f = fixture();
    let long = Csv::read(&f.one_axis.join("aggregate_long.csv")).unwrap();
    let wide = Csv::read(&f.one_axis.join("aggregate.csv")).unwrap();
    for c in [
        "cell",
        "param_agent.babble_samples",
        "metric",
        "kind",
        "n",
        "mean",
        "std",
        "ci95_lo",
        "ci95_hi",
    ] {
        assert!(long.index(c).is_some(), "{c}: {:?}", long.columns);
    }
    let (m, k, mean) = (
        long.index("metric").unwrap(),
        long.index("kind").unwrap(),
        long.index("mean").unwrap(),
    );
    let cell = long.index("cell").unwrap();
    let first_cell = &long.rows[0][cell];
    let row = long
        .rows
        .iter()
        .find(|r| &r[cell] == first_cell && r[m] == "tracking_err_mean_rad" && r[k] == "metric")
        .unwrap();
    // The same statistic as the wide file's.
    assert_eq!(
        row[mean],
        wide.strings("tracking_err_mean_rad_mean").unwrap()[0]
    );
    let claim = long
        .rows
        .iter()
        .find(|r| &r[cell] == first_cell && r[m] == "C3" && r[k] == "claim")
        .unwrap();
    assert_eq!(
        claim[long.index("pass_rate").unwrap()],
        wide.strings("claim_C3_pass_rate").unwrap()[0]
    );
}
