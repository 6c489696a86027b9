//! [`EnvReport`]: what the environment does to an arm, as applied: gravity compensation, the
//! safety controller, the payload body and the stock PID's gains. `model info` prints it in full
//! ([`EnvReport::detailed`]), `run` as four lines per arm ([`EnvReport::summary`]), so that a
//! user's arm is never changed silently.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::arm::{Arm, JointKind};
use super::{EnvError, JointSafety, PidGains, PID_NUMERIC_PREFIX, SAFETY_NUMERIC_PREFIX};

/// Where a value of one joint comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The spec or config (`arm.env.safety`, `baselines.pid_gains`).
    Config,
    /// The model's `<numeric name="...:<joint>">`.
    Model,
    /// The config's fallback (`arm.env.velocity_gain`).
    Fallback,
}

/// The payload body as the arm sees it.
#[derive(Debug, Clone, PartialEq)]
pub enum PayloadReport {
    /// The model has no body of that name: a payload cannot be set.
    Missing {
        /// The configured name (`arm.env.payload_body`).
        name: String,
    },
    /// The body exists but no controlled joint moves it: a payload there changes nothing.
    NotCarried {
        /// The body's name.
        name: String,
    },
    /// The body exists and the controlled joints carry it.
    Carried {
        /// The body's name.
        name: String,
        /// Its mass now (kg).
        kg: f64,
        /// The controlled joints whose motion carries it, in state order.
        joints: Vec<String>,
    },
}

/// What the environment applies to an arm (see the module's doc).
#[derive(Debug, Clone, PartialEq)]
pub struct EnvReport {
    /// Gravity compensation: `None` when off, else the number of bodies and their total mass (kg).
    pub gravity_compensation: Option<(usize, f64)>,
    /// The velocity limit of the safety controller (`None`: off).
    pub velocity_limit: Option<f64>,
    /// Its unit, from the controlled joints' kinds (`rad/s`, `m/s`, or both).
    pub velocity_unit: &'static str,
    /// Per controlled joint: its name, safety controller and where it comes from.
    pub safety: Vec<(String, JointSafety, Source)>,
    /// The payload body.
    pub payload: PayloadReport,
    /// Per controlled joint: its PID gains and where they come from (`None`: missing).
    pub pid: Vec<(String, Option<(PidGains, Source)>)>,
}

impl Arm {
    /// What the environment applies to this arm; `pid_gains` are the gains a spec gives
    /// (`baselines.pid_gains`), which replace the model's.
    pub fn env_report(
        &self,
        pid_gains: &BTreeMap<String, PidGains>,
    ) -> Result<EnvReport, EnvError> {
        let cfg = self.config();
        let model = self.model();
        let gravity_compensation = cfg.gravity_compensation.then(|| {
            let bodies = self.compensated_bodies();
            let kg = bodies.iter().fold(0.0, |sum, &b| sum + model.body_mass(b));
            (bodies.len(), kg)
        });
        let safety = self
            .joints()
            .iter()
            .map(|j| {
                let source = if cfg.safety.contains_key(&j.name) {
                    Source::Config
                } else if model
                    .numeric(&format!("{SAFETY_NUMERIC_PREFIX}{}", j.name))
                    .is_some()
                {
                    Source::Model
                } else {
                    Source::Fallback
                };
                (j.name.clone(), j.safety.clone(), source)
            })
            .collect();
        let payload = match self.payload_body_id() {
            None => PayloadReport::Missing {
                name: cfg.payload_body.clone(),
            },
            Some(b) => {
                let joints = self.joints_carrying(b);
                if joints.is_empty() {
                    PayloadReport::NotCarried {
                        name: cfg.payload_body.clone(),
                    }
                } else {
                    PayloadReport::Carried {
                        name: cfg.payload_body.clone(),
                        kg: self.payload(),
                        joints,
                    }
                }
            }
        };
        let pid = self
            .joints()
            .iter()
            .zip(self.model_pid_gains()?)
            .map(|(j, m)| {
                let g = match pid_gains.get(&j.name) {
                    Some(g) => Some((*g, Source::Config)),
                    None => m.map(|g| (g, Source::Model)),
                };
                (j.name.clone(), g)
            })
            .collect();
        Ok(EnvReport {
            gravity_compensation,
            velocity_limit: cfg.velocity_limit_rad_s,
            velocity_unit: velocity_unit(self),
            safety,
            payload,
            pid,
        })
    }

    /// The controlled joints whose motion carries body `b` (its ancestors among their bodies).
    pub(super) fn joints_carrying(&self, b: usize) -> Vec<String> {
        let model = self.model();
        self.joints()
            .iter()
            .filter(|j| model.body_in_subtree(b, model.jnt_bodyid(j.joint_id)))
            .map(|j| j.name.clone())
            .collect()
    }
}

fn velocity_unit(arm: &Arm) -> &'static str {
    let hinges = arm
        .joints()
        .iter()
        .filter(|j| j.kind == JointKind::Hinge)
        .count();
    match (hinges, arm.n_joints() - hinges) {
        (_, 0) => "rad/s",
        (0, _) => "m/s",
        _ => "rad/s for hinges, m/s for slides",
    }
}

fn safety_source(s: Source) -> &'static str {
    match s {
        Source::Config => "arm.env.safety",
        Source::Model => "the model's <numeric name=\"safety:<joint>\">",
        Source::Fallback => {
            "arm.env.velocity_gain (no gains of its own; at most half the gain at which the clamp rings at the joint's inertia)"
        }
    }
}

fn pid_source(s: Source) -> &'static str {
    match s {
        Source::Config => "baselines.pid_gains",
        Source::Model | Source::Fallback => "the model's <numeric name=\"pid:<joint>\">",
    }
}

/// `a, b from x; c from y`: names grouped by what they come from, in first-seen order (`every
/// joint from x` when they all come from one place).
fn grouped<'a>(items: impl Iterator<Item = (&'a str, &'static str)>) -> String {
    let mut groups: Vec<(&'static str, Vec<&'a str>)> = Vec::new();
    for (name, from) in items {
        match groups.iter_mut().find(|(f, _)| *f == from) {
            Some((_, names)) => names.push(name),
            None => groups.push((from, vec![name])),
        }
    }
    if let [(from, _)] = groups[..] {
        return format!("every joint from {from}");
    }
    groups
        .iter()
        .map(|(from, names)| format!("{} from {from}", names.join(", ")))
        .collect::<Vec<_>>()
        .join("; ")
}

impl EnvReport {
    fn gravity_line(&self) -> String {
        match self.gravity_compensation {
            Some((n, kg)) => format!(
                "gravity compensation: on (arm.env.gravity_compensation): the weight of the {n} {} the controlled joints move ({kg:.3} kg, the payload body's subtree excluded) is cancelled at every physics step; a payload still feels gravity",
                if n == 1 { "body" } else { "bodies" }
            ),
            None => "gravity compensation: off (arm.env.gravity_compensation = false): gravity acts on the whole arm".to_string(),
        }
    }

    fn safety_line(&self) -> String {
        match self.velocity_limit {
            Some(v) => format!(
                "safety controller: on, velocity limit {v} {} (arm.env.velocity_limit_rad_s); it cuts the effort of a joint past that limit or its soft limits at every physics step",
                self.velocity_unit
            ),
            None => "safety controller: off (arm.env.velocity_limit_rad_s unset): efforts are only clipped to the actuators' control ranges".to_string(),
        }
    }

    fn payload_line(&self) -> String {
        match &self.payload {
            PayloadReport::Missing { name } => format!(
                "payload body: none: the model has no body `{name}` (arm.env.payload_body), so no payload can be set"
            ),
            PayloadReport::NotCarried { name } => format!(
                "payload body: `{name}` (arm.env.payload_body) is moved by no controlled joint: a payload there would change nothing, so setting one is an error"
            ),
            PayloadReport::Carried { name, kg, joints } if joints.len() == self.safety.len() => {
                format!("payload body: `{name}` (arm.env.payload_body), {kg} kg now, carried by every controlled joint")
            }
            PayloadReport::Carried { name, kg, joints } => format!(
                "payload body: `{name}` (arm.env.payload_body), {kg} kg now, carried by {} of the {} controlled joints ({})",
                joints.len(),
                self.safety.len(),
                joints.join(", ")
            ),
        }
    }

    fn missing_pid(&self) -> Vec<&str> {
        self.pid
            .iter()
            .filter(|(_, g)| g.is_none())
            .map(|(n, _)| n.as_str())
            .collect()
    }

    /// Four lines: gravity compensation, safety controller (with where each joint's gains come
    /// from), payload body, and with `pid` the PID gains. What `run` prints for each arm.
    pub fn summary(&self, pid: bool) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{}", self.gravity_line());
        let _ = write!(out, "{}", self.safety_line());
        if self.velocity_limit.is_some() {
            let from = grouped(
                self.safety
                    .iter()
                    .map(|(n, _, s)| (n.as_str(), safety_source(*s))),
            );
            let _ = write!(out, "; gains of {from}");
        }
        out.push('\n');
        let _ = writeln!(out, "{}", self.payload_line());
        if !pid {
            return out;
        }
        let missing = self.missing_pid();
        let given = grouped(
            self.pid
                .iter()
                .filter_map(|(n, g)| g.map(|(_, s)| (n.as_str(), pid_source(s)))),
        );
        let _ = if missing.is_empty() {
            writeln!(out, "PID gains (the stock-PID reference): {given}")
        } else {
            writeln!(
                out,
                "PID gains (the stock-PID reference): missing for {} (give them as baselines.pid_gains or <numeric name=\"pid:<joint>\" data=\"p i d i_clamp\">; without them the reference is not run){}",
                missing.join(", "),
                if given.is_empty() { String::new() } else { format!("; {given}") }
            )
        };
        out
    }

    /// The same in full: each joint's safety controller and PID gains as a table. What
    /// `model info` prints.
    pub fn detailed(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{}", self.gravity_line());
        let _ = writeln!(out, "{}", self.safety_line());
        if self.velocity_limit.is_some() {
            let rows: Vec<Vec<String>> = self
                .safety
                .iter()
                .map(|(n, s, src)| {
                    vec![
                        n.clone(),
                        format!("{}", s.k_velocity),
                        format!("{}", s.k_position),
                        match s.soft_limits {
                            Some([lo, hi]) if s.k_position > 0.0 => format!("[{lo}, {hi}]"),
                            _ => "none".to_string(),
                        },
                        safety_source(*src).to_string(),
                    ]
                })
                .collect();
            let header = ["joint", "k_velocity", "k_position", "soft limits", "from"];
            indent(&mut out, &crate::util::text_table(&header, &rows));
        }
        let _ = writeln!(out, "{}", self.payload_line());
        let _ = writeln!(
            out,
            "PID gains (the stock-PID reference of the control studies; baselines.pid_gains replaces them):"
        );
        let rows: Vec<Vec<String>> = self
            .pid
            .iter()
            .map(|(n, g)| match g {
                Some((g, src)) => vec![
                    n.clone(),
                    format!("{}", g.p),
                    format!("{}", g.i),
                    format!("{}", g.d),
                    format!("{}", g.i_clamp),
                    pid_source(*src).to_string(),
                ],
                None => vec![
                    n.clone(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    format!("missing (add <numeric name=\"{PID_NUMERIC_PREFIX}{n}\" data=\"p i d i_clamp\">)"),
                ],
            })
            .collect();
        let header = ["joint", "p", "i", "d", "i_clamp", "from"];
        indent(&mut out, &crate::util::text_table(&header, &rows));
        out
    }
}

fn indent(out: &mut String, table: &str) {
    for line in table.lines() {
        let _ = writeln!(out, "  {line}");
    }
}
