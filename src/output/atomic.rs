//! Files a user sees are written whole or not at all: the content goes to a temporary file in
//! the target's own directory (so the rename cannot cross file systems), which is synced and
//! then renamed over the target. A killed run leaves the old file or nothing, never half a file,
//! and a failed write removes its temporary.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::OutputError;

/// Create `dir` (and its parents) if needed and check that files can be created in it.
pub fn ensure_dir(dir: &Path) -> Result<(), OutputError> {
    let fail = |source| OutputError::Write {
        path: dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(fail)?;
    tempfile::Builder::new()
        .prefix(".polypack-probe")
        .tempfile_in(dir)
        .map(drop)
        .map_err(fail)
}

/// Write `bytes` to `path` atomically (see the module doc); creates the directory.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_with(path, |tmp| {
        let mut f = std::fs::OpenOptions::new().write(true).open(tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })
    .map_err(|e| OutputError::Write {
        path: path.to_path_buf(),
        source: match e {
            WithError::Io(source) | WithError::Fill(source) => source,
        },
    })
}

/// What [`write_with`] can fail on: the temporary file itself, or the caller's filling of it.
#[derive(Debug)]
pub enum WithError<E> {
    /// Creating, or renaming the temporary file failed.
    Io(std::io::Error),
    /// The caller's `fill` failed.
    Fill(E),
}

/// Let `fill` write the content to a temporary path (same directory and extension as `path`,
/// for writers that pick the format from the name), then rename it to `path`. On any failure
/// the temporary file is removed and `path` is untouched. Creates the directory.
pub fn write_with<E>(
    path: &Path,
    fill: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), WithError<E>> {
    let dir = parent_dir(path);
    std::fs::create_dir_all(&dir).map_err(WithError::Io)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let suffix = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(&suffix)
        .tempfile_in(&dir)
        .map_err(WithError::Io)?;
    fill(tmp.path()).map_err(WithError::Fill)?;
    publish_mode(tmp.path()).map_err(WithError::Io)?;
    tmp.persist(path).map_err(|e| WithError::Io(e.error))?;
    Ok(())
}

/// Give a finished temporary the ordinary mode of a user's file (0644 on Unix; temporaries
/// are created 0600).
fn publish_mode(path: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o644))?;
    }
    #[cfg(not(unix))]
    let _ = path;
    Ok(())
}

/// The directory a file path lives in (`.` for a bare file name).
fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn writes_whole_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub").join("a.txt");
        write_file(&path, b"first").unwrap();
        write_file(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&path).unwrap().permissions().mode();
            assert_eq!(mode & 0o777, 0o644);
        }
        assert_eq!(entries(&dir.path().join("sub")), vec!["a.txt"]);
    }

    #[test]
    fn failed_fill_leaves_target_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.png");
        write_file(&path, b"old").unwrap();
        let r = write_with(&path, |tmp| {
            assert!(tmp.to_string_lossy().ends_with(".png"));
            Err::<(), _>("boom")
        });
        assert!(matches!(r, Err(WithError::Fill("boom"))));
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(entries(dir.path()), vec!["b.png"]);
    }

    #[test]
    fn unwritable_directory_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("plain");
        std::fs::write(&file, b"x").unwrap();
        let target = file.join("out");
        let e = ensure_dir(&target).unwrap_err();
        assert!(e.to_string().starts_with("cannot write "), "{e}");
        assert!(write_file(&target.join("c.csv"), b"x").is_err());
        assert_eq!(entries(dir.path()), vec!["plain"]);
    }
}
