//! The documentation is tested: every command shown in `README.md` and `docs/` runs, every link
//! stays inside the repository and resolves, and the README's claims table agrees with the
//! committed baseline.
//!
//! # Which commands, and how they run
//! - A documented command is a line of a fenced `sh` block whose first word is `sensorimotor`
//!   (or `$S`, the binary's path); a line ending in `\` continues on the next. A line starting
//!   with `sensorimotor` in a fenced block of another language fails the test: commands belong in
//!   `sh` blocks, where they are run. Lines of other programs (`cargo`, `python3`, `sbatch`,
//!   `parallel`, `git`) are not run.
//! - The commands of one Markdown file run in order through `sh -c`, in one fresh directory where
//!   `models/`, `experiments/` and `tests/` are the crate's (symbolic links) and
//!   `results/baseline/` is a copy. `sensorimotor` is on the PATH and `$S` names it, so a file's
//!   commands may use what its earlier commands wrote (`babble`, then `fit` on its CSV).
//! - The test narrows the work and nothing else ([`cut`]): `run` takes one seed (`--seed 0`
//!   unless a seed is given) without the true-model reference (`--true-model false`); `sweep`
//!   one seed (`--seeds 0..1`); `check` one experiment (`--only optimisation` unless `--only` is
//!   given); each on one thread (`--jobs 1`), so that the test binary's other tests, some of
//!   them timed, keep their cores. Every other flag, key and value runs as written.
//! - The results pages (`docs/results/`) record measurements of minutes to hours, so there `run`
//!   only resolves its spec (`--print-spec`), and `sweep` resolves and checks every cell of its
//!   grid but runs none (a `--shard` whose share is empty). Keys, values, models and seeds are
//!   still checked exactly as a full run checks them. A sweep whose directory a later command of
//!   the page reads (`compare`, `plot SWEEP_DIR`) runs as in the README, so that command runs too.
//! - A command passes when it exits 0 (or 1 for `run`, `sweep`, `check` and `merge`, where 1 is a
//!   negative result such as a claim that does not reproduce), prints no `error:` line, and
//!   leaves its `--out` path behind.
//! - [`NOT_RUN`] lists the commands this test cannot run, each with its reason; it must stay
//!   short, and each entry must still be in the docs.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::common;

/// Documented commands the test does not run, with the reason (exact text after joining the
/// continuation lines).
const NOT_RUN: &[(&str, &str)] = &[(
    "sensorimotor babble --model tests/data/light_seven_joint.xml --samples 300 --seed 1 --out l7-babble.csv",
    "about 4 minutes: on the light seven-joint arm each of the 300 samples runs the stopping \
     brake's bisection and the look-ahead ladder (babbling on that arm is tested in babble.rs)",
)];

/// At most this many commands may be exempt: the docs are tested, not the exceptions.
const MAX_NOT_RUN: usize = 3;

/// The only URLs the docs may link to: stable public references, each with what it is for.
const ALLOWED_URLS: &[(&str, &str)] = &[(
    "https://keepachangelog.com/en/1.1.0/",
    "CHANGELOG.md: the format it follows",
)];

/// A `--shard K/N` whose share holds no item of any grid: items are numbered from 0 and a
/// grid holds at most `MAX_SWEEP_ITEMS`, so no index leaves the remainder `N - 1`.
fn empty_shard() -> String {
    let n = sensorimotor::util::limits::MAX_SWEEP_ITEMS + 1;
    format!("{n}/{n}")
}

/// One documented command: where it is, and its text (continuations joined).
#[derive(Debug)]
struct DocCommand {
    file: String,
    line: usize,
    text: String,
}

/// Every Markdown file of the repository's documentation: the top-level `*.md` and `docs/`.
fn markdown_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "md") {
                out.push(p);
            }
        }
    }
    let root = common::root();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "md"))
        .collect();
    files.sort();
    walk(&root.join("docs"), &mut files);
    files
}

fn relative(path: &Path) -> String {
    path.strip_prefix(common::root())
        .unwrap_or(path)
        .display()
        .to_string()
}

/// Whether a line (trimmed) is a command of ours.
fn is_command(line: &str) -> bool {
    line.starts_with("sensorimotor ") || line.starts_with("$S ") || line == "sensorimotor"
}

/// The documented commands of one Markdown file; an error names a command outside an `sh` block.
fn commands(path: &Path) -> Result<Vec<DocCommand>, String> {
    let text = std::fs::read_to_string(path).unwrap();
    let file = relative(path);
    let mut out = Vec::new();
    let mut fence: Option<String> = None;
    let mut pending: Option<(usize, String)> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if let Some(rest) = line.strip_prefix("```") {
            fence = match fence {
                None => Some(rest.trim().to_string()),
                Some(_) => None,
            };
            continue;
        }
        let Some(lang) = fence.as_deref() else {
            continue;
        };
        if let Some((start, mut acc)) = pending.take() {
            match line.strip_suffix('\\') {
                Some(part) => {
                    acc.push_str(part);
                    pending = Some((start, acc));
                }
                None => {
                    acc.push_str(line);
                    out.push(DocCommand {
                        file: file.clone(),
                        line: start,
                        text: acc,
                    });
                }
            }
            continue;
        }
        if !is_command(line) {
            continue;
        }
        if lang != "sh" {
            return Err(format!(
                "{file}:{}: a command in a ```{lang} block (put commands in ```sh blocks, \
                 where tests/docs.rs runs them): {line}",
                i + 1
            ));
        }
        match line.strip_suffix('\\') {
            Some(part) => pending = Some((i + 1, part.to_string())),
            None => out.push(DocCommand {
                file: file.clone(),
                line: i + 1,
                text: line.to_string(),
            }),
        }
    }
    Ok(out)
}

/// A shell word of a command: its byte span in the text and its value without quotes.
struct Word {
    start: usize,
    end: usize,
    value: String,
}

/// The shell words of `cmd` before an unquoted `#` comment (quotes and backslashes as in `sh`;
/// enough for the flags this test reads and edits).
fn words(cmd: &str) -> Vec<Word> {
    let chars: Vec<(usize, char)> = cmd.char_indices().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let (start, c) = chars[i];
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        if c == '#' {
            break;
        }
        let mut value = String::new();
        let mut quote: Option<char> = None;
        while i < chars.len() {
            let c = chars[i].1;
            match quote {
                Some(q) if c == q => quote = None,
                Some(_) => value.push(c),
                None if c == '\'' || c == '"' => quote = Some(c),
                None if c == '\\' && i + 1 < chars.len() => {
                    i += 1;
                    value.push(chars[i].1);
                }
                None if c.is_whitespace() => break,
                None => value.push(c),
            }
            i += 1;
        }
        let end = chars.get(i).map_or(cmd.len(), |&(p, _)| p);
        out.push(Word { start, end, value });
    }
    out
}

/// Edits of a command's flags: replacements of word spans, then appended words.
struct Edit<'a> {
    text: &'a str,
    words: Vec<Word>,
    replace: Vec<(usize, usize, String)>,
    append: Vec<String>,
}

impl<'a> Edit<'a> {
    fn new(text: &'a str) -> Self {
        let words = words(text);
        // Drop the trailing comment: the command ends with its last word.
        let text = &text[..words.last().map_or(0, |w| w.end)];
        Edit {
            text,
            words,
            replace: Vec::new(),
            append: Vec::new(),
        }
    }

    fn position(&self, flag: &str) -> Option<usize> {
        self.words
            .iter()
            .position(|w| w.value == flag || w.value.starts_with(&format!("{flag}=")))
    }

    fn has(&self, flag: &str) -> bool {
        self.position(flag).is_some()
    }

    /// The flag's value after the cut, if the command gives one.
    fn value(&self, flag: &str) -> Option<String> {
        let k = self.position(flag)?;
        let w = &self.words[k];
        match w.value.strip_prefix(&format!("{flag}=")) {
            Some(v) => Some(v.to_string()),
            None => self.words.get(k + 1).map(|w| w.value.clone()),
        }
    }

    /// Sets `flag` to `value`: its given value is replaced, or the flag is appended.
    fn set(&mut self, flag: &str, value: &str) {
        match self.position(flag) {
            Some(k) if self.words[k].value == flag && k + 1 < self.words.len() => {
                let w = &self.words[k + 1];
                self.replace.push((w.start, w.end, value.to_string()));
                self.words[k + 1].value = value.to_string();
            }
            Some(k) => {
                let w = &self.words[k];
                self.replace
                    .push((w.start, w.end, format!("{flag}={value}")));
                self.words[k].value = format!("{flag}={value}");
            }
            None => self.append.push(format!("{flag} {value}")),
        }
    }

    /// Appends `flag value` unless the command gives the flag.
    fn default(&mut self, flag: &str, value: &str) {
        if !self.has(flag) {
            self.append.push(format!("{flag} {value}"));
        }
    }

    /// Appends a switch unless the command gives it.
    fn switch(&mut self, flag: &str) {
        if !self.has(flag) {
            self.append.push(flag.to_string());
        }
    }

    fn finish(mut self) -> String {
        self.replace.sort_by_key(|r| std::cmp::Reverse(r.0));
        let mut s = self.text.to_string();
        for (a, b, v) in &self.replace {
            s.replace_range(*a..*b, v);
        }
        for a in &self.append {
            s.push(' ');
            s.push_str(a);
        }
        s
    }
}

/// The subcommand of a documented command (`run`, `sweep`, ...).
fn subcommand(cmd: &str) -> String {
    words(cmd)
        .get(1)
        .map(|w| w.value.clone())
        .unwrap_or_default()
}

/// The command as the test runs it: the same, with less work (see the module doc), and the
/// `--out` path it must leave behind (none for a command that only resolves).
fn cut(cmd: &str, resolve_only: bool) -> (String, Option<String>) {
    let mut e = Edit::new(cmd);
    let mut leaves_out = true;
    match (subcommand(cmd).as_str(), resolve_only) {
        ("run", false) if !e.has("--print-spec") => {
            e.default("--seed", "0");
            e.set("--true-model", "false");
            e.set("--jobs", "1");
        }
        ("run", true) => {
            e.switch("--print-spec");
            leaves_out = false;
        }
        ("sweep", false) => {
            e.set("--seeds", "0..1");
            e.set("--jobs", "1");
        }
        ("sweep", true) => e.set("--shard", &empty_shard()),
        ("check", _) => {
            e.default("--only", "optimisation");
            e.set("--jobs", "1");
        }
        _ => {}
    }
    if e.has("--print-spec") {
        leaves_out = false;
    }
    let out = if leaves_out { e.value("--out") } else { None };
    (e.finish(), out)
}

/// Whether `cmd` names `dir` (or a cell of it, `dir@label`) as one of its arguments.
fn reads_dir(cmd: &str, dir: &str) -> bool {
    let dir = dir.trim_end_matches('/');
    words(cmd).iter().skip(2).any(|w| {
        let v = w.value.trim_end_matches('/');
        v == dir
            || v.strip_prefix(dir)
                .is_some_and(|rest| rest.starts_with('@'))
    })
}

/// Environment variables the documented commands may use (the Slurm example's), with the
/// values the test gives them.
const ENV: &[(&str, &str)] = &[("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_CPUS_PER_TASK", "1")];

fn expand(path: &str) -> String {
    let mut s = path.to_string();
    for (k, v) in ENV {
        s = s
            .replace(&format!("${{{k}}}"), v)
            .replace(&format!("${k}"), v);
    }
    s
}

/// A fresh directory with the crate's models, experiments and test data, and a copy of the
/// baseline.
fn workdir() -> tempfile::TempDir {
    fn copy_dir(from: &Path, to: &Path) {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(from).unwrap() {
            let p = e.unwrap().path();
            let dest = to.join(p.file_name().unwrap());
            if p.is_dir() {
                copy_dir(&p, &dest);
            } else {
                std::fs::copy(&p, &dest).unwrap();
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let root = common::root();
    for d in ["models", "experiments", "tests"] {
        std::os::unix::fs::symlink(root.join(d), dir.path().join(d)).unwrap();
    }
    copy_dir(
        &root.join("results/baseline"),
        &dir.path().join("results/baseline"),
    );
    dir
}

/// Runs the documented commands of the Markdown files under `docs_path` (a file or a
/// directory), each file's in order in its own directory; returns how many ran.
fn run_documented_commands(docs_path: &str, resolve_only: bool) -> usize {
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_sensorimotor"));
    let path_var = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let target = common::root().join(docs_path);
    let files: Vec<PathBuf> = markdown_files()
        .into_iter()
        .filter(|f| f.starts_with(&target))
        .collect();
    assert!(!files.is_empty(), "no Markdown file under {docs_path}");
    let exempt: BTreeSet<&str> = NOT_RUN.iter().map(|(c, _)| *c).collect();
    let mut failures = Vec::new();
    let mut ran = 0;
    for file in files {
        let cmds = commands(&file).unwrap_or_else(|e| panic!("{e}"));
        if cmds.is_empty() {
            continue;
        }
        let dir = workdir();
        let started = Instant::now();
        for (i, c) in cmds.iter().enumerate() {
            if exempt.contains(c.text.as_str()) {
                continue;
            }
            // A sweep whose directory a later command of the page reads (`compare`, `plot`)
            // runs as in the README (one seed), so that the later command is tested on it.
            let read_later = subcommand(&c.text) == "sweep"
                && Edit::new(&c.text)
                    .value("--out")
                    .is_some_and(|o| cmds[i + 1..].iter().any(|l| reads_dir(&l.text, &o)));
            let (cmd, out_path) = cut(&c.text, resolve_only && !read_later);
            let out = Command::new("sh")
                .arg("-c")
                .arg(&cmd)
                .current_dir(dir.path())
                .env("PATH", &path_var)
                .env("S", &bin)
                .envs(ENV.iter().copied())
                .output()
                .unwrap();
            ran += 1;
            let code = out.status.code();
            let negative_ok = matches!(
                subcommand(&c.text).as_str(),
                "run" | "sweep" | "check" | "merge"
            );
            let stderr = String::from_utf8_lossy(&out.stderr);
            let mut why = Vec::new();
            if !(code == Some(0) || (negative_ok && code == Some(1))) {
                why.push(format!("exit {code:?}"));
            }
            if let Some(l) = stderr.lines().find(|l| l.starts_with("error:")) {
                why.push(l.to_string());
            }
            if let Some(p) = &out_path {
                if !dir.path().join(expand(p)).exists() {
                    why.push(format!("left no {p}"));
                }
            }
            if !why.is_empty() {
                failures.push(format!(
                    "{}:{}: `{}` (run as `{cmd}`): {}",
                    c.file,
                    c.line,
                    c.text,
                    why.join("; ")
                ));
            }
        }
        eprintln!(
            "docs: {} commands of {} in {:.1} s",
            cmds.len(),
            relative(&file),
            started.elapsed().as_secs_f64()
        );
    }
    assert!(
        failures.is_empty(),
        "documented commands that fail:\n{}",
        failures.join("\n")
    );
    ran
}

#[test]
fn every_command_of_the_readme_runs() {
    let ran = run_documented_commands("README.md", false);
    assert!(ran >= 10, "only {ran} commands found in README.md");
}

#[test]
fn every_command_of_the_docs_runs() {
    run_documented_commands("docs/cluster.md", false);
    run_documented_commands("docs/FORMATS.md", false);
    run_documented_commands("docs/pr2-model.md", false);
    run_documented_commands("docs/own-arm.md", false);
}

#[test]
fn own_arm_lists_every_arm_env_setting() {
    // Every key of `arm.env` (the defaults serialised, so a new setting cannot be missed) has
    // its row in docs/own-arm.md's table, and the table names no key that does not exist.
    let text = std::fs::read_to_string(common::root().join("docs/own-arm.md")).unwrap();
    let table = toml::Table::try_from(sensorimotor::env::ArmConfig::default()).unwrap();
    let mut keys: BTreeSet<String> = table.keys().cloned().collect();
    // `velocity_limit_rad_s` is an Option; TOML serialises it as present here (Some(3.0)).
    keys.insert("velocity_limit_rad_s".into());
    let rows: BTreeSet<String> = text
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split('`').next())
        .map(str::to_string)
        .collect();
    assert_eq!(
        rows, keys,
        "docs/own-arm.md's table against ArmConfig's keys"
    );
}

#[test]
fn every_command_of_the_results_pages_resolves() {
    let ran = run_documented_commands("docs/results", true);
    assert!(ran >= 20, "only {ran} commands found in docs/results/");
}

#[test]
fn every_markdown_file_is_covered_by_a_docs_test() {
    // The three tests above cover README.md and docs/; a new top-level page or docs/ page
    // with commands must be added to one of them.
    let covered = [
        "README.md",
        "docs/cluster.md",
        "docs/FORMATS.md",
        "docs/pr2-model.md",
        "docs/own-arm.md",
    ];
    for f in markdown_files() {
        let rel = relative(&f);
        let n = commands(&f).unwrap_or_else(|e| panic!("{e}")).len();
        let is_covered = covered.contains(&rel.as_str()) || rel.starts_with("docs/results/");
        assert!(
            n == 0 || is_covered,
            "{rel} shows {n} commands but no test in tests/docs.rs runs them"
        );
    }
}

#[test]
fn the_readme_walks_through_every_main_command() {
    let cmds = commands(&common::root().join("README.md")).unwrap();
    let subs: BTreeSet<String> = cmds.iter().map(|c| subcommand(&c.text)).collect();
    for s in [
        "list", "run", "plot", "fit", "predict", "babble", "sweep", "check",
    ] {
        assert!(subs.contains(s), "README.md shows no `sensorimotor {s}`");
    }
}

#[test]
fn the_list_of_commands_not_run_is_short_and_current() {
    assert!(
        NOT_RUN.len() <= MAX_NOT_RUN,
        "{} commands exempt",
        NOT_RUN.len()
    );
    let all: BTreeSet<String> = markdown_files()
        .iter()
        .flat_map(|f| commands(f).unwrap())
        .map(|c| c.text)
        .collect();
    for (c, reason) in NOT_RUN {
        assert!(!reason.is_empty(), "`{c}` is exempt without a reason");
        assert!(all.contains(*c), "`{c}` is exempt but no longer documented");
    }
}

#[test]
fn the_cut_narrows_only_the_work() {
    let (c, out) = cut(
        "sensorimotor run learning --true-model true   # a comment",
        false,
    );
    assert_eq!(
        c,
        "sensorimotor run learning --true-model false --seed 0 --jobs 1"
    );
    assert_eq!(out, None);
    let (c, _) = cut(
        "sensorimotor run adaptation --seed 3 --set payload_kg=0.5",
        false,
    );
    assert_eq!(
        c,
        "sensorimotor run adaptation --seed 3 --set payload_kg=0.5 --true-model false --jobs 1"
    );
    let (c, out) = cut(
        "sensorimotor sweep x --set 'a=\"p\",\"q\"' --seeds 0..20 --jobs \"${N}\" --out s/x",
        false,
    );
    assert_eq!(
        c,
        "sensorimotor sweep x --set 'a=\"p\",\"q\"' --seeds 0..1 --jobs 1 --out s/x"
    );
    assert_eq!(out.as_deref(), Some("s/x"));
    let (c, _) = cut("sensorimotor sweep x --seeds=0..9", true);
    assert_eq!(
        c,
        format!(
            "sensorimotor sweep x --seeds=0..9 --shard {}",
            empty_shard()
        )
    );
    let (c, out) = cut("sensorimotor run x --out r", true);
    assert_eq!(c, "sensorimotor run x --out r --print-spec");
    assert_eq!(out, None);
    let (c, _) = cut("sensorimotor check", false);
    assert_eq!(c, "sensorimotor check --only optimisation --jobs 1");
}

#[test]
fn commands_are_found_in_sh_blocks_only_and_across_continuations() {
    let dir = tempfile::tempdir().unwrap();
    let md = dir.path().join("x.md");
    std::fs::write(
        &md,
        "text sensorimotor list\n```sh\nsensorimotor run a \\\n    --seed 1\ncargo build\n```\n",
    )
    .unwrap();
    let c = commands(&md).unwrap();
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].text, "sensorimotor run a --seed 1");
    assert_eq!(c[0].line, 3);
    std::fs::write(&md, "```text\nsensorimotor list\n```\n").unwrap();
    assert!(commands(&md).unwrap_err().contains("```text block"));
}

/// Markdown link targets, `[text](target)` and `![alt](target)`, with their line numbers.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut rest = line;
        while let Some(k) = rest.find("](") {
            rest = &rest[k + 2..];
            if let Some(end) = rest.find(')') {
                out.push((i + 1, rest[..end].to_string()));
                rest = &rest[end..];
            }
        }
    }
    out
}

#[test]
fn every_link_of_the_docs_resolves_inside_the_repository() {
    let root = common::root().canonicalize().unwrap();
    let mut bad = Vec::new();
    for f in markdown_files() {
        let text = std::fs::read_to_string(&f).unwrap();
        for (line, target) in links(&text) {
            let at = format!("{}:{line}: {target}", relative(&f));
            if target.contains("://") {
                if !ALLOWED_URLS.iter().any(|(u, _)| *u == target) {
                    bad.push(format!(
                        "{at}: a URL (cite a file of the repository, or add a stable public \
                         reference to ALLOWED_URLS with its reason)"
                    ));
                }
                continue;
            }
            let file_part = target.split('#').next().unwrap();
            if file_part.is_empty() {
                continue;
            }
            match f.parent().unwrap().join(file_part).canonicalize() {
                Ok(p) if p.starts_with(&root) => {}
                Ok(_) => bad.push(format!("{at}: leaves the repository")),
                Err(_) => bad.push(format!("{at}: no such file")),
            }
        }
    }
    assert!(bad.is_empty(), "broken links:\n{}", bad.join("\n"));
}

#[test]
fn no_file_of_the_repository_cites_a_path_outside_it() {
    // Spelled in two halves so that this file does not match itself.
    let patterns = [
        concat!("..", "/shared"),
        concat!("/wo", "rk/"),
        concat!("/ho", "me/"),
        concat!("/ro", "ot/"),
        // Notes of the project's sessions, which live outside the repository.
        concat!("DESIGN", ".md"),
        concat!("STYLE", ".md"),
        concat!("HELPERS", ".md"),
        concat!("mujoco-2.2", ".md"),
        concat!("pr2-right-arm", ".md"),
    ];
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let root = common::root();
    let mut files = Vec::new();
    for d in [
        "src",
        "tests",
        "benches",
        "scripts",
        "experiments",
        "models",
        "docs",
        ".ci",
    ] {
        walk(&root.join(d), &mut files);
    }
    for f in [
        "README.md",
        "ARCHITECTURE.md",
        "CHANGELOG.md",
        "build.rs",
        "Cargo.toml",
    ] {
        files.push(root.join(f));
    }
    let mut bad = Vec::new();
    for f in files {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue; // binary files (figures)
        };
        for (i, line) in text.lines().enumerate() {
            if let Some(p) = patterns.iter().find(|p| line.contains(*p)) {
                bad.push(format!("{}:{}: {p}: {}", relative(&f), i + 1, line.trim()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "paths outside the repository:\n{}",
        bad.join("\n")
    );
}

fn claims_table(args: &[&str]) -> std::process::Output {
    Command::new("python3")
        .arg(common::root().join("scripts/claims_table.py"))
        .args(args)
        .current_dir(common::root())
        .output()
        .expect("python3 runs scripts/claims_table.py (scripts/install-deps.sh installs it)")
}

#[test]
fn the_readme_claims_table_agrees_with_the_baseline() {
    let out = claims_table(&["--check"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_claims_table_check_fails_when_readme_and_baseline_disagree() {
    let readme = std::fs::read_to_string(common::root().join("README.md")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("README.md");
    let copy_arg = copy.to_str().unwrap();
    let check = |text: &str| {
        std::fs::write(&copy, text).unwrap();
        let out = claims_table(&["--check", "--readme", copy_arg]);
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    assert_eq!(check(&readme).0, Some(0));
    // A value of the table edited by hand (C5b, a claim that fails in the baseline).
    let row = readme
        .lines()
        .find(|l| l.starts_with("| C5b |"))
        .expect("the table has a C5b row");
    let (code, err) = check(&readme.replace(row, &row.replace("**FAIL**", "pass")));
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("differs"), "{err}");
    // A failing claim without its line in the why-list.
    let why = readme
        .lines()
        .find(|l| l.starts_with("- **C5b** (`relevance`)"))
        .expect("the why-list has a C5b line");
    let (code, err) = check(&readme.replace(why, "- C5b moved"));
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("C5b (`relevance`) fails"), "{err}");
    // A why-line for a claim that passes.
    let (code, err) = check(&readme.replace(why, &format!("{why}\n- **C1** (`learning`): x")));
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("C1 (`learning`) has a why-line"), "{err}");
}

#[test]
fn documented_sweeps_write_to_different_folders() {
    // A user who follows the README and then docs/cluster.md must not resume (or be refused by)
    // the README's sweep: every sweep the docs show outside the results pages writes its own
    // folder (`--out`, else the default `sweeps/<experiment>`).
    let mut seen: Vec<(String, String)> = Vec::new();
    for f in markdown_files() {
        if relative(&f).starts_with("docs/results/") {
            continue;
        }
        for c in commands(&f).unwrap_or_else(|e| panic!("{e}")) {
            if subcommand(&c.text) != "sweep" {
                continue;
            }
            let e = Edit::new(&c.text);
            let exp = e.words.get(2).map(|w| w.value.clone()).unwrap_or_default();
            let out = e.value("--out").unwrap_or(format!("sweeps/{exp}"));
            let at = format!("{}:{}", c.file, c.line);
            if let Some((_, other)) = seen.iter().find(|(o, _)| *o == out) {
                panic!("{at} and {other} both sweep into {out}: give one of them its own --out");
            }
            seen.push((out, at));
        }
    }
    assert!(seen.len() >= 3, "{seen:?}");
}

#[test]
fn the_default_output_folders_are_git_ignored() {
    let ignore = std::fs::read_to_string(common::root().join(".gitignore")).unwrap();
    for folder in ["/runs", "/sweeps", "/comparisons"] {
        assert!(
            ignore.lines().any(|l| l == folder),
            "{folder} not in .gitignore"
        );
    }
}

#[test]
fn formats_says_how_run_all_runs() {
    let text = std::fs::read_to_string(common::root().join("docs/FORMATS.md")).unwrap();
    assert!(
        !text.contains("in file-name order and prints"),
        "run all is not sequential"
    );
    assert!(text.contains("`run all` runs every `experiments/*.toml` at once"));
}

#[test]
fn every_reference_in_the_claims_table_has_its_unit() {
    // The stock PID's settling time is in control periods; "periods 3.02" alone says none.
    let readme = std::fs::read_to_string(common::root().join("README.md")).unwrap();
    assert!(
        !readme.contains("stock PID, periods"),
        "unit-less reference label"
    );
    assert!(readme.contains("stock PID (control periods) 3.02"));
}

/// The fenced `toml` blocks of a Markdown file that are experiment specs (a top-level `name`
/// and `description`, as every spec has): (line of the fence, text).
fn spec_blocks(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut block: Option<(usize, String)> = None;
    for (i, line) in text.lines().enumerate() {
        match (&mut block, line.trim_start()) {
            (None, l) if l.starts_with("```toml") => block = Some((i + 1, String::new())),
            (Some(_), l) if l.starts_with("```") => {
                let (at, body) = block.take().unwrap();
                let is_spec = body.lines().any(|l| l.starts_with("name ="))
                    && body.lines().any(|l| l.starts_with("description ="));
                if is_spec {
                    out.push((at, body));
                }
            }
            (Some((_, body)), _) => {
                body.push_str(line);
                body.push('\n');
            }
            _ => {}
        }
    }
    out
}

#[test]
fn every_example_spec_of_the_docs_runs_and_passes() {
    let mut found = 0;
    for file in markdown_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        for (line, body) in spec_blocks(&text) {
            found += 1;
            let dir = workdir();
            let spec = dir.path().join("example.toml");
            std::fs::write(&spec, &body).unwrap();
            let o = common::bin()
                .current_dir(dir.path())
                .args([
                    "run",
                    "example.toml",
                    "--seed",
                    "0",
                    "--true-model",
                    "false",
                ])
                .args(["--jobs", "1", "--out", "runs"])
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{}:{line}: the example spec does not run and pass:\n{}{}",
                relative(&file),
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
    // FORMATS §1's spec, at least.
    assert!(found >= 1, "no example spec found in the docs");
}

/// Every `sensorimotor` command's `--help` (subcommands of subcommands too): (command words,
/// text).
fn help_texts() -> Vec<(Vec<String>, String)> {
    fn walk(words: Vec<String>, out: &mut Vec<(Vec<String>, String)>) {
        let o = common::bin().args(&words).arg("--help").output().unwrap();
        assert!(o.status.success(), "{words:?} --help");
        let text = String::from_utf8(o.stdout).unwrap();
        let subs: Vec<String> = text
            .lines()
            .skip_while(|l| !l.starts_with("Commands:"))
            .skip(1)
            .take_while(|l| l.starts_with("  "))
            .filter_map(|l| l.split_whitespace().next().map(String::from))
            .filter(|s| s != "help")
            .collect();
        out.push((words.clone(), text));
        for s in subs {
            let mut w = words.clone();
            w.push(s);
            walk(w, out);
        }
    }
    let mut out = Vec::new();
    walk(Vec::new(), &mut out);
    out
}

/// The examples of an option's help line: a backquoted `--flag value`, or a backquoted bare
/// value of the line's own flag (`0..8` in `--seeds`' help): (flag, value).
fn help_examples(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for line in text.lines() {
        let Some(flag) = line
            .split_whitespace()
            .find(|w| w.starts_with("--"))
            .filter(|_| line.trim_start().starts_with('-'))
        else {
            continue;
        };
        let flag = flag.trim_end_matches(',').to_string();
        let takes_value = line.contains(&format!("{flag} <"));
        for (i, span) in line.split('`').enumerate() {
            if i % 2 == 0 {
                continue;
            }
            if let Some((f, v)) = span.split_once(' ').filter(|_| span.starts_with("--")) {
                out.push((f.to_string(), v.to_string()));
            } else if takes_value
                && !span.is_empty()
                && span
                    .chars()
                    .all(|c| c.is_ascii_digit() || ".,=/".contains(c))
            {
                out.push((flag.clone(), span.to_string()));
            }
        }
    }
    out
}

#[test]
fn every_example_of_the_help_texts_runs() {
    let experiments: Vec<String> = std::fs::read_dir(common::root().join("experiments"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml").then(|| p.file_stem().unwrap().to_string_lossy().into())
        })
        .collect();
    let out = tempfile::tempdir().unwrap();
    let mut tried = 0;
    let mut failures = Vec::new();
    for (words, text) in help_texts() {
        for (flag, value) in help_examples(&text) {
            tried += 1;
            let command = words.join(" ");
            // Each example must work on some named experiment; the work is cut as the docs
            // test cuts it (`run` only resolves, `sweep` runs an empty share of its grid).
            let works = |exp: &str| -> bool {
                let mut c = common::bin();
                c.current_dir(common::root()).args(&words).arg(exp);
                c.args([flag.as_str(), value.as_str()]);
                match command.as_str() {
                    "run" => {
                        c.arg("--print-spec");
                    }
                    "sweep" => {
                        if flag != "--seeds" {
                            c.args(["--seeds", "0..1"]);
                        }
                        if flag != "--shard" {
                            c.args(["--shard", &empty_shard()]);
                        }
                        c.args(["--quiet", "--out"]);
                        c.arg(out.path().join(format!("s{tried}-{exp}")));
                    }
                    _ => return false,
                }
                c.output().unwrap().status.success()
            };
            if !experiments.iter().any(|e| works(e)) {
                failures.push(format!(
                    "`sensorimotor {command} --help` shows `{flag} {value}`, which no experiment accepts (or `{command}`'s examples are not run by this test: add it)"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // run's --set, sweep's --set, --seeds (three) and --shard, at least.
    assert!(tried >= 6, "only {tried} examples found in the help texts");
}
