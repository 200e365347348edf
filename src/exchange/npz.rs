//! The state-space model as a NumPy `.npz` archive: `A`, `B`, `C`, `D` (float64, C order),
//! `input_names`, `input_units`, `output_names`, `output_units`, `state_names` (Unicode string
//! arrays, `<U…`, which `np.load` opens without pickles), and `dt` (0-d float64, the
//! zero-order-hold period in s) only for a discrete model.
//!
//! The keys are what Sandia Rattlesnake's state-space virtual hardware reads
//! (`components/state_space_virtual_hardware.py`: `np.load(file)`, then
//! `signal.StateSpace(data['A'], data['B'], data['C'], data['D'])`, integrated with `lsim`, so it
//! takes the continuous model) and what `scipy.signal.StateSpace(*…, dt=…)` takes.
//!
//! The `.npy` members are written by npyz; the zip container around them is written here
//! (stored, uncompressed — exactly what `np.savez` writes). Why not npyz's `npz` feature: it
//! pulls `zip` 0.6 with its default features (bzip2 and zstd C libraries, AES) and would change
//! the features of the `flate2` rerun already builds; a stored archive is a few dozen lines
//! with `crc32fast` (already in the tree).

use crate::linear::StateSpace;
use nalgebra::DMatrix;
use npyz::WriterBuilder;
use thiserror::Error;

/// Errors of the `.npz` writer.
#[derive(Debug, Error)]
pub enum NpzError {
    #[error("array `{name}`: {source}")]
    Npy {
        name: String,
        source: std::io::Error,
    },
    #[error("array `{name}` is {bytes} bytes, over the 4 GiB a plain zip member holds")]
    TooLarge { name: String, bytes: usize },
}

fn npy_f64(name: &str, shape: &[u64], data: &[f64]) -> Result<Vec<u8>, NpzError> {
    let err = |source| NpzError::Npy {
        name: name.into(),
        source,
    };
    let mut out = Vec::new();
    let mut w = npyz::WriteOptions::<f64>::new()
        .default_dtype()
        .shape(shape)
        .writer(&mut out)
        .begin_nd()
        .map_err(err)?;
    w.extend(data.iter().copied()).map_err(err)?;
    w.finish().map_err(err)?;
    Ok(out)
}

/// A matrix in C (row-major) order.
fn npy_matrix(name: &str, m: &DMatrix<f64>) -> Result<Vec<u8>, NpzError> {
    let data: Vec<f64> = (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect();
    npy_f64(name, &[m.nrows() as u64, m.ncols() as u64], &data)
}

fn npy_strings(name: &str, items: &[String]) -> Result<Vec<u8>, NpzError> {
    let err = |source| NpzError::Npy {
        name: name.into(),
        source,
    };
    let width = items
        .iter()
        .map(|s| s.chars().count())
        .max()
        .unwrap_or(0)
        .max(1);
    let dtype = npyz::DType::parse(&format!("'<U{width}'")).map_err(err)?;
    let mut out = Vec::new();
    let mut w = npyz::WriteOptions::<str>::new()
        .dtype(dtype)
        .shape(&[items.len() as u64])
        .writer(&mut out)
        .begin_nd()
        .map_err(err)?;
    for s in items {
        w.push(s.as_str()).map_err(err)?;
    }
    w.finish().map_err(err)?;
    Ok(out)
}

/// The `.npz` bytes of a state-space model (see the module doc).
pub fn state_space_npz(ss: &StateSpace) -> Result<Vec<u8>, NpzError> {
    let names = |v: &[crate::linear::state_space::Signal]| -> (Vec<String>, Vec<String>) {
        (
            v.iter().map(|s| s.name.clone()).collect(),
            v.iter().map(|s| s.unit.clone()).collect(),
        )
    };
    let (in_names, in_units) = names(&ss.inputs);
    let (out_names, out_units) = names(&ss.outputs);
    let mut members = vec![
        ("A", npy_matrix("A", &ss.a)?),
        ("B", npy_matrix("B", &ss.b)?),
        ("C", npy_matrix("C", &ss.c)?),
        ("D", npy_matrix("D", &ss.d)?),
        ("input_names", npy_strings("input_names", &in_names)?),
        ("input_units", npy_strings("input_units", &in_units)?),
        ("output_names", npy_strings("output_names", &out_names)?),
        ("output_units", npy_strings("output_units", &out_units)?),
        ("state_names", npy_strings("state_names", &ss.states)?),
    ];
    if let Some(dt) = ss.dt_s {
        members.push(("dt", npy_f64("dt", &[], &[dt])?));
    }
    stored_zip(&members)
}

fn u16le(out: &mut Vec<u8>, v: u16) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn u32le(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// A zip archive of uncompressed members `<name>.npy` (PKWARE APPNOTE 4.3.7 local header,
/// 4.3.12 central directory, 4.3.16 end record). Time stamps are fixed (1980-01-01) so the same
/// model gives the same bytes.
fn stored_zip(members: &[(&str, Vec<u8>)]) -> Result<Vec<u8>, NpzError> {
    const DOS_DATE: u16 = (1 << 5) | 1; // 1980-01-01
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (name, data) in members {
        let file = format!("{name}.npy");
        let size = u32::try_from(data.len()).map_err(|_| NpzError::TooLarge {
            name: (*name).into(),
            bytes: data.len(),
        })?;
        let offset = u32::try_from(out.len()).map_err(|_| NpzError::TooLarge {
            name: (*name).into(),
            bytes: out.len(),
        })?;
        let crc = crc32fast::hash(data);
        // Fields shared by the local header and the central entry: version needed 2.0, no
        // flags, method 0 (stored), time, date, CRC, sizes, name length, no extra field.
        let mut common = Vec::new();
        for v in [20u16, 0, 0, 0, DOS_DATE] {
            u16le(&mut common, v);
        }
        for v in [crc, size, size] {
            u32le(&mut common, v);
        }
        u16le(&mut common, file.len() as u16);
        u16le(&mut common, 0);
        u32le(&mut out, 0x0403_4b50);
        out.extend_from_slice(&common);
        out.extend_from_slice(file.as_bytes());
        out.extend_from_slice(data);
        u32le(&mut central, 0x0201_4b50);
        u16le(&mut central, 20); // made by: 2.0
        central.extend_from_slice(&common);
        for v in [0u16, 0, 0] {
            u16le(&mut central, v); // comment length, disk, internal attributes
        }
        u32le(&mut central, 0); // external attributes
        u32le(&mut central, offset);
        central.extend_from_slice(file.as_bytes());
    }
    let cd_offset = out.len() as u32;
    let cd_size = central.len() as u32;
    out.extend_from_slice(&central);
    u32le(&mut out, 0x0605_4b50);
    for v in [0u16, 0, members.len() as u16, members.len() as u16] {
        u16le(&mut out, v);
    }
    u32le(&mut out, cd_size);
    u32le(&mut out, cd_offset);
    u16le(&mut out, 0);
    Ok(out)
}
