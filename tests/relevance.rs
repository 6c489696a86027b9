//! The `relevance` study's measures: C5a recomputed from the relevance weights a run writes
//! (`ard.csv`), C5a's rule against the strict one on a hand-made model, and C5d's equal-work
//! fixture.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensorimotor::model::{ForwardModel, ForwardModelConfig};
use sensorimotor::studies::relevance::{own_joint_fraction, own_joint_fraction_strict};

use crate::agent::{run_metrics, run_small};

/// The weights of `ard.csv` by iteration, then output, as (input, weight) in file order.
type Ard = BTreeMap<i64, BTreeMap<String, Vec<(String, f64)>>>;

fn read_ard(path: &std::path::Path) -> Ard {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("iteration,output,input,weight"));
    let mut ard = Ard::new();
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        ard.entry(v[0].parse().unwrap())
            .or_default()
            .entry(v[1].to_string())
            .or_default()
            .push((v[2].to_string(), v[3].parse().unwrap()));
    }
    ard
}

/// `(kind, joint)` of `qd.<joint>` and the like.
fn split(name: &str) -> (&str, &str) {
    name.split_once('.').unwrap()
}

/// C5a's rule, written out again from its claim's words: own velocity and own torque each weigh
/// more than every input of another joint.
fn governed(output: &str, weights: &[(String, f64)]) -> bool {
    let (_, joint) = split(output);
    let w = |kind: &str| {
        weights
            .iter()
            .find(|(n, _)| split(n) == (kind, joint))
            .unwrap()
            .1
    };
    let cross = weights
        .iter()
        .filter(|(n, _)| split(n).1 != joint)
        .map(|(_, w)| *w)
        .fold(f64::NEG_INFINITY, f64::max);
    w("qd") > cross && w("tau") > cross
}

/// The strict rule from the same weights: every input of another joint dropped (weight 0; the
/// default threshold 0.01 keeps nothing at 0) and own velocity and torque kept.
fn strict(output: &str, weights: &[(String, f64)]) -> bool {
    let (_, joint) = split(output);
    weights.iter().all(|(n, w)| {
        let (kind, j) = split(n);
        match (j == joint, kind) {
            (false, _) => *w == 0.0,
            (true, "qd" | "tau") => *w > 0.0,
            (true, _) => true,
        }
    })
}

fn fraction(
    outputs: &BTreeMap<String, Vec<(String, f64)>>,
    rule: fn(&str, &[(String, f64)]) -> bool,
) -> f64 {
    let k = outputs.iter().filter(|(o, w)| rule(o, w)).count();
    k as f64 / outputs.len() as f64
}

/// C5a, its strict companion and their values at the snapshots are what the written weights
/// give: the last iteration of `ard.csv` is the loop's end (written though it is not a snapshot).
#[test]
fn c5a_is_recomputed_from_the_written_relevance_weights() {
    let out = tempfile::tempdir().unwrap();
    run_small(
        "relevance",
        &[
            "targets.count=2",
            "targets.iterations=3",
            "snapshot_iterations=[0, 1]",
            "all_joints_targets.count=0",
        ],
        out.path(),
    );
    let (m, c, dir) = run_metrics(out.path(), "relevance");
    let ard = read_ard(&dir.join("seed-0/ard.csv"));
    assert_eq!(ard.keys().copied().collect::<Vec<_>>(), [0, 1, 6]);
    let last = &ard[&6];
    assert_eq!(last.len(), 4, "2n outputs on the two-link arm: {last:?}");
    let c5a = c["C5a"]["value"].as_f64().unwrap();
    assert_eq!(c5a, fraction(last, governed));
    assert_eq!(c5a, m["own_joint_output_fraction"]);
    assert_eq!(
        m["own_joint_output_fraction_strict"],
        fraction(last, strict)
    );
    for it in [0, 1] {
        assert_eq!(
            m[&format!("own_joint_output_fraction_at_{it}")],
            fraction(&ard[&it], governed)
        );
        assert_eq!(
            m[&format!("own_joint_output_fraction_strict_at_{it}")],
            fraction(&ard[&it], strict)
        );
    }
    // the strict figure stands beside the claim in claims.json (the claims table's last column)
    let refs = c["C5a"]["references"].as_array().unwrap();
    assert_eq!(refs.len(), 1, "{refs:?}");
    assert_eq!(
        refs[0]["value"].as_f64().unwrap(),
        m["own_joint_output_fraction_strict"]
    );
}

/// Two joints `a`, `b`; rows `[q.a, q.b, qd.a, qd.b, tau.a, tau.b]`, outputs `dq.a, dq.b, dqd.a,
/// dqd.b`, each linear in a few inputs: `dq.a` is governed by its own velocity and torque with a
/// weak cross torque (1/20 of its velocity's effect, above the 1% threshold, so kept); `dq.b` has
/// only own-joint inputs; `dqd.a`'s cross position outweighs its own torque; `dqd.b` has a weak
/// cross velocity.
fn hand_made() -> ForwardModel {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for _ in 0..60 {
        let r: Vec<f64> = (0..6).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let [qb, va, vb, ta, tb] = [r[1], r[2], r[3], r[4], r[5]];
        y.push(vec![
            0.5 * va + 0.3 * ta + 0.025 * tb,
            0.2 * qb + 0.5 * vb + 0.3 * tb,
            0.2 * va + 0.1 * ta + 0.4 * qb,
            0.5 * vb + 0.4 * tb + 0.025 * va,
        ]);
        x.push(r);
    }
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
    ForwardModel::fit(
        &x,
        &y,
        names(&["q.a", "q.b", "qd.a", "qd.b", "tau.a", "tau.b"]),
        names(&["dq.a", "dq.b", "dqd.a", "dqd.b"]),
        ForwardModelConfig::default(),
    )
    .unwrap()
}

/// Own velocity and torque dominating with a weak cross input kept counts under C5a's rule and
/// not under the strict one.
#[test]
fn a_weak_cross_input_kept_counts_as_governed_but_not_as_strict() {
    let m = hand_made();
    // dq.a keeps tau.b (index 5), dqd.b keeps qd.a (index 2): weak, but above the threshold
    assert!(
        m.kept_inputs(0).contains(&5),
        "{:?}",
        m.relevance_weights(0)
    );
    assert!(
        m.kept_inputs(3).contains(&2),
        "{:?}",
        m.relevance_weights(3)
    );
    for (i, w) in [(0, 5), (3, 2)] {
        let weights = m.relevance_weights(i);
        let own = if i == 0 { [2, 4] } else { [3, 5] };
        assert!(
            own.iter().all(|&k| weights[k] > 4.0 * weights[w]),
            "output {i}: {weights:?}"
        );
    }
    // dq.b: only own-joint inputs kept
    assert!(m.kept_inputs(1).iter().all(|k| [1, 3, 5].contains(k)));
    // dqd.a: the cross position outweighs the own torque
    let w = m.relevance_weights(2);
    assert!(w[1] > w[4], "{w:?}");
    assert_eq!(own_joint_fraction(&m), 0.75, "dq.a, dq.b, dqd.b");
    assert_eq!(own_joint_fraction_strict(&m), 0.25, "dq.b only");
}

/// C5d's two models: the same training sets, one with each output's kept inputs, one with every
/// input (relevance determination off, so its refit keeps them all); a refit of the kept model
/// never brings a dropped input back.
#[test]
fn the_equal_work_models_differ_only_in_their_inputs() {
    let kept = hand_made();
    let all = kept.with_all_inputs().unwrap();
    assert!(!all.config().relevance);
    for i in 0..4 {
        assert_eq!(all.kept_inputs(i), &[0, 1, 2, 3, 4, 5]);
        assert_eq!(all.n_samples(i), kept.n_samples(i));
        assert_eq!(all.gp(i).train_targets(), kept.gp(i).train_targets());
        assert_eq!(all.gp(i).dim(), 6);
    }
    let x = [0.1, -0.2, 0.3, 0.0, -0.4, 0.2];
    let (mean, _) = all.predict(&x);
    let (mean_kept, _) = kept.predict(&x);
    for (a, k) in mean.iter().zip(&mean_kept) {
        assert!((a - k).abs() < 0.05, "{mean:?} vs {mean_kept:?}");
    }
    let mut all2 = all.clone();
    all2.refit_kept(true).unwrap();
    let mut kept2 = kept.clone();
    kept2.refit_kept(true).unwrap();
    for i in 0..4 {
        assert_eq!(all2.kept_inputs(i).len(), 6);
        assert!(kept2
            .kept_inputs(i)
            .iter()
            .all(|k| kept.kept_inputs(i).contains(k)));
    }
}
