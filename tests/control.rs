//! Action selection (SteerToState) and RRT* planning on closed-form dynamics.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensorimotor::control::{
    action_cost, select_action, select_action_from, ActionObjective, CostKind, OptimizerKind,
    SelectConfig,
};
use sensorimotor::dynamics::Dynamics;
use sensorimotor::plan::{
    plan, Constraint, JointRanges, NoOvershoot, Plan, RrtStarConfig, VelocityLimit,
};

use crate::systems::{Coupled, Nonlinear};

fn random_vec(rng: &mut impl Rng, n: usize, r: f64) -> Vec<f64> {
    (0..n).map(|_| rng.gen_range(-r..r)).collect()
}

/// dC/ds of the objective (Eq. 8 corrected, through the squash) against central differences.
#[test]
fn select_gradient_matches_central_diff() {
    use sensorimotor::optim::Objective;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // The paper's cost, which `ActionObjective::new` minimises (the expected cost's own test
    // follows).
    let cfg = SelectConfig {
        cost: CostKind::Mean,
        ..SelectConfig::default()
    };
    for n in [1usize, 2, 3, 5] {
        let nl = Nonlinear { n, dt: 0.1 };
        let cp = Coupled::new(n);
        let models: [&dyn Dynamics; 2] = [&nl, &cp];
        let bounds: Vec<(f64, f64)> = (0..n)
            .map(|j| if j % 2 == 0 { (-7.0, 7.0) } else { (-1.0, 3.0) })
            .collect();
        for model in models {
            for _ in 0..20 {
                let s = random_vec(&mut rng, 2 * n, 1.0);
                let target = random_vec(&mut rng, 2 * n, 1.0);
                let x = random_vec(&mut rng, n, 4.0);
                let mut obj = ActionObjective::new(model, &s, &target, &bounds, cfg.weights(2 * n));
                let mut g = vec![0.0; n];
                let v = obj.value_grad(&x, &mut g);
                let a = obj.action_of(&x);
                let expected = action_cost(model, &s, &target, &a, &cfg);
                assert!(
                    (v - expected).abs() <= 1e-10 * (1.0 + v.abs()),
                    "objective {v} vs action_cost {expected}"
                );
                let mut scratch = vec![0.0; n];
                for j in 0..n {
                    let h = 1e-5;
                    let (mut xp, mut xm) = (x.clone(), x.clone());
                    xp[j] += h;
                    xm[j] -= h;
                    let fd = (obj.value_grad(&xp, &mut scratch)
                        - obj.value_grad(&xm, &mut scratch))
                        / (2.0 * h);
                    assert!(
                        (fd - g[j]).abs() <= 1e-6 * (1.0 + fd.abs()),
                        "n={n} j={j}: central diff {fd} vs analytic {}",
                        g[j]
                    );
                }
            }
        }
    }
}

/// The dense-grid minimum of the 2-joint cost over the action box.
fn grid_min(
    model: &dyn Dynamics,
    s: &[f64],
    target: &[f64],
    bounds: &[(f64, f64)],
    cfg: &SelectConfig,
    m: usize,
) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..=m {
        for k in 0..=m {
            let a = [
                bounds[0].0 + (bounds[0].1 - bounds[0].0) * i as f64 / m as f64,
                bounds[1].0 + (bounds[1].1 - bounds[1].0) * k as f64 / m as f64,
            ];
            best = best.min(action_cost(model, s, target, &a, cfg));
        }
    }
    best
}

/// A 2-joint step-target case: start near rest, target 0.5 rad away on each joint (so the
/// minimum is not zero: one control period cannot get there).
fn step_case(rng: &mut impl Rng) -> (Vec<f64>, Vec<f64>) {
    let s = vec![
        rng.gen_range(-0.5..0.5),
        rng.gen_range(-0.5..0.5),
        rng.gen_range(-0.5..0.5),
        rng.gen_range(-0.5..0.5),
    ];
    let sign = |b: bool| if b { 1.0 } else { -1.0 };
    let t = vec![
        s[0] + 0.5 * sign(rng.gen()),
        s[1] + 0.5 * sign(rng.gen()),
        0.0,
        0.0,
    ];
    (s, t)
}

/// C4: the best of 3 Rprop starts is within 5% of the dense-grid minimum (2 joints, closed form):
/// always on the coupled linear system (a convex quadratic cost), and in at least 90% of the
/// cases on the nonlinear one, whose `sin` coupling of the actions makes the cost multimodal over
/// the box (three starts can all land in a local minimum; [Paper] Sec. IV-C: "often sufficient").
#[test]
fn best_of_starts_within_5pct_of_grid_minimum() {
    // The paper's search: 3 random starts and nothing else (the loop's default adds the zero and
    // previous-action starts).
    let cfg = SelectConfig {
        extra_starts: vec![],
        ..SelectConfig::default()
    };
    let bounds = [(-7.0, 7.0), (-3.0, 3.0)];
    let nl = Nonlinear { n: 2, dt: 0.1 };
    let cp = Coupled::new(2);
    let cases = 40;
    for (name, model, min_frac) in [
        ("coupled", &cp as &dyn Dynamics, 1.0),
        ("nonlinear", &nl as &dyn Dynamics, 0.9),
    ] {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut worst, mut mean, mut within, mut iters) = (0.0f64, 0.0, 0, 0);
        for _ in 0..cases {
            let (s, t) = step_case(&mut rng);
            let sel = select_action(model, &s, &t, &bounds, &cfg, &mut rng).unwrap();
            let g = grid_min(model, &s, &t, &bounds, &cfg, 200);
            assert!(g > 0.0);
            let rel = (sel.cost - g) / g;
            worst = worst.max(rel);
            mean += rel / cases as f64;
            within += (rel <= 0.05) as usize;
            iters += sel.iterations;
            assert!(sel.iterations <= cfg.starts * cfg.max_iters);
            for (a, (lo, hi)) in sel.action.iter().zip(bounds) {
                assert!(*a >= lo && *a <= hi);
            }
        }
        eprintln!(
            "C4 grid check ({name}, {cases} cases, 3 starts x <= 20 iters): within 5% in {within}/{cases}, mean excess {:.3}%, worst {:.3}%, mean iterations {:.1}",
            100.0 * mean,
            100.0 * worst,
            iters as f64 / cases as f64
        );
        assert!(
            within as f64 >= min_frac * cases as f64,
            "{name}: only {within}/{cases} within 5% of the grid minimum"
        );
    }
}

/// C4: Rprop beats plain gradient descent at the same iteration budget (3 starts x 20
/// iterations, the same starts), for every learning rate of a sweep (so the result does not hang
/// on a badly tuned baseline).
#[test]
fn rprop_beats_gradient_descent_at_the_same_budget() {
    let bounds = [(-7.0, 7.0), (-3.0, 3.0)];
    let rprop = SelectConfig::default();
    let nl = Nonlinear { n: 2, dt: 0.1 };
    let cases = 40;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let problems: Vec<_> = (0..cases)
        .map(|_| {
            let (s, t) = step_case(&mut rng);
            let starts: Vec<Vec<f64>> = (0..3)
                .map(|_| vec![rng.gen_range(-7.0..7.0), rng.gen_range(-3.0..3.0)])
                .collect();
            let m = grid_min(&nl, &s, &t, &bounds, &rprop, 200);
            (s, t, starts, m)
        })
        .collect();
    let excess = |cfg: &SelectConfig| -> (f64, Vec<f64>) {
        let costs: Vec<f64> = problems
            .iter()
            .map(|(s, t, starts, _)| {
                select_action_from(&nl, s, t, &bounds, cfg, starts)
                    .expect("select")
                    .cost
            })
            .collect();
        let ex = problems
            .iter()
            .zip(&costs)
            .map(|((.., m), c)| (c - m) / m)
            .sum::<f64>()
            / cases as f64;
        (100.0 * ex, costs)
    };
    let (ex_r, c_r) = excess(&rprop);
    let mut report = format!("C4 Rprop vs GD (3 starts x 20 iters, {cases} cases, mean excess over the grid minimum): Rprop {ex_r:.3}%");
    for lr in [1e-3, 1e-2, 1e-1, 1.0, 10.0] {
        let mut gd = SelectConfig {
            optimizer: OptimizerKind::GradientDescent,
            ..SelectConfig::default()
        };
        gd.gd.learning_rate = lr;
        let (ex_g, c_g) = excess(&gd);
        let wins = c_r
            .iter()
            .zip(&c_g)
            .filter(|(r, g)| **r < **g - 1e-12)
            .count();
        report += &format!("; GD lr={lr}: {ex_g:.3}% (Rprop lower in {wins}/{cases})");
        assert!(
            ex_r < ex_g,
            "Rprop mean excess {ex_r}% vs GD (lr {lr}) {ex_g}%"
        );
    }
    eprintln!("{report}");
}

#[test]
fn selection_is_deterministic_for_a_seed() {
    let nl = Nonlinear { n: 2, dt: 0.1 };
    let cfg = SelectConfig {
        record_paths: true,
        ..SelectConfig::default()
    };
    let (s, t) = (vec![0.1, -0.2, 0.0, 0.3], vec![0.6, -0.7, 0.0, 0.0]);
    let run = |seed| {
        select_action(
            &nl,
            &s,
            &t,
            &[(-7.0, 7.0), (-3.0, 3.0)],
            &cfg,
            &mut ChaCha8Rng::seed_from_u64(seed),
        )
        .unwrap()
    };
    let (a, b) = (run(9), run(9));
    let seq_cfg = SelectConfig {
        parallel_starts: false,
        ..cfg.clone()
    };
    let c = select_action(
        &nl,
        &s,
        &t,
        &[(-7.0, 7.0), (-3.0, 3.0)],
        &seq_cfg,
        &mut ChaCha8Rng::seed_from_u64(9),
    )
    .unwrap();
    assert_eq!(a.action, c.action, "parallel and sequential starts differ");
    assert_eq!(a.cost.to_bits(), c.cost.to_bits());
    assert_eq!(a.action, b.action);
    assert_eq!(a.cost.to_bits(), b.cost.to_bits());
    // 3 random starts and the zero start (`previous` needs a previous decision).
    assert_eq!(a.starts.len(), 4);
    assert!(a.starts.iter().all(|s| !s.path.is_empty()));
    // The best start is the reported one, and the prediction matches the model.
    let best = a
        .starts
        .iter()
        .map(|s| s.cost)
        .fold(f64::INFINITY, f64::min);
    assert!((best - a.cost).abs() <= 1e-12 * (1.0 + best));
    let mut m = vec![0.0; 4];
    nl.predict_mean(&s, &a.action, &mut m);
    for i in 0..4 {
        assert!((a.predicted_state[i] - s[i] - m[i]).abs() < 1e-15);
    }
}

// ---------------------------------------------------------------------------------------------
// RRT*

fn constraints(limit: f64) -> Vec<Box<dyn Constraint>> {
    vec![
        Box::new(NoOvershoot { tolerance: 0.0 }),
        Box::new(VelocityLimit { limit }),
    ]
}

fn check_tree(plan: &Plan, cfg: &RrtStarConfig, model: Option<&dyn Dynamics>) {
    let tree = &plan.tree;
    assert!(tree[0].parent.is_none());
    for (i, n) in tree.iter().enumerate().skip(1) {
        // Acyclic: walking up reaches the root within tree.len() steps.
        let (mut k, mut steps) = (i, 0);
        while let Some(p) = tree[k].parent {
            assert!(p < tree.len());
            k = p;
            steps += 1;
            assert!(steps <= tree.len(), "cycle through node {i}");
        }
        assert_eq!(k, 0);
        let p = n.parent.expect("non-root has a parent");
        assert!(tree[p].children.contains(&i));
        assert!(
            (n.cost - (tree[p].cost + n.edge_cost)).abs() <= 1e-9,
            "node {i}: cost != parent + edge"
        );
        assert!(n.edge_cost >= cfg.time_weight);
        assert!(n.variance <= cfg.max_variance);
    }
    // Every node's state is the model's prediction from its parent's state with its action.
    if let Some(model) = model {
        let mut m = vec![0.0; tree[0].state.len()];
        for n in tree.iter().skip(1) {
            let ps = &tree[n.parent.expect("parent")].state;
            model.predict_mean(ps, &n.action, &mut m);
            for i in 0..m.len() {
                assert!(
                    (ps[i] + m[i] - n.state[i]).abs() <= 1e-12,
                    "state is not the prediction from its parent"
                );
            }
        }
    }
    assert_eq!(plan.path[0], 0);
    for w in plan.path.windows(2) {
        assert_eq!(tree[w[1]].parent, Some(w[0]));
    }
}

/// Executes the plan's actions open loop on the true system.
fn execute(model: &dyn Dynamics, start: &[f64], plan: &Plan) -> Vec<Vec<f64>> {
    let mut s = start.to_vec();
    let mut out = vec![s.clone()];
    let mut m = vec![0.0; s.len()];
    for a in plan.actions() {
        model.predict_mean(&s, &a, &mut m);
        s.iter_mut().zip(&m).for_each(|(x, d)| *x += d);
        out.push(s.clone());
    }
    out
}

fn reach_with_zero_overshoot(n: usize, seed: u64) -> Plan {
    let model = Coupled::new(n);
    let start = vec![0.0; 2 * n];
    let mut goal = vec![0.0; 2 * n];
    for (j, g) in goal.iter_mut().take(n).enumerate() {
        *g = if j % 2 == 0 { 0.5 } else { -0.4 };
    }
    let bounds: Vec<(f64, f64)> = (0..n)
        .map(|j| if j < 2 { (-7.0, 7.0) } else { (-3.0, 3.0) })
        .collect();
    let cfg = RrtStarConfig::default();
    let cs = constraints(3.0);
    let t0 = std::time::Instant::now();
    let p = plan(
        &model,
        &start,
        &goal,
        &bounds,
        &cs,
        &cfg,
        &mut ChaCha8Rng::seed_from_u64(seed),
    )
    .expect("plan");
    eprintln!(
        "rrt* {n} joints: reached {} in {:?}, {} nodes, path {} steps, cost {:.3}, stats {:?}",
        p.reached_goal,
        t0.elapsed(),
        p.tree.len(),
        p.path.len() - 1,
        p.cost(),
        p.stats
    );
    assert!(p.reached_goal, "{n} joints: goal not reached");
    check_tree(&p, &cfg, Some(&model));
    for w in p.waypoints() {
        for c in &cs {
            assert!(c.ok(&start, &goal, &w), "waypoint violates {}", c.name());
        }
    }
    // The true system following the plan: zero overshoot, ends in the goal tolerance.
    let traj = execute(&model, &start, &p);
    for s in &traj {
        for j in 0..n {
            let over = if goal[j] > 0.0 {
                s[j] - goal[j]
            } else {
                goal[j] - s[j]
            };
            assert!(over <= 0.0, "joint {j} overshoots by {over}");
        }
    }
    let end = traj.last().expect("trajectory");
    for j in 0..n {
        assert!((end[j] - goal[j]).abs() <= cfg.goal_tolerance_pos + 1e-9);
        assert!((end[n + j] - goal[n + j]).abs() <= cfg.goal_tolerance_vel + 1e-9);
    }
    p
}

#[test]
fn rrt_star_reaches_goal_one_joint_zero_overshoot() {
    for seed in 0..5 {
        reach_with_zero_overshoot(1, seed);
    }
}

#[test]
fn rrt_star_reaches_goal_five_joints_zero_overshoot() {
    for seed in 0..5 {
        reach_with_zero_overshoot(5, seed);
    }
}

#[test]
fn rrt_star_is_deterministic_for_a_seed() {
    let a = reach_with_zero_overshoot(2, 4);
    let b = reach_with_zero_overshoot(2, 4);
    assert_eq!(a.path, b.path);
    assert_eq!(a.tree.len(), b.tree.len());
    for (x, y) in a.tree.iter().zip(&b.tree) {
        assert_eq!(x.parent, y.parent);
        assert!(x
            .state
            .iter()
            .zip(&y.state)
            .all(|(u, v)| u.to_bits() == v.to_bits()));
        assert_eq!(x.cost.to_bits(), y.cost.to_bits());
    }
}

/// Growing the same tree one node further (same seed: a prefix of the same run) never raises
/// any existing node's cost, and every tree along the way is consistent.
#[test]
fn rrt_star_rewiring_never_raises_a_cost() {
    let model = Coupled::new(1);
    let start = vec![0.0; 2];
    let goal = vec![0.5, 0.0];
    let bounds = [(-7.0, 7.0)];
    let cs = constraints(3.0);
    let mut prev: Option<Plan> = None;
    let mut rewires = 0;
    for m in 2..=80 {
        // More neighbours and a full steering budget than the defaults, to exercise rewiring often.
        let cfg = RrtStarConfig {
            max_nodes: m,
            max_neighbours: 10,
            rewire_max_iters: 20,
            goal_tolerance_pos: 0.0,
            goal_tolerance_vel: 0.0,
            goal_connect_radius: 0.0,
            ..Default::default()
        };
        let p = plan(
            &model,
            &start,
            &goal,
            &bounds,
            &cs,
            &cfg,
            &mut ChaCha8Rng::seed_from_u64(8),
        )
        .expect("plan");
        assert!(!p.reached_goal);
        check_tree(&p, &cfg, Some(&model));
        if let Some(q) = &prev {
            for (i, old) in q.tree.iter().enumerate() {
                assert!(
                    p.tree[i].cost <= old.cost + 1e-12,
                    "node {i}: cost {} > {}",
                    p.tree[i].cost,
                    old.cost
                );
            }
        }
        rewires = p.stats.rewires;
        prev = Some(p);
    }
    eprintln!("rewire check: {rewires} rewires in an 80-node tree");
    assert!(rewires > 0, "the check never exercised a rewire");
}

#[test]
fn rrt_star_respects_joint_ranges_and_rejects_a_bad_goal() {
    let model = Coupled::new(1);
    let bounds = [(-7.0, 7.0)];
    let cs: Vec<Box<dyn Constraint>> = vec![Box::new(JointRanges {
        ranges: vec![Some((-0.1, 0.3))],
    })];
    let err = plan(
        &model,
        &[0.0, 0.0],
        &[0.5, 0.0],
        &bounds,
        &cs,
        &RrtStarConfig::default(),
        &mut ChaCha8Rng::seed_from_u64(1),
    );
    assert!(err.is_err());
    let p = plan(
        &model,
        &[0.0, 0.0],
        &[0.25, 0.0],
        &bounds,
        &cs,
        &RrtStarConfig::default(),
        &mut ChaCha8Rng::seed_from_u64(1),
    )
    .expect("plan");
    assert!(p
        .tree
        .iter()
        .skip(1)
        .all(|n| n.state[0] >= -0.1 && n.state[0] <= 0.3));
    assert!(p.reached_goal);
}

// ---------------------------------------------------------------------------------------------
// On the learned forward model

/// A ForwardModel fitted to `n` random transitions of `sys` (states in `[-0.5, 0.5]` rad and
/// `[-1, 1]` rad/s, actions uniform in `bounds`).
pub fn fitted_model(
    sys: &dyn Dynamics,
    bounds: &[(f64, f64)],
    n: usize,
    seed: u64,
) -> sensorimotor::model::ForwardModel {
    use sensorimotor::model::{ForwardModel, ForwardModelConfig};
    let (ns, na) = (sys.state_dim(), sys.action_dim());
    let nq = ns / 2;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let s: Vec<f64> = (0..ns)
            .map(|i| {
                if i < nq {
                    rng.gen_range(-0.5..0.5)
                } else {
                    rng.gen_range(-1.0..1.0)
                }
            })
            .collect();
        let a: Vec<f64> = bounds
            .iter()
            .map(|&(lo, hi)| rng.gen_range(lo..hi))
            .collect();
        let mut ds = vec![0.0; ns];
        sys.predict_mean(&s, &a, &mut ds);
        x.push([s, a].concat());
        y.push(ds);
    }
    let inputs = (0..ns + na).map(|i| format!("x{i}")).collect();
    let outputs = (0..ns).map(|i| format!("d{i}")).collect();
    ForwardModel::fit(&x, &y, inputs, outputs, ForwardModelConfig::default()).expect("fit")
}

/// C4 on the learned model: the best of 3 Rprop starts is within 5% of the dense-grid minimum of
/// the GP-predicted cost (2 joints, ForwardModel fitted to the closed-form nonlinear system).
#[test]
fn best_of_starts_within_5pct_of_grid_minimum_on_forward_model() {
    let bounds = [(-7.0, 7.0), (-3.0, 3.0)];
    let model = fitted_model(&Nonlinear { n: 2, dt: 0.1 }, &bounds, 120, 21);
    let cfg = SelectConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let mut worst: f64 = 0.0;
    for _ in 0..10 {
        let (s, t) = step_case(&mut rng);
        let sel = select_action(&model, &s, &t, &bounds, &cfg, &mut rng).unwrap();
        let g = grid_min(&model, &s, &t, &bounds, &cfg, 150);
        let rel = (sel.cost - g) / g;
        worst = worst.max(rel);
        assert!(
            rel <= 0.05,
            "best of starts {} vs grid minimum {g} ({:.2}%)",
            sel.cost,
            100.0 * rel
        );
    }
    eprintln!(
        "C4 grid check on a ForwardModel: worst excess over the grid minimum = {:.3}%",
        100.0 * worst
    );
}

/// The expected cost's gradient (mean and variance terms, through the squash) against central
/// differences, on a ForwardModel (exact variance gradient) and on closed-form systems (the trait's
/// default: the variance's Jacobian by differences); its value is the mean cost plus the weighted
/// variance.
#[test]
fn expected_cost_gradient_matches_central_diff() {
    use sensorimotor::optim::Objective;
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let cfg = SelectConfig {
        cost: CostKind::Expected,
        ..SelectConfig::default()
    };
    let bounds = [(-7.0, 7.0), (-3.0, 3.0)];
    let fitted = fitted_model(&Nonlinear { n: 2, dt: 0.1 }, &bounds, 40, 31);
    let nl = Nonlinear { n: 2, dt: 0.1 };
    let models: [&dyn Dynamics; 2] = [&fitted, &nl];
    for model in models {
        for _ in 0..20 {
            let s = random_vec(&mut rng, 4, 1.0);
            let target = random_vec(&mut rng, 4, 1.0);
            let x = random_vec(&mut rng, 2, 4.0);
            let w = cfg.weights(4);
            let mut obj = ActionObjective::new(model, &s, &target, &bounds, w.clone())
                .with_cost(CostKind::Expected);
            let mut g = vec![0.0; 2];
            let v = obj.value_grad(&x, &mut g);
            let a = obj.action_of(&x);
            let (mut m, mut var) = (vec![0.0; 4], vec![0.0; 4]);
            model.predict_mean_var(&s, &a, &mut m, &mut var);
            let spread: f64 = w.iter().zip(&var).map(|(w, v)| w * v).sum();
            let mean_cfg = SelectConfig {
                cost: CostKind::Mean,
                ..SelectConfig::default()
            };
            let mean_cost = action_cost(model, &s, &target, &a, &mean_cfg);
            assert!(
                (v - mean_cost - spread).abs() < 1e-10,
                "{v} vs {mean_cost} + {spread}"
            );
            let expected = action_cost(model, &s, &target, &a, &cfg);
            assert!(
                (v - expected).abs() <= 1e-10 * (1.0 + v.abs()),
                "objective {v} vs action_cost {expected}"
            );
            let mut scratch = vec![0.0; 2];
            for j in 0..2 {
                let h = 1e-5;
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[j] += h;
                xm[j] -= h;
                let fd = (obj.value_grad(&xp, &mut scratch) - obj.value_grad(&xm, &mut scratch))
                    / (2.0 * h);
                assert!(
                    (fd - g[j]).abs() <= 1e-5 * (1.0 + fd.abs()),
                    "j={j}: central diff {fd} vs analytic {}",
                    g[j]
                );
            }
        }
    }
}

/// Where the model has no data its mean falls back to "no change of state", so to hold a joint
/// at rest the mean cost rates an action far outside the data as well as the one that holds it;
/// the expected cost charges the far action its variance and picks an action inside the data.
/// One joint, `dqd = dt (u + sin(8 u) / 10)` with `u = a - 1` (increasing, with a short length
/// scale), `dq = dt (qd + dqd / 2)`: `a = 1` alone holds it at rest, the data saw `a` in
/// `[0.5, 1.5]` only, the box is `[-10, 10]`.
#[test]
fn the_expected_cost_keeps_the_action_where_the_model_has_data() {
    use sensorimotor::model::{ForwardModel, ForwardModelConfig};
    let dt = 0.5;
    let step = |s: &[f64], a: f64| {
        let u = a - 1.0;
        let dqd = dt * (u + 0.1 * (8.0 * u).sin());
        [dt * (s[1] + 0.5 * dqd), dqd]
    };
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for _ in 0..20 {
        let s = [rng.gen_range(-0.3..0.3), rng.gen_range(-0.2..0.2)];
        let a = rng.gen_range(0.5..1.5);
        x.push(vec![s[0], s[1], a]);
        y.push(step(&s, a).to_vec());
    }
    let names = |p: &str, n: usize| (0..n).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
    let model = ForwardModel::fit(
        &x,
        &y,
        names("x", 3),
        names("d", 2),
        ForwardModelConfig::default(),
    )
    .expect("fit");
    let (s, target, bounds) = ([0.1, 0.0], [0.1, 0.0], [(-10.0, 10.0)]);
    let mean_cfg = SelectConfig {
        cost: CostKind::Mean,
        ..SelectConfig::default()
    };
    // The flaw the expected cost removes: far outside the data the mean cost is about as low as
    // at the holding action.
    let far = action_cost(&model, &s, &target, &[-10.0], &mean_cfg);
    let hold = action_cost(&model, &s, &target, &[1.0], &mean_cfg);
    assert!(
        far < 1e-3 && hold < 1e-3,
        "mean cost far {far}, at the holding action {hold}"
    );
    let cfg = SelectConfig {
        cost: CostKind::Expected,
        ..SelectConfig::default()
    };
    for seed in 0..10 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sel = select_action(&model, &s, &target, &bounds, &cfg, &mut rng).unwrap();
        assert!(
            (0.5..=1.5).contains(&sel.action[0]),
            "seed {seed}: the expected cost chose {} outside the data [0.5, 1.5]",
            sel.action[0]
        );
        assert!(
            (sel.action[0] - 1.0).abs() < 0.1,
            "seed {seed}: {} is not the holding action 1",
            sel.action[0]
        );
    }
}

/// `gradient = "secant"` approximates the mean's Jacobian only: with the expected cost it is
/// refused, naming the key.
#[test]
fn the_secant_gradient_is_refused_with_the_expected_cost() {
    let cfg = SelectConfig {
        cost: CostKind::Expected,
        gradient: sensorimotor::control::Gradient::Secant,
        ..SelectConfig::default()
    };
    let e = cfg.validate().unwrap_err().to_string();
    assert!(e.contains("gradient") && e.contains("expected"), "{e}");
}

/// RRT* on a ForwardModel fitted to the 1-joint system: the plan, executed open loop on the true
/// system, ends near the goal without overshooting it by more than the model's error.
#[test]
fn rrt_star_on_forward_model_reaches_goal_on_the_true_system() {
    let sys = Coupled::new(1);
    let bounds = [(-7.0, 7.0)];
    let model = fitted_model(&sys, &bounds, 60, 31);
    let (start, goal) = (vec![0.0, 0.0], vec![0.4, 0.0]);
    let cfg = RrtStarConfig::default();
    let cs = constraints(3.0);
    let p = plan(
        &model,
        &start,
        &goal,
        &bounds,
        &cs,
        &cfg,
        &mut ChaCha8Rng::seed_from_u64(32),
    )
    .expect("plan");
    assert!(p.reached_goal, "stats {:?}", p.stats);
    check_tree(&p, &cfg, Some(&model));
    let traj = execute(&sys, &start, &p);
    let over = traj
        .iter()
        .map(|s| s[0] - goal[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let end = traj.last().expect("trajectory");
    eprintln!(
        "rrt* on ForwardModel: {} nodes, {} steps, true end {:?}, max overshoot {over:.4}",
        p.tree.len(),
        p.path.len() - 1,
        end
    );
    assert!(over <= 0.01, "overshoot {over}");
    assert!(
        (end[0] - goal[0]).abs() <= 0.03 && end[1].abs() <= 0.2,
        "end {end:?}"
    );
}

#[test]
fn rrt_star_keeps_only_low_variance_edges_and_handles_start_at_goal() {
    // Coupled's variance is 1e-4 (1 + |q|^2): a bound of 1.1e-4 forbids |q| > ~0.32.
    let model = Coupled::new(1);
    let bounds = [(-7.0, 7.0)];
    let cfg = RrtStarConfig {
        max_variance: 1.1e-4,
        max_nodes: 60,
        ..Default::default()
    };
    let p = plan(
        &model,
        &[0.0, 0.0],
        &[0.5, 0.0],
        &bounds,
        &constraints(3.0),
        &cfg,
        &mut ChaCha8Rng::seed_from_u64(6),
    )
    .expect("plan");
    assert!(p.stats.rejected_variance > 0);
    check_tree(&p, &cfg, Some(&model));
    assert!(p.tree.iter().all(|n| n.variance <= 1.1e-4));
    // Start at the goal: the path is the root alone.
    let p = plan(
        &model,
        &[0.2, 0.0],
        &[0.2, 0.0],
        &bounds,
        &constraints(3.0),
        &RrtStarConfig::default(),
        &mut ChaCha8Rng::seed_from_u64(6),
    )
    .expect("plan");
    assert!(p.reached_goal);
    assert_eq!(p.path, vec![0]);
    assert!(p.waypoints().is_empty() && p.actions().is_empty());
}
