//! Gaussian process, optimisers and the forward model.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensorimotor::dynamics::Dynamics;
use sensorimotor::gp::{ExactGp, GpFitConfig, Hyperparams, LmlWorkspace};
use sensorimotor::model::{ForwardModel, ForwardModelConfig};

fn rows(rng: &mut ChaCha8Rng, n: usize, d: usize, lo: f64, hi: f64) -> Vec<Vec<f64>> {
    (0..n)
        .map(|_| (0..d).map(|_| rng.gen_range(lo..hi)).collect())
        .collect()
}

fn names(p: &str, n: usize) -> Vec<String> {
    (0..n).map(|i| format!("{p}{i}")).collect()
}

fn hyp(d: usize, sn: f64) -> Hyperparams {
    Hyperparams {
        signal_var: 1.4,
        noise_std: sn,
        inv_sq_lengthscales: (0..d).map(|j| 0.3 + 0.25 * j as f64).collect(),
    }
}

/// Solves `A z = b` by Gaussian elimination with partial pivoting (no Cholesky).
fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut z = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * z[k]).sum();
        z[r] = (b[r] - s) / a[r][r];
    }
    z
}

#[test]
fn lml_grad_matches_central_diff_at_random_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for trial in 0..4 {
        let (n, d) = (10 + 5 * trial, 1 + trial);
        let x = rows(&mut rng, n, d, -2.0, 2.0);
        let y: Vec<f64> = x
            .iter()
            .map(|r| r.iter().map(|v| v.sin()).sum::<f64>() + 0.05 * rng.gen_range(-1.0..1.0))
            .collect();
        let mut ws = LmlWorkspace::new(&x.concat(), n, d);
        let theta: Vec<f64> = (0..d + 2).map(|_| rng.gen_range(-2.0..1.0)).collect();
        let mut g = vec![0.0; d + 2];
        ws.lml(&y, &theta, Some(&mut g));
        for k in 0..d + 2 {
            let h = 1e-5;
            let (mut tp, mut tm) = (theta.clone(), theta.clone());
            tp[k] += h;
            tm[k] -= h;
            let fd = (ws.lml(&y, &tp, None) - ws.lml(&y, &tm, None)) / (2.0 * h);
            approx::assert_relative_eq!(g[k], fd, epsilon = 1e-5, max_relative = 1e-5);
        }
    }
}

#[test]
fn eq5_mean_gradient_matches_central_diff_at_random_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let x = rows(&mut rng, 25, 4, -2.0, 2.0);
    let y: Vec<f64> = x.iter().map(|r| (r[0] * r[1]).sin() + r[2]).collect();
    let gp = ExactGp::new(&x, &y, hyp(4, 0.1)).unwrap();
    for _ in 0..20 {
        let q: Vec<f64> = (0..4).map(|_| rng.gen_range(-2.5..2.5)).collect();
        let mut g = [0.0; 4];
        gp.mean_grad(&q, &mut g);
        for j in 0..4 {
            let h = 1e-6;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[j] += h;
            qm[j] -= h;
            let fd = (gp.predict_mean(&qp) - gp.predict_mean(&qm)) / (2.0 * h);
            approx::assert_relative_eq!(g[j], fd, epsilon = 1e-7, max_relative = 1e-6);
        }
    }
}

#[test]
fn mean_and_variance_equal_dense_linear_solve() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (n, d) = (30, 3);
    let x = rows(&mut rng, n, d, -2.0, 2.0);
    let y: Vec<f64> = x.iter().map(|r| r[0].cos() - 0.5 * r[1] * r[2]).collect();
    let h = hyp(d, 0.2);
    let gp = ExactGp::new(&x, &y, h.clone()).unwrap();
    let k = gp.kernel().clone();
    let kmat: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    k.k(&x[i], &x[j])
                        + if i == j {
                            h.noise_std * h.noise_std
                        } else {
                            0.0
                        }
                })
                .collect()
        })
        .collect();
    let alpha = dense_solve(kmat.clone(), y.clone());
    let queries = rows(&mut rng, 10, d, -3.0, 3.0);
    let (means, vars) = gp.predict_batch(&queries);
    for (q, (m, v)) in queries.iter().zip(means.iter().zip(&vars)) {
        let ks: Vec<f64> = x.iter().map(|xi| k.k(q, xi)).collect();
        let want_m: f64 = ks.iter().zip(&alpha).map(|(a, b)| a * b).sum();
        let kinv_ks = dense_solve(kmat.clone(), ks.clone());
        let want_v = h.signal_var - ks.iter().zip(&kinv_ks).map(|(a, b)| a * b).sum::<f64>();
        assert!((m - want_m).abs() < 1e-9, "mean {m} vs {want_m}");
        assert!((v - want_v).abs() < 1e-9, "var {v} vs {want_v}");
    }
    // and the LML equals the dense formula
    let quad: f64 = y.iter().zip(&alpha).map(|(a, b)| a * b).sum();
    let mut u = kmat.clone(); // log det by elimination
    let mut logdet = 0.0;
    for c in 0..n {
        for r in c + 1..n {
            let f = u[r][c] / u[c][c];
            for kk in c..n {
                u[r][kk] -= f * u[c][kk];
            }
        }
        logdet += u[c][c].ln();
    }
    let want = -0.5 * quad - 0.5 * logdet - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
    assert!((gp.log_marginal_likelihood() - want).abs() < 1e-9);
}

#[test]
fn tiny_noise_interpolates_training_targets() {
    let x: Vec<Vec<f64>> = (0..12)
        .map(|i| vec![i as f64 * 0.5, (i as f64 * 0.7).sin()])
        .collect();
    let y: Vec<f64> = x.iter().map(|r| r[0].sin() + r[1]).collect();
    let h = Hyperparams {
        signal_var: 1.0,
        noise_std: 1e-5,
        inv_sq_lengthscales: vec![1.0, 1.0],
    };
    let gp = ExactGp::new(&x, &y, h).unwrap();
    for (xi, yi) in x.iter().zip(&y) {
        let (m, v) = gp.predict(xi);
        assert!((m - yi).abs() < 1e-6, "{m} vs {yi}");
        assert!(v < 1e-8, "variance at a training input {v}");
    }
}

#[test]
fn rank_one_add_and_remove_equal_fresh_factorisation() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let (n, d) = (40, 3);
    let x = rows(&mut rng, n, d, -2.0, 2.0);
    let y: Vec<f64> = x.iter().map(|r| r[0] + r[1].sin()).collect();
    let h = hyp(d, 0.05);
    let mut gp = ExactGp::new(&x[..n - 1], &y[..n - 1], h.clone()).unwrap();
    gp.add_sample(&x[n - 1], y[n - 1]).unwrap();
    let fresh = ExactGp::new(&x, &y, h.clone()).unwrap();
    let q = rows(&mut rng, 5, d, -2.0, 2.0);
    let close = |a: &ExactGp, b: &ExactGp| {
        assert!((a.log_marginal_likelihood() - b.log_marginal_likelihood()).abs() < 1e-9);
        for qi in &q {
            let (pa, pb) = (a.predict(qi), b.predict(qi));
            assert!((pa.0 - pb.0).abs() < 1e-9 && (pa.1 - pb.1).abs() < 1e-9);
        }
    };
    close(&gp, &fresh);
    for r in [0, 17, n - 1] {
        let mut g = fresh.clone();
        g.remove_sample(r).unwrap();
        let xs: Vec<Vec<f64>> = x
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != r)
            .map(|(_, v)| v.clone())
            .collect();
        let ys: Vec<f64> = y
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != r)
            .map(|(_, v)| *v)
            .collect();
        close(&g, &ExactGp::new(&xs, &ys, h.clone()).unwrap());
    }
}

#[test]
fn ard_finds_the_two_relevant_inputs_of_fifteen() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let x = rows(&mut rng, 100, 15, -2.0, 2.0);
    // one curved effect (x3) and one linear effect (x11)
    let y: Vec<Vec<f64>> = x
        .iter()
        .map(|r| vec![(1.5 * r[3]).sin() + 0.3 * r[11] + 0.01 * rng.gen_range(-1.0..1.0)])
        .collect();
    let m = ForwardModel::fit(
        &x,
        &y,
        names("x", 15),
        names("y", 1),
        ForwardModelConfig::default(),
    )
    .unwrap();
    assert_eq!(
        m.kept_inputs(0),
        &[3, 11],
        "weights {:?}",
        m.relevance_weights(0)
    );
    let w = m.relevance_weights(0);
    assert_eq!(w.iter().cloned().fold(0.0, f64::max), 1.0);
    assert!(w
        .iter()
        .enumerate()
        .all(|(j, v)| (j == 3 || j == 11) == (*v > 0.0)));
    // without relevance determination every input is kept
    let mut cfg = ForwardModelConfig {
        relevance: false,
        ..Default::default()
    };
    cfg.fit.rprop.max_iters = 30;
    let all = ForwardModel::fit(&x, &y, names("x", 15), names("y", 1), cfg).unwrap();
    assert_eq!(all.kept_inputs(0).len(), 15);
}

#[test]
fn relevance_keeps_a_linear_effect_that_lambda_would_drop() {
    // dq = qd dt + tau dt^2 / (2 I): linear in both; q irrelevant
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let dt = 0.05;
    let x = rows(&mut rng, 20, 3, -3.0, 3.0); // q, qd, tau
    let y: Vec<Vec<f64>> = x
        .iter()
        .map(|r| {
            vec![
                r[1] * dt + r[2] * dt * dt / 1.0,
                r[2] * dt / 0.5 - 0.1 * r[1] * dt,
            ]
        })
        .collect();
    let m = ForwardModel::fit(
        &x,
        &y,
        vec!["q".into(), "qd".into(), "tau".into()],
        vec!["dq".into(), "dqd".into()],
        Default::default(),
    )
    .unwrap();
    for i in 0..2 {
        assert_eq!(
            m.kept_inputs(i),
            &[1, 2],
            "output {i}: {:?}",
            m.relevance_weights(i)
        );
    }
    // the fitted lambda of the dominant linear input is tiny: a lambda rule would drop it
    let lam = m.inv_sq_lengthscales_full(0);
    let spread2 = 3.0; // var of U(-3, 3)
    assert!(
        lam[1] * spread2 < 1e-2,
        "lambda*spread^2 of qd = {}",
        lam[1] * spread2
    );
    // and the model predicts well
    let (mean, _) = m.predict(&[0.3, 1.0, 2.0]);
    assert!(
        (mean[0] - (0.05 + 2.0 * dt * dt)).abs() < 1e-4,
        "{}",
        mean[0]
    );
}

#[test]
fn a_dropped_input_comes_back_when_the_data_say_so() {
    // y = sin(x0) + 0.8 x1 throughout, but x1 barely varies in the first samples (a joint held
    // still while babbling): its effect is invisible and it is dropped. Once the samples explore
    // x1, the periodic re-test brings it back.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let f = |r: &[f64]| r[0].sin() + 0.8 * r[1];
    let x: Vec<Vec<f64>> = (0..20)
        .map(|_| vec![rng.gen_range(-2.0..2.0), rng.gen_range(-1e-4..1e-4)])
        .collect();
    let y: Vec<Vec<f64>> = x.iter().map(|r| vec![f(r)]).collect();
    let updates: Vec<Vec<f64>> = (0..12)
        .map(|_| (0..2).map(|_| rng.gen_range(-2.0..2.0)).collect())
        .collect();
    // without re-tests, a dropped input stays dropped (each refit sees only the kept inputs)
    let never = ForwardModelConfig {
        retest_every: 0,
        retest_on_change: 0,
        ..Default::default()
    };
    let mut m0 = ForwardModel::fit(&x, &y, names("x", 2), names("y", 1), never).unwrap();
    for xi in &updates {
        m0.update(xi, &[f(xi)]).unwrap();
    }
    assert_eq!(m0.kept_inputs(0), &[0]);
    let cfg = ForwardModelConfig {
        retest_every: 3,
        retest_on_change: 0,
        ..Default::default()
    };
    let mut m = ForwardModel::fit(&x, &y, names("x", 2), names("y", 1), cfg).unwrap();
    assert_eq!(
        m.kept_inputs(0),
        &[0],
        "weights {:?}",
        m.relevance_weights(0)
    );
    let mut back_at = None;
    for (t, xi) in updates.iter().enumerate() {
        m.update(xi, &[f(xi)]).unwrap();
        if back_at.is_none() && m.kept_inputs(0) == [0, 1] {
            back_at = Some(t);
        }
    }
    assert!(
        back_at.is_some(),
        "x1 never came back: kept {:?}",
        m.kept_inputs(0)
    );
    assert!(
        back_at.unwrap() < 6,
        "x1 came back only at update {back_at:?}"
    );
    assert_eq!(m.kept_inputs(0), &[0, 1]);
    let (mean, _) = m.predict(&[0.5, 1.0]);
    assert!((mean[0] - f(&[0.5, 1.0])).abs() < 0.2, "{}", mean[0]);
}

fn sine_model() -> ForwardModel {
    sine_model_with(ForwardModelConfig::default())
}

fn sine_model_with(cfg: ForwardModelConfig) -> ForwardModel {
    let x: Vec<Vec<f64>> = (0..20)
        .map(|i| vec![-3.0 + 6.0 * i as f64 / 19.0])
        .collect();
    let y: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0].sin()]).collect();
    ForwardModel::fit(&x, &y, names("x", 1), names("y", 1), cfg).unwrap()
}

#[test]
fn algorithm2_does_nothing_on_a_good_prediction() {
    let mut m = sine_model();
    let r = m.update(&[0.1], &[0.1f64.sin()]).unwrap();
    assert_eq!((r.added, r.replaced), (0, 0));
    assert_eq!(m.n_samples(0), 20);
    assert!(r.abs_errors[0] < 1e-3);
}

#[test]
fn algorithm2_only_adds_when_the_query_is_far() {
    let mut m = sine_model();
    let r = m.update(&[8.0], &[8.0f64.sin()]).unwrap();
    assert_eq!((r.added, r.replaced), (1, 0));
    assert_eq!(m.n_samples(0), 21);
    assert_eq!((m.total_added(), m.total_replaced()), (1, 0));
}

#[test]
fn algorithm2_replaces_a_sample_when_the_function_changes_under_a_nearby_query() {
    // Algorithm 2 taken literally (the nearest sample goes). With the default rule, the
    // "interfering" sample is the close one whose target conflicts most with the new value;
    // on this smooth function (length scale about 3) every neighbour within 0.14 length scales
    // is close, and the one removed is a neighbour, not the sample under the query.
    let mut m = sine_model_with(ForwardModelConfig {
        replace: sensorimotor::model::ReplaceRule::Nearest,
        ..ForwardModelConfig::default()
    });
    let x_near = -3.0 + 6.0 * 10.0 / 19.0 + 0.01; // next to training sample 10
    let r = m.update(&[x_near], &[x_near.sin() + 1.0]).unwrap();
    assert_eq!((r.added, r.replaced), (1, 1));
    assert_eq!(m.n_samples(0), 20);
    assert_eq!((m.total_added(), m.total_replaced()), (1, 1));
    // the new value is learned
    let (mean, _) = m.predict(&[x_near]);
    assert!((mean[0] - (x_near.sin() + 1.0)).abs() < 0.05, "{}", mean[0]);
}

#[test]
fn update_rejects_nan_and_wrong_lengths() {
    let mut m = sine_model();
    assert!(m.update(&[f64::NAN], &[0.0]).is_err());
    assert!(m.update(&[0.0], &[f64::INFINITY]).is_err());
    assert!(m.update(&[0.0, 1.0], &[0.0]).is_err());
    assert_eq!(m.n_samples(0), 20);
}

#[test]
fn forward_model_is_send_sync_clone() {
    fn check<T: Send + Sync + Clone + serde::Serialize + serde::de::DeserializeOwned>() {}
    check::<ForwardModel>();
    check::<ExactGp>();
    let m = sine_model();
    let d: &dyn Dynamics = &m;
    assert_eq!((d.state_dim(), d.action_dim()), (1, 0));
}

#[test]
fn gp_fit_from_data_scaled_start_avoids_the_all_noise_optimum_at_20_samples() {
    // 20 samples of a small-amplitude smooth function in large units: a unit start lands in the
    // "everything is noise" optimum; the data-scaled start must not.
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let x = rows(&mut rng, 20, 3, -7.0, 7.0);
    let y: Vec<f64> = x
        .iter()
        .map(|r| 1e-3 * (0.3 * r[0]).sin() + 2e-4 * r[1])
        .collect();
    let (gp, _) = ExactGp::fit(&x, &y, &GpFitConfig::default()).unwrap();
    let rms = (y.iter().map(|v| v * v).sum::<f64>() / 20.0).sqrt();
    assert!(
        gp.noise_std() < 0.1 * rms,
        "sn {} vs rms {rms}",
        gp.noise_std()
    );
    let q = [1.0, 2.0, 0.0];
    assert!((gp.predict_mean(&q) - (1e-3 * 0.3f64.sin() + 4e-4)).abs() < 0.1 * rms);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn variances_are_never_negative(
        seed in 0u64..1000,
        n in 1usize..25,
        sn in 1e-6f64..1.0,
        lam in 0.01f64..50.0,
        q in proptest::collection::vec(-4.0f64..4.0, 2),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let x = rows(&mut rng, n, 2, -2.0, 2.0);
        let y: Vec<f64> = x.iter().map(|r| r[0] - r[1]).collect();
        let h = Hyperparams { signal_var: 2.0, noise_std: sn, inv_sq_lengthscales: vec![lam, lam] };
        let gp = ExactGp::new(&x, &y, h).unwrap();
        let (_, v) = gp.predict(&q);
        prop_assert!(v >= 0.0);
        prop_assert!(v <= 2.0 + 1e-12);
        // at a training input too (the most cancellation-prone case)
        let (_, v0) = gp.predict(&x[0]);
        prop_assert!(v0 >= 0.0);
    }

    #[test]
    fn kernel_is_symmetric_and_positive_semidefinite(
        pts in proptest::collection::vec(proptest::collection::vec(-3.0f64..3.0, 4), 2..10),
        lam in proptest::collection::vec(0.01f64..10.0, 4),
        w in proptest::collection::vec(-1.0f64..1.0, 10),
    ) {
        let k = sensorimotor::gp::SqExpArd { signal_var: 0.7, inv_sq_lengthscales: lam };
        let n = pts.len();
        let m = k.matrix(&pts.concat(), n);
        let mut q = 0.0;
        for i in 0..n {
            for j in 0..n {
                prop_assert_eq!(m[i * n + j], m[j * n + i]);
                prop_assert_eq!(k.k(&pts[i], &pts[j]), k.k(&pts[j], &pts[i]));
                q += w[i] * m[i * n + j] * w[j];
            }
        }
        prop_assert!(q >= -1e-10, "w^T K w = {}", q);
    }
}

/// A training set of `benches/sklearn_compare.py` (15 inputs, one output, noise std 0.01).
fn compare_set(file: &str) -> (Vec<Vec<f64>>, Vec<f64>) {
    let text = std::fs::read_to_string(format!("{}/tests/data/{file}", env!("CARGO_MANIFEST_DIR")))
        .unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let x = rows.iter().map(|r| r[..15].to_vec()).collect();
    let y = rows.iter().map(|r| r[15]).collect();
    (x, y)
}

/// The two small-N sets of `benches/sklearn_compare.py` (seed 2) on which a fit without the
/// linear-regime start and the restarts at small N ends more than 1 nat below scikit-learn
/// 1.9.1's best likelihood (ARD RBF + white noise, 5 starts; its values recorded here): the
/// default fit (with those starts) is within 1 nat of it, the fit without them is not.
#[test]
fn the_default_fit_is_within_a_nat_of_scikit_learn_where_fewer_starts_are_not() {
    for (file, sk_lml) in [
        ("fit_dqd3_n20_seed2.csv", 54.179_798_781_601_22),
        ("fit_dq1_n50_seed2.csv", 152.330_557_558_288_46),
    ] {
        let (x, y) = compare_set(file);
        let (gp, _) = ExactGp::fit(&x, &y, &GpFitConfig::default()).unwrap();
        let ours = gp.log_marginal_likelihood();
        assert!(
            ours > sk_lml - 1.0,
            "{file}: ours {ours}, scikit-learn {sk_lml}"
        );
        let bare = GpFitConfig {
            linear_start: 0.0,
            small_restarts: 0,
            ..Default::default()
        };
        let (gp0, _) = ExactGp::fit(&x, &y, &bare).unwrap();
        let lml0 = gp0.log_marginal_likelihood();
        assert!(
            lml0 < sk_lml - 1.0,
            "{file}: without the extra starts {lml0}: the set shows no gap"
        );
    }
}
