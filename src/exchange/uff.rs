//! Universal File Format (ASCII): dataset 58 (function at nodal DOF: FRFs, complex, one line
//! per abscissa value, uneven spacing) written and read, dataset 55 (data at nodes: real normal
//! modes, six values per node) written.
//!
//! The record layouts follow the UFF definitions as pyuff implements them
//! (`pyuff/datasets/dataset_58.py`, `dataset_55.py`): fixed-width fields, `E13.5` for
//! abscissas and headers, `E20.11` for dataset 58's ordinates. Why uneven spacing: an even
//! abscissa stores only its minimum and increment in `E13.5`, and pyuff rebuilds it with
//! `np.arange`, which can return one value too many; with one `(x, re, im)` line per value the
//! abscissa read back is the one written (the writer's caller rounds it to `E13.5` first, see
//! [`uff_abscissa`]).
//!
//! The reader takes ASCII datasets 58 with real or complex ordinates (types 2, 4, 5, 6), even
//! or uneven abscissa, skips every other dataset, and refuses binary 58b, non-finite values,
//! non-increasing abscissas and counts that do not match, naming the line.

use nalgebra::Complex;
use thiserror::Error;

/// One FRF (or any function of frequency) with its DOFs and names.
#[derive(Debug, Clone, PartialEq)]
pub struct Frf {
    /// Response (output) name, record 1 (≤ 80 characters).
    pub response: String,
    /// Reference (input) name, record 2.
    pub reference: String,
    /// Units of the ordinate, record 3 (e.g. `m/s^2 per N`).
    pub units: String,
    pub response_node: u32,
    /// 1–3: +x, +y, +z; 4–6: rotations; negative: the opposite sense.
    pub response_dir: i32,
    pub reference_node: u32,
    pub reference_dir: i32,
    pub freq_hz: Vec<f64>,
    pub values: Vec<Complex<f64>>,
}

/// One real mode shape at nodes (six values per node: translations, rotations).
#[derive(Debug, Clone, PartialEq)]
pub struct ModeShape {
    pub name: String,
    pub freq_hz: f64,
    pub damping_ratio: f64,
    pub nodes: Vec<(u32, [f64; 6])>,
}

/// Errors of the UFF reader.
#[derive(Debug, Error)]
pub enum UffError {
    #[error("line {line}: {what}: expected {expected}, found `{found}`")]
    Field {
        line: usize,
        what: &'static str,
        expected: &'static str,
        found: String,
    },
    #[error("line {line}: dataset 58 in binary form (58b) is not read; export it as ASCII")]
    Binary { line: usize },
    #[error("the file holds no dataset 58 (found datasets {found:?})")]
    NoFrf { found: Vec<u32> },
    #[error("dataset 58 at line {line} declares {declared} values, holds {found}")]
    Count {
        line: usize,
        declared: usize,
        found: usize,
    },
    #[error("line {line}: the abscissa {freq_hz} Hz does not increase")]
    NotIncreasing { line: usize, freq_hz: f64 },
    #[error("dataset at line {line} is not closed by `-1`")]
    Unterminated { line: usize },
}

/// A number as C's `%W.Pe` (the UFF `E` format): mantissa, `e`, sign, two exponent digits.
fn fmt_e(v: f64, width: usize, prec: usize) -> String {
    let s = format!("{v:.prec$e}");
    let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let sign = if exp < 0 { '-' } else { '+' };
    format!("{:>width$}", format!("{mant}e{sign}{:02}", exp.abs()))
}

/// The abscissa value as dataset 58 stores it (`E13.5`): round a frequency grid with this
/// before computing what is written, so the file's abscissa is the one used.
pub fn uff_abscissa(freq_hz: f64) -> f64 {
    fmt_e(freq_hz, 13, 5).trim().parse().unwrap_or(freq_hz)
}

/// An 80-column text record (ASCII only, cut at 80).
fn text80(s: &str) -> String {
    let ascii: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_graphic() || c == ' ' {
                c
            } else {
                '?'
            }
        })
        .take(80)
        .collect();
    format!("{ascii:<80}")
}

fn label20(s: &str) -> String {
    let t: String = text80(s).trim_end().chars().take(20).collect();
    format!("{t:<20}")
}

/// Datasets 58 of `frfs` (complex, uneven abscissa, func type 4 = FRF).
pub fn uff58(frfs: &[Frf]) -> String {
    let mut out = String::new();
    for f in frfs {
        out += "    -1\n    58";
        out += &" ".repeat(74);
        out += "\n";
        for rec in [
            &f.response,
            &f.reference,
            &f.units,
            "deltatwin linear model",
            "NONE",
        ] {
            out += &text80(rec);
            out += "\n";
        }
        out += &format!(
            "{:5}{:10}{:5}{:10} {:>10}{:10}{:4} {:>10}{:10}{:4}\n",
            4,
            0,
            0,
            0,
            "deltatwin",
            f.response_node,
            f.response_dir,
            "deltatwin",
            f.reference_node,
            f.reference_dir
        );
        let z = fmt_e(0.0, 13, 5);
        out += &format!("{:10}{:10}{:10}{z}{z}{z}\n", 6, f.values.len(), 0);
        for (spec, lab, unit) in [
            (18, "Frequency", "Hz"),
            (0, "Response", ""),
            (0, "Reference", ""),
            (0, "NONE", "NONE"),
        ] {
            out += &format!(
                "{spec:10}{:5}{:5}{:5} {} {}\n",
                0,
                0,
                0,
                label20(lab),
                label20(unit)
            );
        }
        for (x, v) in f.freq_hz.iter().zip(&f.values) {
            out += &fmt_e(*x, 13, 5);
            out += &fmt_e(v.re, 20, 11);
            out += &fmt_e(v.im, 20, 11);
            out += "\n";
        }
        out += "    -1\n";
    }
    out
}

/// Datasets 55 of `modes` (real normal modes, six values per node, displacement).
pub fn uff55(modes: &[ModeShape]) -> String {
    let mut out = String::new();
    for (k, m) in modes.iter().enumerate() {
        out += "    -1\n    55";
        out += &" ".repeat(74);
        out += "\n";
        for rec in [&m.name, "deltatwin linear model", "NONE", "NONE", "NONE"] {
            out += &text80(rec);
            out += "\n";
        }
        // Model type 1 (structural), analysis 2 (normal mode), data characteristic 3 (6 DOF
        // translation + rotation), specific data type 8 (displacement), real data (2), six
        // values per node.
        out += &format!("{:10}{:10}{:10}{:10}{:10}{:10}\n", 1, 2, 3, 8, 2, 6);
        out += &format!("{:10}{:10}{:10}{:10}\n", 2, 4, 1, k + 1);
        out += &format!(
            "{}{}{}{}\n",
            fmt_e(m.freq_hz, 13, 5),
            fmt_e(0.0, 13, 5),
            fmt_e(m.damping_ratio, 13, 5),
            fmt_e(0.0, 13, 5)
        );
        for (node, v) in &m.nodes {
            out += &format!("{node:10}\n");
            for x in v {
                out += &fmt_e(*x, 13, 5);
            }
            out += "\n";
        }
        out += "    -1\n";
    }
    out
}

fn field<T: std::str::FromStr>(
    line: &str,
    no: usize,
    range: std::ops::Range<usize>,
    what: &'static str,
    expected: &'static str,
) -> Result<T, UffError> {
    let s = line
        .get(range.start..range.end.min(line.len()))
        .unwrap_or("")
        .trim();
    s.parse().map_err(|_| UffError::Field {
        line: no,
        what,
        expected,
        found: s.into(),
    })
}

fn finite(v: f64, no: usize, what: &'static str, raw: &str) -> Result<f64, UffError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(UffError::Field {
            line: no,
            what,
            expected: "a finite number",
            found: raw.trim().into(),
        })
    }
}

/// A dataset: the line number of its opening `-1` and its lines with their numbers.
type Block<'a> = (usize, Vec<(usize, &'a str)>);

/// The datasets of a UFF text.
fn blocks(text: &str) -> Result<Vec<Block<'_>>, UffError> {
    let mut out = Vec::new();
    let mut current: Option<Block<'_>> = None;
    for (i, line) in text.lines().enumerate() {
        let no = i + 1;
        if line.trim() == "-1" && line.trim_end().len() <= 6 {
            match current.take() {
                None => current = Some((no, Vec::new())),
                Some(b) => out.push(b),
            }
        } else if let Some((_, lines)) = current.as_mut() {
            lines.push((no, line));
        }
    }
    if let Some((start, _)) = current {
        return Err(UffError::Unterminated { line: start });
    }
    Ok(out)
}

/// The FRFs (datasets 58) of a UFF text, in file order; other datasets are skipped.
pub fn read_uff58(text: &str) -> Result<Vec<Frf>, UffError> {
    let mut frfs = Vec::new();
    let mut found = Vec::new();
    for (start, lines) in blocks(text)? {
        let Some(&(no, head)) = lines.first() else {
            continue;
        };
        let kind: u32 = field(head, no, 0..6, "dataset number", "an integer")?;
        if kind != 58 {
            found.push(kind);
            continue;
        }
        if head.get(6..7).is_some_and(|c| c.eq_ignore_ascii_case("b")) {
            return Err(UffError::Binary { line: no });
        }
        frfs.push(read_58(start, &lines)?);
    }
    if frfs.is_empty() {
        return Err(UffError::NoFrf { found });
    }
    Ok(frfs)
}

fn read_58(start: usize, lines: &[(usize, &str)]) -> Result<Frf, UffError> {
    // lines[0] is the dataset number; 1–5 the text records, 6–11 the fixed-width headers.
    if lines.len() < 12 {
        return Err(UffError::Count {
            line: start,
            declared: 12,
            found: lines.len(),
        });
    }
    let rec = |k: usize| lines[k].1.trim_end().to_string();
    let (n6, r6) = lines[6];
    let (n7, r7) = lines[7];
    let ord: u32 = field(r7, n7, 0..10, "ordinate data type", "2, 4, 5 or 6")?;
    let declared: usize = field(r7, n7, 10..20, "number of values", "an integer")?;
    let even: u32 = field(r7, n7, 20..30, "abscissa spacing", "0 or 1")?;
    let x0: f64 = field(r7, n7, 30..43, "abscissa minimum", "a number")?;
    let dx: f64 = field(r7, n7, 43..56, "abscissa increment", "a number")?;
    let complex = match ord {
        2 | 4 => false,
        5 | 6 => true,
        _ => {
            return Err(UffError::Field {
                line: n7,
                what: "ordinate data type",
                expected: "2, 4 (real) or 5, 6 (complex)",
                found: ord.to_string(),
            });
        }
    };
    let numbers = data_numbers(&lines[12..])?;
    let per = usize::from(even == 0) + 1 + usize::from(complex);
    let found = numbers.len() / per;
    if numbers.len() % per != 0 || found != declared {
        return Err(UffError::Count {
            line: start,
            declared,
            found,
        });
    }
    let mut freq_hz = Vec::with_capacity(found);
    let mut values = Vec::with_capacity(found);
    for (k, chunk) in numbers.chunks(per).enumerate() {
        let (x, rest) = if even == 0 {
            (chunk[0].0, &chunk[1..])
        } else {
            (x0 + dx * k as f64, chunk)
        };
        let line = chunk[0].1;
        if let Some(&prev) = freq_hz.last()
            && x.partial_cmp(&prev) != Some(std::cmp::Ordering::Greater)
        {
            return Err(UffError::NotIncreasing { line, freq_hz: x });
        }
        freq_hz.push(x);
        values.push(Complex::new(rest[0].0, rest.get(1).map_or(0.0, |v| v.0)));
    }
    Ok(Frf {
        response: rec(1),
        reference: rec(2),
        units: rec(3),
        response_node: field(r6, n6, 41..51, "response node", "an integer")?,
        response_dir: field(r6, n6, 51..55, "response direction", "an integer")?,
        reference_node: field(r6, n6, 66..76, "reference node", "an integer")?,
        reference_dir: field(r6, n6, 76..80, "reference direction", "an integer")?,
        freq_hz,
        values,
    })
}

/// The numbers of a dataset 58 body with their line numbers. Fields are fixed-width: `E13.5`
/// for single precision (types 2, 5), `E20.11`-wide for double (types 4, 6) except the
/// `E13.5` abscissa opening an uneven line; read by splitting on white space, which these
/// widths always leave between two numbers.
fn data_numbers(lines: &[(usize, &str)]) -> Result<Vec<(f64, usize)>, UffError> {
    let mut out = Vec::new();
    for &(no, line) in lines {
        for tok in line.split_whitespace() {
            let v: f64 = tok.parse().map_err(|_| UffError::Field {
                line: no,
                what: "data value",
                expected: "a number",
                found: tok.into(),
            })?;
            out.push((finite(v, no, "data value", tok)?, no));
        }
    }
    Ok(out)
}
