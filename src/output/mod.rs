//! Science-side output files: atomic writes, the particle list as CSV, a snapshot picture of a
//! packing coloured by contact count, and the accessible-domain picture. No middleware here.

pub mod atomic;
pub mod domain_plot;
pub(crate) mod fonts;
pub mod pack;
pub mod particles_csv;
pub mod snapshot;

use std::path::PathBuf;

/// Why an output file could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The file system refused (directory not creatable, disk full, not writable, …).
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file or directory concerned.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file concerned.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A file's content does not have the expected format.
    #[error("{}:{line}: {message}", path.display())]
    Format {
        /// The file concerned.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// The plotting library failed while drawing.
    #[error("cannot draw {}: {message}", path.display())]
    Draw {
        /// The picture concerned.
        path: PathBuf,
        /// The plotting library's message.
        message: String,
    },
}
