//! NumPy `.npz` output: a zip archive (stored, uncompressed) of `.npy` arrays of `f64`,
//! as `numpy.savez` writes it.

use crate::Error;
use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};

/// One array: its name in the archive, its shape (C order) and its values.
pub struct NpyArray<'a> {
    /// Key in the archive (without `.npy`).
    pub name: &'a str,
    /// Shape, C order.
    pub shape: Vec<usize>,
    /// Values, C order; `shape.iter().product()` of them.
    pub data: &'a [f64],
}

/// The `.npy` (format 1.0) encoding of `array`.
pub fn npy_bytes(array: &NpyArray<'_>) -> Vec<u8> {
    assert_eq!(
        array.shape.iter().product::<usize>(),
        array.data.len(),
        "npy: shape does not match the data"
    );
    let dims: Vec<String> = array.shape.iter().map(|d| d.to_string()).collect();
    let shape =
        if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}");
    // Magic (6) + version (2) + length (2) + header + '\n' is padded to a multiple of 64.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 8 * array.data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in array.data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Writes `dir/name` holding `arrays`, atomically.
pub fn write_npz(dir: &Path, name: &str, arrays: &[NpyArray<'_>]) -> Result<PathBuf, Error> {
    let path = dir.join(name);
    let err = |e: zip::result::ZipError| Error::Output {
        path: path.clone(),
        source: std::io::Error::other(e),
    };
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .large_file(true);
    for a in arrays {
        zip.start_file(format!("{}.npy", a.name), options).map_err(err)?;
        zip.write_all(&npy_bytes(a))
            .map_err(|source| Error::Output { path: path.clone(), source })?;
    }
    let bytes = zip.finish().map_err(err)?.into_inner();
    super::write_atomic(dir, name, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_padded_to_64_bytes_and_holds_the_shape() {
        let data = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let bytes = npy_bytes(&NpyArray { name: "a", shape: vec![2, 3], data: &data });
        let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + header_len) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
        assert!(header.contains("'shape': (2, 3)") && header.ends_with('\n'));
        assert_eq!(&bytes[10 + header_len..10 + header_len + 8], &1.0f64.to_le_bytes());
        assert_eq!(bytes.len(), 10 + header_len + 48);
    }
}
