//! Files of the atlas. Format (every array little-endian `float64`, NumPy `.npy` v1, C order):
//! - `s_min.npy`, `s_max.npy`: shape `(n_L, n_D)`, `S[i, j]` at `L = link[i]`, `D = offset[j]`;
//!   0 where the pair cannot reach the whole working area;
//! - `link.npy` (`n_L`), `offset.npy` (`n_D`): the grid axes (normalised by the square side);
//! - `atlas.json`: the spec, counters and (from the CLI) the fits and laws.
//!
//! Read back with `numpy.load("s_min.npy")`.

use super::{Atlas, AtlasError};
use npyz::WriterBuilder;
use std::io::{BufWriter, Write};
use std::path::Path;

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> AtlasError + '_ {
    move |source| AtlasError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Write `data` (row-major) as a float64 `.npy` array of the given shape.
pub fn write_npy(path: &Path, shape: &[u64], data: &[f64]) -> Result<(), AtlasError> {
    let expected: u64 = shape.iter().product();
    if expected != data.len() as u64 {
        return Err(AtlasError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("shape {shape:?} does not hold {} values", data.len()),
            ),
        });
    }
    let file = std::fs::File::create(path).map_err(io_err(path))?;
    let mut buf = BufWriter::new(file);
    let mut w = npyz::WriteOptions::<f64>::new()
        .default_dtype()
        .shape(shape)
        .writer(&mut buf)
        .begin_nd()
        .map_err(io_err(path))?;
    w.extend(data.iter().copied()).map_err(io_err(path))?;
    w.finish().map_err(io_err(path))?;
    buf.flush().map_err(io_err(path))
}

/// Write the four arrays of an atlas into `dir` (created if missing).
pub fn write_atlas(dir: &Path, atlas: &Atlas) -> Result<(), AtlasError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let shape = [atlas.rows() as u64, atlas.cols() as u64];
    write_npy(&dir.join("s_min.npy"), &shape, &atlas.s_min)?;
    write_npy(&dir.join("s_max.npy"), &shape, &atlas.s_max)?;
    write_npy(&dir.join("link.npy"), &[atlas.rows() as u64], &atlas.link)?;
    write_npy(
        &dir.join("offset.npy"),
        &[atlas.cols() as u64],
        &atlas.offset,
    )?;
    Ok(())
}

/// Write a JSON document.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), AtlasError> {
    let s = serde_json::to_string_pretty(value).map_err(|e| AtlasError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(path, s).map_err(io_err(path))
}
