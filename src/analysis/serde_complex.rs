//! Serialises complex vectors as `[[re, im], ...]` (rustfft's `Complex64` has no serde impl
//! without an extra feature; this keeps the JSON explicit).

use rustfft::num_complex::Complex64;
use serde::Serializer;
use serde::ser::SerializeSeq;

pub(crate) fn vec<S: Serializer>(v: &[Complex64], s: S) -> Result<S::Ok, S::Error> {
    let mut seq = s.serialize_seq(Some(v.len()))?;
    for c in v {
        seq.serialize_element(&[c.re, c.im])?;
    }
    seq.end()
}
