//! `deltatwin exposure FILE.csv [--hours H] [--json] [--units mps2|g]`: ISO 2631-1 exposure
//! of a person standing on a surface whose acceleration history is in FILE (header
//! `time_s,x_mps2,y_mps2,z_mps2`, or `time_s,x_g,y_g,z_g` with `--units g`), with the daily
//! exposure A(8) and VDV compared with Directive 2002/44/EC's action and limit values.
//! Parses and checks the file, then calls [`deltatwin::analysis::exposure::assess_standing`].
//!
//! Input rules (each violation exits 2 naming the line or value): a regular file of at most
//! [`Limit::CsvBytes`]; the exact header; four finite numbers a row; strictly increasing time with every
//! step within 1 % of the mean step (uniform sampling: the weighting filters assume it; 1 %
//! admits timestamps printed to a few decimals); at least 1 s of data (the running-RMS window)
//! at a rate of at least 250 Hz (2.5 × the weightings' 100 Hz band limit).

use super::{CliError, CliResult, emit};
use clap::{Args, ValueEnum};
use deltatwin::analysis::exposure::{StandingExposure, assess_standing};
use deltatwin::limits::{self, Limit};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Standard gravity for `--units g`, m/s² (ISO 80000-3).
const G_MPS2: f64 = 9.806_65;
/// Largest relative deviation of one time step from the mean step.
const STEP_TOLERANCE: f64 = 0.01;
/// A crest factor above this needs ISO 2631-1's additional methods (6.2.1).
const CREST_FACTOR_BASIC_MAX: f64 = 9.0;

#[derive(Args, Debug)]
pub struct ExposureArgs {
    /// Acceleration history, CSV with the header `time_s,x_mps2,y_mps2,z_mps2` (x, y
    /// horizontal, z vertical at the feet); or a run's output directory (its report.json's
    /// exposure per stage, the daily values recomputed for `--hours`).
    pub file: PathBuf,
    /// Daily exposure time for A(8) and the daily VDV, hours.
    #[arg(long, default_value_t = 8.0)]
    pub hours: f64,
    /// Units of the acceleration columns (the header names them: `x_mps2` or `x_g`).
    #[arg(long, value_enum, default_value_t = Units::Mps2)]
    pub units: Units,
    /// Print one JSON document instead of the human table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// m/s².
    Mps2,
    /// Standard gravity, 9.80665 m/s².
    G,
}

impl Units {
    fn suffix(self) -> &'static str {
        match self {
            Units::Mps2 => "mps2",
            Units::G => "g",
        }
    }
    fn to_mps2(self) -> f64 {
        match self {
            Units::Mps2 => 1.0,
            Units::G => G_MPS2,
        }
    }
    fn header(self) -> [String; 4] {
        let s = self.suffix();
        [
            "time_s".to_string(),
            format!("x_{s}"),
            format!("y_{s}"),
            format!("z_{s}"),
        ]
    }
}

/// What is wrong with the input file.
#[derive(Debug, thiserror::Error)]
pub enum CsvInputError {
    #[error(transparent)]
    File(#[from] limits::InputFileError),
    #[error("{path} is empty: expected the header `{expected}`")]
    Empty { path: String, expected: String },
    #[error("{path} line 1: header `{found}`, expected `{expected}`")]
    Header {
        path: String,
        found: String,
        expected: String,
    },
    #[error("{path} line {line}: {source}")]
    Csv {
        path: String,
        line: u64,
        source: csv::Error,
    },
    #[error("{path} line {line}: {fields} fields, expected 4 (time_s, x, y, z)")]
    FieldCount {
        path: String,
        line: u64,
        fields: usize,
    },
    #[error("{path} line {line}, column {column}: `{value}` is not a number")]
    NotNumber {
        path: String,
        line: u64,
        column: String,
        value: String,
    },
    #[error("{path} line {line}, column {column}: {value} is not a finite number")]
    NotFinite {
        path: String,
        line: u64,
        column: String,
        value: String,
    },
    #[error("{path} line {line}: time {time_s} s does not increase (previous row {previous_s} s)")]
    NotIncreasing {
        path: String,
        line: u64,
        time_s: f64,
        previous_s: f64,
    },
    #[error(
        "{path} line {line}: time step {step_s} s differs from the mean step {mean_step_s} s by \
         more than 1 %; the samples must be uniformly spaced"
    )]
    NonUniform {
        path: String,
        line: u64,
        step_s: f64,
        mean_step_s: f64,
    },
    #[error("{path}: {rows} data row(s); at least 2 are needed")]
    TooFewRows { path: String, rows: usize },
}

/// The parsed file: uniform samples in m/s².
#[derive(Debug, Clone, PartialEq)]
pub struct AccelCsv {
    pub fs_hz: f64,
    pub x_mps2: Vec<f64>,
    pub y_mps2: Vec<f64>,
    pub z_mps2: Vec<f64>,
}

/// Reads and checks `path` by the rules of the module doc.
pub fn read_accel_csv(path: &Path, units: Units) -> Result<AccelCsv, CsvInputError> {
    let p = path.display().to_string();
    let file = limits::open_regular(path, Limit::CsvBytes, "acceleration CSV")?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(std::io::BufReader::new(file));
    let expected = units.header();
    let expected_line = expected.join(",");
    let mut records = rdr.records();
    let header = match records.next() {
        None => {
            return Err(CsvInputError::Empty {
                path: p,
                expected: expected_line,
            });
        }
        Some(r) => r.map_err(|source| csv_error(&p, source))?,
    };
    if header.iter().ne(expected.iter().map(String::as_str)) {
        return Err(CsvInputError::Header {
            path: p,
            found: header.iter().collect::<Vec<_>>().join(","),
            expected: expected_line,
        });
    }
    let scale = units.to_mps2();
    let mut times = Vec::new();
    let mut lines = Vec::new();
    let (mut x, mut y, mut z) = (Vec::new(), Vec::new(), Vec::new());
    for rec in records {
        let rec = rec.map_err(|source| csv_error(&p, source))?;
        let line = rec.position().map_or(0, |q| q.line());
        if rec.len() != 4 {
            return Err(CsvInputError::FieldCount {
                path: p,
                line,
                fields: rec.len(),
            });
        }
        let mut v = [0.0; 4];
        for (k, cell) in rec.iter().enumerate() {
            v[k] = parse_cell(&p, line, &expected[k], cell)?;
        }
        if let Some(&prev) = times.last()
            && v[0] <= prev
        {
            return Err(CsvInputError::NotIncreasing {
                path: p,
                line,
                time_s: v[0],
                previous_s: prev,
            });
        }
        times.push(v[0]);
        lines.push(line);
        x.push(v[1] * scale);
        y.push(v[2] * scale);
        z.push(v[3] * scale);
    }
    if times.len() < 2 {
        return Err(CsvInputError::TooFewRows {
            path: p,
            rows: times.len(),
        });
    }
    let mean_step_s = (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64;
    for (k, w) in times.windows(2).enumerate() {
        let step_s = w[1] - w[0];
        if (step_s - mean_step_s).abs() > STEP_TOLERANCE * mean_step_s {
            return Err(CsvInputError::NonUniform {
                path: p,
                line: lines[k + 1],
                step_s,
                mean_step_s,
            });
        }
    }
    Ok(AccelCsv {
        fs_hz: 1.0 / mean_step_s,
        x_mps2: x,
        y_mps2: y,
        z_mps2: z,
    })
}

fn csv_error(path: &str, source: csv::Error) -> CsvInputError {
    let line = source.position().map_or(0, |q| q.line());
    CsvInputError::Csv {
        path: path.to_string(),
        line,
        source,
    }
}

fn parse_cell(path: &str, line: u64, column: &str, cell: &str) -> Result<f64, CsvInputError> {
    let v: f64 = cell.parse().map_err(|_| CsvInputError::NotNumber {
        path: path.to_string(),
        line,
        column: column.to_string(),
        value: cell.to_string(),
    })?;
    if !v.is_finite() {
        return Err(CsvInputError::NotFinite {
            path: path.to_string(),
            line,
            column: column.to_string(),
            value: cell.to_string(),
        });
    }
    Ok(v)
}

#[derive(Serialize)]
struct ExposureOutput {
    file: String,
    units: Units,
    posture: &'static str,
    exposure: StandingExposure,
    notes: Vec<String>,
}

pub fn run(a: ExposureArgs) -> CliResult {
    if a.file.is_dir() {
        return super::exposure_run::run(&a.file, a.hours, a.json);
    }
    let data = read_accel_csv(&a.file, a.units).map_err(CliError::input)?;
    let (exposure, _) = assess_standing(
        &data.x_mps2,
        &data.y_mps2,
        &data.z_mps2,
        data.fs_hz,
        a.hours,
    )
    .map_err(|e| CliError::input(anyhow::Error::new(e).context(a.file.display().to_string())))?;
    let notes = exposure
        .axes
        .iter()
        .filter(|e| e.crest_factor > CREST_FACTOR_BASIC_MAX)
        .map(|e| {
            format!(
                "axis {}: crest factor {:.1} > 9, the basic RMS method may underestimate \
                 (ISO 2631-1 6.2.1: read the MTVV and VDV)",
                e.axis, e.crest_factor
            )
        })
        .collect();
    let out = ExposureOutput {
        file: a.file.display().to_string(),
        units: a.units,
        posture: "standing",
        exposure,
        notes,
    };
    emit(a.json, &out, || human(&out))
}

fn verdict(value: f64, action: f64, limit: f64) -> &'static str {
    if value > limit {
        "ABOVE the limit value"
    } else if value > action {
        "above the action value"
    } else {
        "below the action value"
    }
}

fn human(o: &ExposureOutput) -> String {
    let e = &o.exposure;
    let d = &e.daily;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} samples at {:.6} Hz ({:.3} s); person standing (ISO 2631-1:1997, Directive \
         2002/44/EC)",
        o.file, e.samples, e.fs_hz, e.duration_s
    );
    let _ = writeln!(
        s,
        "axis  weighting  k    a_w m/s²   peak m/s²  crest   MTVV m/s²  VDV m/s^1.75"
    );
    for a in &e.axes {
        let _ = writeln!(
            s,
            "{:<5} {:<10} {:<4} {:<10.4} {:<10.4} {:<7.2} {:<10.4} {:.4}",
            a.axis,
            format!("{:?}", a.weighting),
            a.k_health,
            a.weighted_rms_mps2,
            a.weighted_peak_mps2,
            a.crest_factor,
            a.mtvv_mps2,
            a.vdv_mps1_75
        );
    }
    let _ = writeln!(
        s,
        "vector sum: {:.4} m/s² (health, k = 1.4, 1.4, 1); {:.4} m/s² (comfort, k = 1, 1, 1)",
        e.vector_sum_health_mps2, e.vector_sum_comfort_mps2
    );
    let _ = writeln!(
        s,
        "A(8) = {:.4} m/s² for {} h of exposure (axis {}: k·a_w = {:.4} m/s²) — action value {} \
         m/s², limit value {} m/s²: {}",
        d.a8_mps2,
        d.exposure_h,
        d.governing_axis,
        d.governing_weighted_rms_mps2,
        d.action_value_a8_mps2,
        d.limit_value_a8_mps2,
        verdict(d.a8_mps2, d.action_value_a8_mps2, d.limit_value_a8_mps2)
    );
    let _ = writeln!(
        s,
        "VDV over {} h = {:.3} m/s^1.75 (axis {}: k·VDV = {:.3} over the {:.3} s measured) — \
         action value {}, limit value {} m/s^1.75: {}",
        d.exposure_h,
        d.vdv_daily_mps1_75,
        d.vdv_governing_axis,
        d.vdv_measured_mps1_75,
        d.measured_s,
        d.action_value_vdv_mps1_75,
        d.limit_value_vdv_mps1_75,
        verdict(
            d.vdv_daily_mps1_75,
            d.action_value_vdv_mps1_75,
            d.limit_value_vdv_mps1_75
        )
    );
    for n in &o.notes {
        let _ = writeln!(s, "note: {n}");
    }
    s
}
