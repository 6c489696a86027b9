//! `plot`: every figure as SVG and PNG, and what it does without data.

use std::collections::BTreeMap;
use std::path::Path;

use sensorimotor::experiment::plot::{self, PlotOptions};

use crate::common;

fn write(p: &Path, s: &str) {
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(p, s).unwrap();
}

fn synthetic_trajectory(payload: bool, wobble: f64) -> String {
    let mut s = String::from("time,phase,q.j1,qd.j1,tau.j1,target.j1,q.j2,qd.j2,tau.j2,target.j2,pred_err,replaced,payload_kg,decide_s\n");
    for i in 0..200 {
        let t = i as f64 * 0.05;
        let phase = if i < 40 { "babble" } else { "control" };
        let target1 = if i < 100 { 0.5 } else { -0.3 };
        let q1 = target1 * (1.0 - (-(t % 5.0)).exp()) + wobble * (3.0 * t).sin() * (-t).exp();
        let p = if payload && (120..160).contains(&i) {
            0.3
        } else {
            0.0
        };
        s.push_str(&format!(
            "{t},{phase},{q1},{},{},{target1},{},{},{},0.2,{},{},{p},0.001\n",
            (3.0 * t).cos(),
            (2.0 * t).sin(),
            0.1 * t.cos(),
            -0.2,
            t.cos(),
            0.01 * (t - 6.0).abs(),
            if p > 0.0 && i % 5 == 0 { 1 } else { 0 }
        ));
    }
    s
}

#[test]
fn plot_draws_every_figure_as_svg_and_png() {
    let d = tempfile::tempdir().unwrap();
    let seed = d.path().join("run/seed-0");
    write(
        &seed.join("trajectory.csv"),
        &synthetic_trajectory(true, 0.0),
    );
    write(
        &seed.join("trajectory_relevance.csv"),
        &synthetic_trajectory(false, 0.0),
    );
    write(
        &seed.join("trajectory_no_relevance.csv"),
        &synthetic_trajectory(false, 0.3),
    );
    let mut grid = String::from("a.j1,a.j2,cost\n");
    for i in 0..21 {
        for j in 0..21 {
            let (x, y) = (-1.0 + 0.1 * i as f64, -1.0 + 0.1 * j as f64);
            grid.push_str(&format!(
                "{x},{y},{}\n",
                (x - 0.3).powi(2) + 2.0 * (y + 0.2).powi(2)
            ));
        }
    }
    write(&seed.join("cost_grid.csv"), &grid);
    let mut paths = String::from("start,iter,a.j1,a.j2,cost\n");
    for s in 0..3 {
        for it in 0..10 {
            let f = 0.7f64.powi(it);
            let (x, y) = (0.3 + (s as f64 - 1.0) * 0.8 * f, -0.2 + 0.7 * f);
            paths.push_str(&format!("{s},{it},{x},{y},0\n"));
        }
    }
    write(&seed.join("rprop_paths.csv"), &paths);
    let mut ard = String::from("iteration,output,input,weight\n");
    for it in [0, 1, 5, 10, 20] {
        for o in ["dq.j1", "dq.j2", "dqd.j1"] {
            for i in ["q.j1", "q.j2", "qd.j1", "qd.j2", "tau.j1", "tau.j2"] {
                ard.push_str(&format!(
                    "{it},{o},{i},{}\n",
                    ((it as f64 + o.len() as f64 * i.len() as f64) % 7.0) / 7.0
                ));
            }
        }
    }
    write(&seed.join("ard.csv"), &ard);
    let mut tree =
        String::from("node,parent,on_path,cost,variance,q.j1,qd.j1,tau.j1,q.j2,qd.j2,tau.j2\n");
    for n in 0..60 {
        let parent = if n == 0 { -1 } else { (n - 1) / 2 };
        let on_path = [0, 1, 3, 7, 15, 31].contains(&n) as i32;
        let a = n as f64 * 0.37;
        tree.push_str(&format!(
            "{n},{parent},{on_path},{},0.01,{},{},{},0,0,0\n",
            n as f64 * 0.1,
            a.cos() * n as f64 / 60.0,
            a.sin() * n as f64 / 60.0,
            (a * 2.0).sin()
        ));
    }
    write(&seed.join("tree.csv"), &tree);

    let r = plot::plot(&d.path().join("run"), &PlotOptions::default()).unwrap();
    assert_eq!(
        r.drawn,
        vec!["fig3", "fig6", "fig4", "fig5", "fig7", "fig8"],
        "{:?}",
        r.skipped
    );
    for fig in ["fig3", "fig4", "fig5", "fig6", "fig7", "fig8"] {
        let svg = std::fs::read_to_string(seed.join(format!("figures/{fig}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.len() > 5_000 && svg.contains("<text"),
            "{fig}.svg is trivial"
        );
        if fig == "fig5" {
            assert!(
                svg.contains("orange outline: the output") && svg.contains("own qd and tau"),
                "fig5 outlines unexplained"
            );
        }
        let png = std::fs::read(seed.join(format!("figures/{fig}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert!(
            png.len() > 10_000,
            "{fig}.png is trivial ({} bytes)",
            png.len()
        );
    }
}

#[test]
fn plot_skips_figures_without_csvs_and_errors_without_any() {
    let d = tempfile::tempdir().unwrap();
    write(
        &d.path().join("seed-2/trajectory.csv"),
        &synthetic_trajectory(false, 0.0),
    );
    let r = plot::plot(
        d.path(),
        &PlotOptions {
            out: Some(d.path().join("figs")),
            ..PlotOptions::default()
        },
    )
    .unwrap();
    assert_eq!(r.drawn, vec!["fig3"]);
    let skipped: BTreeMap<String, String> = r.skipped.into_iter().collect();
    assert!(skipped.contains_key("fig6") && skipped.contains_key("fig8"));
    assert!(d.path().join("figs/fig3.png").is_file());
    let empty = tempfile::tempdir().unwrap();
    assert!(plot::plot(empty.path(), &PlotOptions::default()).is_err());
    // Through the binary: no CSVs -> exit 2.
    let o = common::bin()
        .arg("plot")
        .arg(empty.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// Runs `sensorimotor plot DIR` under a deadline: a figure must finish, not spin.
fn plot_within(dir: &Path, secs: u64) -> std::process::Output {
    common::bin()
        .arg("plot")
        .arg(dir)
        .timeout(std::time::Duration::from_secs(secs))
        .output()
        .unwrap_or_else(|e| panic!("`plot {}`: {e}", dir.display()))
}

#[test]
fn figures_finish_fast_whatever_their_data_range() {
    let d = tempfile::tempdir().unwrap();
    let grid = |f: &dyn Fn(usize) -> String| {
        let mut s = String::from("a.j1,a.j2,cost\n");
        for k in 0..25 {
            s.push_str(&format!(
                "{},{},{}\n",
                (k / 5) as f64 * 0.1,
                (k % 5) as f64 * 0.1,
                f(k)
            ));
        }
        s
    };
    let traj = |f: &dyn Fn(usize) -> String| {
        let mut s = String::from("time,phase,q.j1,tau.j1,target.j1,pred_err,replaced,payload_kg\n");
        for i in 0..60 {
            s.push_str(&format!("{},control,{}\n", i as f64 * 0.1, f(i)));
        }
        s
    };
    let tree = |v: &str| {
        let mut s = String::from("node,parent,on_path,cost,variance,q.j1,qd.j1,tau.j1\n");
        for n in 0..20 {
            let x = if n == 7 {
                v.to_string()
            } else {
                format!("{}", n as f64 * 0.1)
            };
            s.push_str(&format!("{n},{},0,0,0,{x},{x},{x}\n", n as i64 - 1));
        }
        s
    };
    // (case, file, contents, the figure it must draw)
    let cases: Vec<(&str, &str, String, &str)> = vec![
        (
            "cost-huge",
            "cost_grid.csv",
            grid(&|k| {
                if k == 12 {
                    "1.7e308".into()
                } else {
                    k.to_string()
                }
            }),
            "fig4",
        ),
        (
            "cost-both",
            "cost_grid.csv",
            grid(&|k| match k {
                3 => "-1.7e308".into(),
                12 => "1.7e308".into(),
                _ => k.to_string(),
            }),
            "fig4",
        ),
        (
            "cost-flat-huge",
            "cost_grid.csv",
            grid(&|_| "1.7e308".into()),
            "fig4",
        ),
        (
            "cost-tiny-spread",
            "cost_grid.csv",
            grid(&|k| format!("{}", 1e300 * (1.0 + k as f64 * 1e-15))),
            "fig4",
        ),
        (
            "q-huge",
            "trajectory.csv",
            traj(&|i| {
                format!(
                    "{},0.5,0.2,0.01,0,{}",
                    if i == 10 { "1e308" } else { "0.1" },
                    if i > 30 { 0.3 } else { 0.0 }
                )
            }),
            "fig3",
        ),
        (
            "q-both",
            "trajectory.csv",
            traj(&|i| {
                format!(
                    "{},0.5,0.2,0.01,0,{}",
                    match i {
                        10 => "-1e308",
                        11 => "1e308",
                        _ => "0.1",
                    },
                    if i > 30 { 0.3 } else { 0.0 }
                )
            }),
            "fig6",
        ),
        (
            "tau-err-huge",
            "trajectory.csv",
            traj(&|i| {
                format!(
                    "0.1,{},0.2,{},1,0.3",
                    if i == 5 { "1e308" } else { "0.5" },
                    if i == 9 { "-1e308" } else { "0.01" }
                )
            }),
            "fig6",
        ),
        (
            "q-flat-huge",
            "trajectory.csv",
            traj(&|_| "1e308,1e308,1e308,1e308,0,0".into()),
            "fig3",
        ),
        ("tree-huge", "tree.csv", tree("1e308"), "fig8"),
        (
            "tree-both",
            "tree.csv",
            tree("-1.7e308").replace("\n3,2,0,0,0,0.30000000000000004", "\n3,2,0,0,0,1.7e308"),
            "fig8",
        ),
    ];
    for (case, file, text, fig) in cases {
        let dir = d.path().join(case);
        write(&dir.join(file), &text);
        if file == "trajectory.csv" {
            write(&dir.join("trajectory_relevance.csv"), &text);
            write(&dir.join("trajectory_no_relevance.csv"), &text);
        }
        let o = plot_within(&dir, 60);
        assert!(
            o.status.success(),
            "{case}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let png = dir.join(format!("figures/{fig}.png"));
        assert!(png.is_file(), "{case}: no {}", png.display());
    }
}

/// A trajectory of the named joints (positions settle on 0.5 after 2 s of babbling).
fn trajectory_of(joints: &[&str]) -> String {
    let mut s = String::from("time,phase");
    for j in joints {
        s.push_str(&format!(",q.{j},tau.{j},target.{j}"));
    }
    s.push('\n');
    for i in 0..80 {
        let t = i as f64 * 0.1;
        s.push_str(&format!(
            "{t},{}",
            if t < 2.0 { "babble" } else { "control" }
        ));
        for (k, _) in joints.iter().enumerate() {
            let q = 0.5 * (1.0 - (-(t - 2.0).max(0.0)).exp()) + 0.01 * k as f64;
            s.push_str(&format!(",{q},{},0.5", 0.1 * (t + k as f64).sin()));
        }
        s.push('\n');
    }
    s
}

#[test]
fn fig7_draws_the_two_matching_runs_and_refuses_unlike_ones() {
    let d = tempfile::tempdir().unwrap();
    let seed = d.path().join("seed-0");
    // trajectory.csv is the five-joint loop; Fig. 7 must not draw it.
    write(
        &seed.join("trajectory.csv"),
        &trajectory_of(&["a1", "a2", "wrist3", "wrist4", "wrist5"]),
    );
    write(
        &seed.join("trajectory_relevance.csv"),
        &trajectory_of(&["a1", "a2"]),
    );
    write(
        &seed.join("trajectory_no_relevance.csv"),
        &trajectory_of(&["a1", "a2"]),
    );
    let r = plot::plot(d.path(), &PlotOptions::default()).unwrap();
    assert!(r.drawn.contains(&"fig7".to_string()), "{:?}", r.skipped);
    let svg = std::fs::read_to_string(seed.join("figures/fig7.svg")).unwrap();
    for needle in [
        "a1: with relevance",
        "a2: with relevance",
        "a1: without relevance",
        "a2: without relevance",
    ] {
        assert!(svg.contains(needle), "fig7.svg lacks {needle:?}");
    }
    assert!(!svg.contains("wrist"), "fig7 drew trajectory.csv's joints");

    // Runs of different joints: an error naming both files, exit 2.
    write(
        &seed.join("trajectory_no_relevance.csv"),
        &trajectory_of(&["a1"]),
    );
    let e = plot::plot(d.path(), &PlotOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("trajectory_relevance.csv")
            && e.contains("trajectory_no_relevance.csv")
            && e.contains("same joints"),
        "{e}"
    );
    let o = common::bin().arg("plot").arg(d.path()).output().unwrap();
    assert_eq!(o.status.code(), Some(2));

    // Without the run with relevance, Fig. 7 is skipped (not drawn from trajectory.csv).
    std::fs::remove_file(seed.join("trajectory_relevance.csv")).unwrap();
    let r = plot::plot(d.path(), &PlotOptions::default()).unwrap();
    assert!(!r.drawn.contains(&"fig7".to_string()));
    assert!(r
        .skipped
        .iter()
        .any(|(f, why)| f == "fig7" && why.contains("trajectory_relevance.csv")));
}

#[test]
fn figure_units_follow_the_joint_kinds_of_the_runs_model() {
    let d = tempfile::tempdir().unwrap();
    let model = d.path().join("arm.xml");
    write(
        &model,
        r#"<mujoco><worldbody><body name="b1"><joint name="h" type="hinge" axis="0 1 0"/>
        <geom type="capsule" size="0.05" fromto="0 0 0 0.3 0 0" mass="1"/>
        <body name="b2" pos="0.3 0 0"><joint name="s" type="slide" axis="1 0 0" limited="true" range="-0.2 0.2"/>
        <geom type="sphere" size="0.05" mass="0.5"/></body></body></worldbody>
        <actuator><motor joint="h" ctrllimited="true" ctrlrange="-5 5"/>
        <motor joint="s" ctrllimited="true" ctrlrange="-5 5"/></actuator></mujoco>"#,
    );
    let run = d.path().join("run");
    write(
        &run.join("provenance.toml"),
        &format!(
            "[[inputs]]\npath = {:?}\nsha256 = \"0\"\n",
            model.display().to_string()
        ),
    );
    write(
        &run.join("spec.resolved.toml"),
        "[params.targets]\ntolerance = 0.07\ntolerance_m = 0.03\n",
    );
    write(
        &run.join("seed-3/trajectory.csv"),
        &trajectory_of(&["h", "s"]),
    );
    plot::plot(&run, &PlotOptions::default()).unwrap();
    let svg = std::fs::read_to_string(run.join("seed-3/figures/fig3.svg")).unwrap();
    for needle in [
        "q [rad]",
        "q [m]",
        "tau [N m]",
        "tau [N]",
        "seed 3",
        "target ± 0.07 rad",
        "target ± 0.03 m",
        "settled",
    ] {
        assert!(svg.contains(needle), "fig3.svg lacks {needle:?}");
    }
    assert!(
        !svg.contains("rad or m"),
        "generic unit on a run whose model gives the kinds"
    );
    assert!(
        !svg.contains(">-0<") && !svg.contains(">-0.0<"),
        "a -0 tick"
    );

    // Figs. 4 and 8: the actions are efforts, the tree's axes positions and velocities; the
    // grid minimum, the goal and the markers named in a legend.
    let mut grid = String::from("a.h,a.s,cost\n");
    for k in 0..36 {
        let (x, y) = ((k / 6) as f64 - 2.5, (k % 6) as f64 - 2.5);
        grid.push_str(&format!("{x},{y},{}\n", (x - 1.5).powi(2) + y * y));
    }
    write(&run.join("seed-3/cost_grid.csv"), &grid);
    write(
        &run.join("seed-3/rprop_paths.csv"),
        "start,iter,a.h,a.s,cost\n0,0,-2,2,0\n0,1,0,1,0\n0,2,1.5,0,0\n",
    );
    write(
        &run.join("seed-3/tree.csv"),
        "node,parent,on_path,q.h,qd.h,tau.h\n0,-1,1,0,0,0\n1,0,1,0.2,0.3,1\n2,1,1,0.4,0,2\n",
    );
    let mut traj = trajectory_of(&["h", "s"]);
    traj.push_str("8.0,plan,0.1,0,0.45,0.5,0,0.5\n");
    write(&run.join("seed-3/trajectory.csv"), &traj);
    plot::plot(&run, &PlotOptions::default()).unwrap();
    let fig4 = std::fs::read_to_string(run.join("seed-3/figures/fig4.svg")).unwrap();
    for needle in [
        "a.h: action [N m]",
        "a.s: action [N]",
        "grid minimum",
        "start",
        "end",
    ] {
        assert!(fig4.contains(needle), "fig4.svg lacks {needle:?}");
    }
    let fig8 = std::fs::read_to_string(run.join("seed-3/figures/fig8.svg")).unwrap();
    for needle in [
        "q.h [rad]",
        "qd.h [rad/s]",
        "tau.h [N m]",
        "goal",
        "planned path",
    ] {
        assert!(fig8.contains(needle), "fig8.svg lacks {needle:?}");
    }

    // The same CSVs without the run's files: units are generic, the default tolerance.
    let bare = d.path().join("bare");
    write(&bare.join("trajectory.csv"), &trajectory_of(&["h"]));
    plot::plot(&bare, &PlotOptions::default()).unwrap();
    let svg = std::fs::read_to_string(bare.join("figures/fig3.svg")).unwrap();
    assert!(svg.contains("q [rad or m]") && svg.contains("target ± 0.05 rad"));
}
