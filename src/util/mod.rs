//! Small helpers shared by every module: atomic file writes, checked values ([`Checked`]), the
//! bounds on work-scaling numbers ([`limits`]), statistics ([`stats`]: means, intervals, paired
//! tests, and the one rule for non-finite values), terminal tables ([`text_table`]), content
//! hashes and same-file tests, and the reporter of a seed's long work ([`work`]).

mod checked;
mod inert;
pub mod limits;
pub mod stats;
mod text_table;
pub mod work;

pub use checked::{Checked, Validate};
pub use inert::Inert;
pub use text_table::text_table;

use std::io::Write;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// SHA-256 of `bytes`, as 64 lowercase hex digits.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in digest {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

/// The first 16 hex digits (64 bits) of the SHA-256 of `bytes`: the short name of a result (a
/// resolved spec, an identity, a sweep cell). SHA-256 is the crate's one hash: whatever names a
/// result or a file's contents uses it, so no second, weaker hash has to be reasoned about; 64
/// bits keep the names short while a collision among a user's results stays negligible.
pub fn short_hash(bytes: &[u8]) -> String {
    sha256_hex(bytes)[..16].to_string()
}

/// A serde error message in the words of the file's format rather than Rust's: `expected f64`
/// becomes `expected a number`, `expected usize` `expected a whole number`, `expected struct
/// ModelFile with 5 elements` `expected a table of keys`, `sequence` `an array`, `map` `a table`
/// (the words of TOML; a JSON object is a table).
pub fn plain_serde_message(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg;
    while let Some(i) = rest.find("expected ") {
        out.push_str(&rest[..i + "expected ".len()]);
        rest = &rest[i + "expected ".len()..];
        let word_end = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        let word = &rest[..word_end];
        let plain = match word {
            "f64" | "f32" => Some("a number"),
            "usize" | "u64" | "u32" | "u16" | "u8" => Some("a whole number >= 0"),
            "isize" | "i64" | "i32" | "i16" | "i8" => Some("a whole number"),
            "bool" => Some("true or false"),
            _ => None,
        };
        if let Some(p) = plain {
            out.push_str(p);
            rest = &rest[word_end..];
        } else if let Some(after) = rest.strip_prefix("struct ") {
            // `struct Name` and an optional ` with N elements`.
            let name_end = after
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(after.len());
            let mut tail = &after[name_end..];
            if let Some(t) = tail.strip_prefix(" with ") {
                if let Some(e) = t.find(" elements") {
                    tail = &t[e + " elements".len()..];
                }
            }
            out.push_str("a table of keys");
            rest = tail;
        }
    }
    out.push_str(rest);
    out.replace("expected a sequence", "expected an array")
        .replace("type: sequence", "type: an array")
        .replace("type: map", "type: a table")
        .replace("expected a map", "expected a table")
}

/// SHA-256 of a file's contents ([`sha256_hex`]).
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    Ok(sha256_hex(&std::fs::read(path)?))
}

/// `path` made absolute and free of `.`/`..` and symbolic links as far as it exists: the
/// existing ancestor is canonicalised and the rest appended (so a file about to be written has
/// a canonical name too).
pub fn canonical_path(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let joined = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .unwrap_or_else(|_| PathBuf::from("."))
            .join(path)
    };
    // `.` and `..` lexically (the part that does not exist has no links to follow).
    let mut abs = PathBuf::new();
    for c in joined.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                abs.pop();
            }
            other => abs.push(other),
        }
    }
    let mut rest = Vec::new();
    let mut cur = abs.as_path();
    loop {
        if let Ok(p) = std::fs::canonicalize(cur) {
            let mut out = p;
            for part in rest.iter().rev() {
                out.push(part);
            }
            return out;
        }
        match (cur.parent(), cur.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                cur = parent;
            }
            _ => return abs,
        }
    }
}

/// Whether `a` and `b` name the same file: the same canonical path, or (on Unix) the same
/// device and inode (hard links). A path that does not exist is the same as another only by name.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if canonical_path(a) == canonical_path(b) {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return ma.dev() == mb.dev() && ma.ino() == mb.ino();
        }
    }
    false
}

/// Whether `inner` is `outer` or lies inside it (canonical paths).
pub fn is_within(inner: &Path, outer: &Path) -> bool {
    canonical_path(inner).starts_with(canonical_path(outer))
}

/// Whether process `pid` of this host is running (Linux: `/proc/<pid>` exists). Where that
/// cannot be told, it is assumed to run (so nothing of it is removed).
pub fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc_dir = Path::new("/proc");
    if !proc_dir.join("self").exists() {
        return true;
    }
    proc_dir.join(pid.to_string()).exists()
}

/// The pid in the name of a temporary file of [`write_atomic`] (`.<name>.tmp.<pid>.<random>`).
pub fn temp_file_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let (_, tail) = rest.rsplit_once(".tmp.")?;
    let (pid, random) = tail.split_once('.')?;
    if random.is_empty() || !random.chars().all(|c| c.is_ascii_alphanumeric()) {
        return None;
    }
    pid.parse().ok()
}

/// Removes the temporary files that [`write_atomic`] calls of processes no longer running left
/// in `dir` (a process killed between creating and renaming its temporary file). Returns how many.
pub fn remove_stale_temp_files(dir: &Path) -> usize {
    remove_stale_temp_files_of(dir, None)
}

/// [`remove_stale_temp_files`], restricted to the temporary files of target `name` when given
/// (`.<name>.tmp.<pid>.<random>`).
fn remove_stale_temp_files_of(dir: &Path, name: Option<&str>) -> usize {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return 0;
    };
    let prefix = name.map(|n| format!(".{n}.tmp."));
    let mut n = 0;
    for e in rd.flatten() {
        let file = e.file_name();
        let Some(file) = file.to_str() else {
            continue;
        };
        if prefix.as_deref().is_some_and(|p| !file.starts_with(p)) {
            continue;
        }
        let Some(pid) = temp_file_pid(file) else {
            continue;
        };
        if !process_alive(pid) && std::fs::remove_file(e.path()).is_ok() {
            n += 1;
        }
    }
    n
}

/// [`write_atomic`] for a file a user names (`fit --out`, `predict --out`, `babble --out`): a
/// writer of this file killed before its rename left its temporary file, and this write
/// supersedes it, so it goes first (only a dead process's, only this file's). It reads the
/// directory once; writers of many files into one directory (a sweep's cells) clean up once for
/// the directory instead ([`remove_stale_temp_files`]).
pub fn write_atomic_output(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let (Some(dir), Some(name)) = (path.parent(), path.file_name().and_then(|s| s.to_str())) {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        remove_stale_temp_files_of(dir, Some(name));
    }
    write_atomic(path, bytes)
}

/// Writes `bytes` to `path` atomically: into a temporary file in the same directory
/// (`tempfile`'s `NamedTempFile`, named `.<name>.tmp.<pid>.<random>` so that
/// [`remove_stale_temp_files`] can tell a dead writer's leftovers), flushed and synced, then
/// renamed over `path` (`persist`). A crash leaves either the old file or the new one, never a
/// half-written file; on an error the temporary file is removed. The parent directory is created
/// if missing. The file gets the permissions a plain `File::create` would (0o666 less the umask),
/// not the temporary file's private 0o600.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::ErrorKind;
    // A path that exists and is no regular file (a device such as /dev/null or /dev/stdout, a
    // fifo) is written in place: renaming over it would replace the device with a plain file.
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            return Err(std::io::Error::new(
                ErrorKind::IsADirectory,
                "is a directory: give a file path",
            ));
        }
        if !meta.is_file() {
            let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
            f.write_all(bytes)?;
            return f.flush();
        }
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    // Name the ancestor that is a file (`create_dir_all` would only say "File exists").
    if let Some(file) = dir.ancestors().find(|a| a.is_file()) {
        return Err(std::io::Error::new(
            ErrorKind::NotADirectory,
            format!("{} is a file, not a directory", file.display()),
        ));
    }
    std::fs::create_dir_all(dir)?;
    let stem = path.file_name().and_then(|s| s.to_str()).unwrap_or("out");
    let prefix = format!(".{stem}.tmp.{}.", std::process::id());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn serde_messages_lose_their_rust_type_names() {
        use super::plain_serde_message as p;
        assert_eq!(
            p("invalid type: string \"x\", expected f64"),
            "invalid type: string \"x\", expected a number"
        );
        assert_eq!(
            p("invalid length 0, expected struct ModelFile with 5 elements"),
            "invalid length 0, expected a table of keys"
        );
        assert_eq!(
            p("invalid type: sequence, expected struct Hyperparams"),
            "invalid type: an array, expected a table of keys"
        );
        assert_eq!(
            p("invalid value: integer `-1`, expected usize"),
            "invalid value: integer `-1`, expected a whole number >= 0"
        );
        assert_eq!(p("missing field `inputs`"), "missing field `inputs`");
    }

    use super::*;

    #[test]
    fn write_atomic_replaces_and_leaves_no_temp() {
        let d = std::env::temp_dir().join(format!("sm-atomic-{}", std::process::id()));
        let p = d.join("sub/x.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let n = std::fs::read_dir(p.parent().unwrap()).unwrap().count();
        assert_eq!(n, 1, "temporary files left behind");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
            let plain = d.join("sub/plain.txt");
            std::fs::write(&plain, b"x").unwrap();
            let plain_mode = std::fs::metadata(&plain).unwrap().permissions().mode() & 0o777;
            assert_eq!(
                mode, plain_mode,
                "an atomic write gets a plain file's permissions"
            );
        }
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn sha256_of_known_strings() {
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(short_hash(b"abc"), "ba7816bf8f01cfea");
    }

    #[test]
    fn same_file_sees_through_dots_links_and_missing_files() {
        let d = tempfile::tempdir().unwrap();
        let a = d.path().join("a.csv");
        std::fs::write(&a, "x").unwrap();
        assert!(same_file(&a, &d.path().join("./sub/../a.csv")));
        let link = d.path().join("b.csv");
        std::fs::hard_link(&a, &link).unwrap();
        assert!(same_file(&a, &link));
        assert!(!same_file(&a, &d.path().join("c.csv")));
        let missing = d.path().join("new/x.json");
        assert!(same_file(&missing, &d.path().join("new/../new/x.json")));
        assert!(is_within(&d.path().join("new/x"), d.path()));
        assert!(!is_within(d.path(), &d.path().join("new")));
    }

    #[test]
    fn a_failed_write_leaves_no_temporary_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("c.json");
        // A write that cannot rename (the target is a directory) removes its temporary file.
        std::fs::create_dir(&p).unwrap();
        assert!(write_atomic(&p, b"x").is_err());
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn stale_temp_files_of_dead_processes_are_removed() {
        assert_eq!(temp_file_pid(".x.json.tmp.123.0"), Some(123));
        assert_eq!(temp_file_pid(".x.json.tmp.123.aZ09xy"), Some(123));
        assert_eq!(temp_file_pid("x.json"), None);
        assert_eq!(temp_file_pid(".x.json.tmp.123."), None);
        let d = tempfile::tempdir().unwrap();
        // pid 4194304 is above Linux's pid_max limit, so no process has it.
        std::fs::write(d.path().join(".c.json.tmp.4194304.0"), "").unwrap();
        let mine = format!(".c.json.tmp.{}.0", std::process::id());
        std::fs::write(d.path().join(&mine), "").unwrap();
        assert_eq!(remove_stale_temp_files(d.path()), 1);
        assert!(d.path().join(mine).exists());
    }

    #[test]
    fn an_output_write_removes_a_dead_writers_temp_file_of_the_same_target_only() {
        let d = tempfile::tempdir().unwrap();
        // pid 4194304 is above Linux's pid_max limit, so no process has it.
        let dead_same = d.path().join(".model.json.tmp.4194304.ab12");
        let dead_other = d.path().join(".other.json.tmp.4194304.ab12");
        std::fs::write(&dead_same, "half").unwrap();
        std::fs::write(&dead_other, "half").unwrap();
        write_atomic_output(&d.path().join("model.json"), b"{}").unwrap();
        assert!(
            !dead_same.exists(),
            "the dead writer's staging file of model.json stays"
        );
        assert!(
            dead_other.exists(),
            "another target's staging file was removed"
        );
        assert_eq!(std::fs::read(d.path().join("model.json")).unwrap(), b"{}");
    }
}
