//! Resource limits on user input: the size of the files a command reads, the number of grid
//! points, samples and iterations a command may ask for. A bad or hostile input is refused
//! before anything is allocated, with the file or key, the value and the limit (issue 16:
//! bounded resources).
//!
//! Owns: [`read_text`] (every input file goes through it: a regular file, at most its kind's
//! cap), the documented limits ([`Limit`]) and the process-wide factor that raises them
//! ([`raise`], the CLI's `--raise-limits`). Uses nothing of the crate (a leaf module).
//!
//! Why one process-wide factor instead of a parameter: the limits guard a dozen entry points
//! (loaders, grids, protocols) whose signatures should not carry a safety net; the factor is
//! set once by the binary before any work and never changes a result, only whether an input is
//! refused.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

/// Errors of reading an input file.
#[derive(Debug, Error)]
pub enum InputFileError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A directory, FIFO, socket or device: reading it could block or never end.
    #[error("{path}: expected a regular file, found {found}")]
    NotAFile { path: PathBuf, found: &'static str },
    #[error(
        "{path}: {size_bytes} bytes, more than the {cap_bytes}-byte limit for a {kind} (raise it with --raise-limits)"
    )]
    TooLarge {
        path: PathBuf,
        kind: &'static str,
        size_bytes: u64,
        cap_bytes: u64,
    },
    #[error("{path}: not UTF-8 text (byte {offset})")]
    NotUtf8 { path: PathBuf, offset: usize },
}

/// A limit exceeded by a request (a grid, a sample count, an iteration count).
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "`{key}` = {found} asks for {requested:.3e} {unit}, more than the limit of {limit:.3e} (raise it with --raise-limits)"
)]
pub struct LimitExceeded {
    pub key: String,
    pub found: String,
    pub requested: f64,
    pub unit: &'static str,
    pub limit: f64,
}

/// The documented limits (README "Limits"), before [`raise`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// Bytes of a TOML model or scenario file (the shipped ones are under 10 kB).
    TomlBytes,
    /// Bytes of a URDF file (the shipped one is 20 kB).
    UrdfBytes,
    /// Bytes of a CSV file of measured data (≈ 25 million rows: hours at kHz rates).
    CsvBytes,
    /// Values along one axis of a design grid.
    GridValues,
    /// Geometry evaluations of a design search (the thesis atlas is ≈ 1e10, 20 s here).
    Evaluations,
    /// Lab-rate samples a run simulates in all (at 1024 Hz, ≈ 68 min; a sample holds ≈ 50
    /// channels, so ≈ 1.7 GB at the limit).
    RunSamples,
    /// Iterations of an iterative method (drive compensation, a genetic fit's generations).
    Iterations,
    /// Random sets of a Monte Carlo or design-force study; variants of a what-if study.
    Sets,
    /// Bytes of a JSON file the tool wrote and reads back (a study's manifest and results; a
    /// manifest of 1e5 variants is ≈ 40 MB).
    JsonBytes,
}

impl Limit {
    fn base(self) -> f64 {
        match self {
            Limit::TomlBytes => 4.0 * MIB,
            Limit::UrdfBytes => 16.0 * MIB,
            Limit::CsvBytes => 1024.0 * MIB,
            Limit::GridValues => 1.0e6,
            Limit::Evaluations => 5.0e10,
            Limit::RunSamples => 4_194_304.0,
            Limit::Iterations => 1.0e4,
            Limit::Sets => 1.0e5,
            Limit::JsonBytes => 256.0 * MIB,
        }
    }

    /// The limit in force (the base value times the factor of [`raise`]).
    pub fn value(self) -> f64 {
        self.base() * factor()
    }

    /// `Ok` when `requested` is within the limit; the error names the key and the value.
    pub fn check(
        self,
        key: impl Into<String>,
        found: impl std::fmt::Display,
        requested: f64,
        unit: &'static str,
    ) -> Result<(), LimitExceeded> {
        let limit = self.value();
        // NaN requests are refused too: a count that is not a number is not within a limit.
        if requested <= limit {
            Ok(())
        } else {
            Err(LimitExceeded {
                key: key.into(),
                found: found.to_string(),
                requested,
                unit,
                limit,
            })
        }
    }
}

const MIB: f64 = 1024.0 * 1024.0;

/// The factor every limit is multiplied by, as f64 bits (1.0 until [`raise`]).
static FACTOR_BITS: AtomicU64 = AtomicU64::new(0x3FF0_0000_0000_0000);

fn factor() -> f64 {
    f64::from_bits(FACTOR_BITS.load(Ordering::Relaxed))
}

/// Multiply every limit by `factor` (≥ 1, finite); called once by the binary before any work.
/// Returns the factor refused when it is not ≥ 1 and finite.
pub fn raise(factor: f64) -> Result<(), f64> {
    if factor.is_finite() && factor >= 1.0 {
        FACTOR_BITS.store(factor.to_bits(), Ordering::Relaxed);
        Ok(())
    } else {
        Err(factor)
    }
}

/// Read a text input file: it must be a regular file (after following symlinks) of at most the
/// cap of its kind, and UTF-8. The read itself is bounded too, so a file that grows while it is
/// read cannot exhaust memory.
pub fn read_text(path: &Path, cap: Limit, kind: &'static str) -> Result<String, InputFileError> {
    let bytes = read_bytes(path, cap, kind)?;
    String::from_utf8(bytes).map_err(|e| InputFileError::NotUtf8 {
        path: path.to_path_buf(),
        offset: e.utf8_error().valid_up_to(),
    })
}

/// [`read_text`] without the UTF-8 check.
pub fn read_bytes(path: &Path, cap: Limit, kind: &'static str) -> Result<Vec<u8>, InputFileError> {
    let file = open_regular(path, cap, kind)?;
    let cap_bytes = cap.value() as u64;
    let mut bytes = Vec::new();
    file.take(cap_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|source| io(path, source))?;
    if bytes.len() as u64 > cap_bytes {
        return Err(too_large(path, kind, bytes.len() as u64, cap_bytes));
    }
    Ok(bytes)
}

/// Open an input file for streaming after the same checks as [`read_text`] (regular file,
/// within the cap at opening).
pub fn open_regular(
    path: &Path,
    cap: Limit,
    kind: &'static str,
) -> Result<std::fs::File, InputFileError> {
    // metadata() follows symlinks (a loop is an I/O error); checking the type before opening
    // matters: opening a FIFO for reading blocks until a writer appears.
    let meta = std::fs::metadata(path).map_err(|source| io(path, source))?;
    if !meta.is_file() {
        return Err(InputFileError::NotAFile {
            path: path.to_path_buf(),
            found: file_type_name(&meta.file_type()),
        });
    }
    let cap_bytes = cap.value() as u64;
    if meta.len() > cap_bytes {
        return Err(too_large(path, kind, meta.len(), cap_bytes));
    }
    std::fs::File::open(path).map_err(|source| io(path, source))
}

fn io(path: &Path, source: std::io::Error) -> InputFileError {
    InputFileError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn too_large(path: &Path, kind: &'static str, size_bytes: u64, cap_bytes: u64) -> InputFileError {
    InputFileError::TooLarge {
        path: path.to_path_buf(),
        kind,
        size_bytes,
        cap_bytes,
    }
}

fn file_type_name(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}
