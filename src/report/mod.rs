//! Results a person or a program reads: JSON documents, CSV tables ([`tables`]),
//! thesis-comparison tables (markdown), PNG figures ([`figures`], drawn with [`plot`]), and a
//! run's whole report directory ([`output`]).
//!
//! Owns the output formats and atomic writing: every file is written to a temporary file in the
//! target directory and renamed into place, so an interrupted run never leaves a half-written
//! file. May use serde/serde_json, plotters, [`crate::thesis`] and the runner's result types
//! ([`crate::scenario::run::results`], [`crate::scenario`] for the settings a figure needs); the
//! runner never imports this module. Knows nothing of rapier or rerun.

pub mod figures;
pub mod key_figures;
pub mod modal_fit;
pub mod output;
pub mod plot;
pub mod tables;

pub use crate::thesis::Comparison;
pub use key_figures::{KeyFigure, key_figures};
pub use output::write_run_outputs;
pub use tables::tables;

use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of report writing. Each names the file.
#[derive(Debug, Error)]
pub enum ReportError {
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot draw {path}: {source}")]
    Plot {
        path: PathBuf,
        #[source]
        source: plot::PlotError,
    },
    #[error("cannot serialise {path} as JSON: {source}")]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    #[error("table `{table}`: row {row} has {found} cells, the header has {expected}")]
    Ragged {
        table: String,
        row: usize,
        found: usize,
        expected: usize,
    },
}

fn werr(path: &Path, source: std::io::Error) -> ReportError {
    ReportError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Write `bytes` to `path` atomically: a temporary file in the same directory, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| werr(path, e))?;
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(|e| werr(path, e))?;
    tmp.write_all(bytes).map_err(|e| werr(path, e))?;
    tmp.as_file().sync_all().map_err(|e| werr(path, e))?;
    // tempfile creates 0600; a report is an ordinary file others may read.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644))
            .map_err(|e| werr(path, e))?;
    }
    tmp.persist(path).map_err(|e| werr(path, e.error))?;
    Ok(())
}

/// Write a value as pretty JSON, atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), ReportError> {
    let s = serde_json::to_string_pretty(value).map_err(|source| ReportError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    write_atomic(path, s.as_bytes())
}

/// A table of strings with a header: written as CSV or shown as markdown.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table {
    pub name: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn new(name: &str, header: &[&str]) -> Self {
        Self {
            name: name.into(),
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Append a row (cells already formatted).
    pub fn push(&mut self, row: Vec<String>) -> Result<(), ReportError> {
        if row.len() != self.header.len() {
            return Err(ReportError::Ragged {
                table: self.name.clone(),
                row: self.rows.len(),
                found: row.len(),
                expected: self.header.len(),
            });
        }
        self.rows.push(row);
        Ok(())
    }

    fn csv_cell(c: &str) -> String {
        if c.contains([',', '"', '\n']) {
            format!("\"{}\"", c.replace('"', "\"\""))
        } else {
            c.to_string()
        }
    }

    /// RFC 4180 CSV.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        for row in std::iter::once(&self.header).chain(self.rows.iter()) {
            let cells: Vec<String> = row.iter().map(|c| Self::csv_cell(c)).collect();
            s += &cells.join(",");
            s += "\n";
        }
        s
    }

    /// GitHub-flavoured markdown.
    pub fn to_markdown(&self) -> String {
        let mut s = format!("| {} |\n|", self.header.join(" | "));
        for _ in &self.header {
            s += "---|";
        }
        s += "\n";
        for r in &self.rows {
            s += &format!("| {} |\n", r.join(" | "));
        }
        s
    }
}

/// Columns of numbers (e.g. a spectrum: frequency and moduli) as CSV.
pub fn columns_csv(header: &[&str], columns: &[&[f64]]) -> String {
    let n = columns.iter().map(|c| c.len()).max().unwrap_or(0);
    let mut s = header.join(",") + "\n";
    for i in 0..n {
        let row: Vec<String> = columns
            .iter()
            .map(|c| c.get(i).map_or(String::new(), |v| format!("{v:.9e}")))
            .collect();
        s += &row.join(",");
        s += "\n";
    }
    s
}

/// A markdown table of comparisons.
pub fn comparisons_markdown(title: &str, rows: &[Comparison]) -> Result<String, ReportError> {
    let mut t = Table::new(
        title,
        &["quantity", "thesis", "twin", "tolerance", "status"],
    );
    for c in rows {
        let status = match c.within() {
            Some(true) => "within",
            Some(false) => "outside",
            None => "reported",
        };
        let tol = c
            .tolerance
            .map_or("—".into(), |t| format!("±{t} {}", c.unit));
        t.push(vec![
            c.quantity.clone(),
            format!("{} {}", c.thesis, c.unit),
            format!("{:.4} {}", c.twin, c.unit),
            tol,
            status.into(),
        ])?;
    }
    Ok(format!("## {title}\n\n{}", t.to_markdown()))
}
