//! The input files of a run or a sweep, read once. A run hashes each file its result depends on
//! (its identity, `provenance.toml`'s `inputs`) and every seed (every cell) uses those same
//! bytes, so a file edited while the run goes on changes nothing: not a later seed, not the
//! recorded hash. Files are keyed by their canonical path ([`crate::util::canonical_path`]).
//! What MuJoCo reads by itself (an MJCF's `<include>`, meshes) is not snapshotted.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The bytes of every input file read so far (see the module doc). Shared by clones.
#[derive(Debug, Clone, Default)]
pub struct InputFiles {
    files: Arc<Mutex<BTreeMap<PathBuf, Arc<[u8]>>>>,
}

impl InputFiles {
    /// An empty snapshot: each file is read on its first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// The bytes of `path`: read from disk the first time, the same bytes every time after.
    pub fn read(&self, path: &Path) -> std::io::Result<Arc<[u8]>> {
        let key = crate::util::canonical_path(path);
        let mut files = self.files.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(bytes) = files.get(&key) {
            return Ok(bytes.clone());
        }
        let bytes: Arc<[u8]> = std::fs::read(&key)?.into();
        files.insert(key, bytes.clone());
        Ok(bytes)
    }

    /// `path`'s bytes as UTF-8 text ([`InputFiles::read`]).
    pub fn read_text(&self, path: &Path) -> std::io::Result<String> {
        let bytes = self.read(path)?;
        String::from_utf8(bytes.to_vec()).map_err(|_| {
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "the file is not UTF-8 text",
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_edited_after_its_first_read_reads_as_it_was() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("arm.xml");
        std::fs::write(&p, "first").unwrap();
        let files = InputFiles::new();
        assert_eq!(&*files.read(&p).unwrap(), b"first");
        std::fs::write(&p, "second").unwrap();
        assert_eq!(&*files.read(&p).unwrap(), b"first");
        // by any spelling of the path, and through a clone
        let other = dir.path().join(".").join("arm.xml");
        assert_eq!(files.clone().read_text(&other).unwrap(), "first");
        // a fresh snapshot reads the file as it is now
        assert_eq!(&*InputFiles::new().read(&p).unwrap(), b"second");
    }
}
