//! Fixed-length arrays in the input files, read exactly: serde's array impl takes the first N
//! elements of a longer sequence and drops the rest without a word (a `band_hz = [0.5, 50, 70]`
//! ran as `[0.5, 50]`), so every fixed-length field of a scenario or model file goes through
//! these, which refuse any other length with the length found. Pure: serde only.

use serde::de::{Deserialize, Deserializer, Error};

fn exact<const N: usize, E: Error>(v: Vec<f64>) -> Result<[f64; N], E> {
    let found = v.len();
    <[f64; N]>::try_from(v)
        .map_err(|_| E::invalid_length(found, &format!("exactly {N} numbers").as_str()))
}

/// `[f64; N]`, exactly N numbers.
pub fn array<'de, const N: usize, D: Deserializer<'de>>(d: D) -> Result<[f64; N], D::Error> {
    exact(Vec::<f64>::deserialize(d)?)
}

/// `Option<[f64; N]>`, exactly N numbers when present.
pub fn option_array<'de, const N: usize, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    Option::<Vec<f64>>::deserialize(d)?.map(exact).transpose()
}

/// `Vec<[f64; N]>`, each element exactly N numbers.
pub fn vec_of_arrays<'de, const N: usize, D: Deserializer<'de>>(
    d: D,
) -> Result<Vec<[f64; N]>, D::Error> {
    Vec::<Vec<f64>>::deserialize(d)?
        .into_iter()
        .map(exact)
        .collect()
}
