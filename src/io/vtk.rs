//! Minimal VTK XML writers: particle `.vtu` files and `.pvd` time collections for ParaView.
//!
//! Data arrays are written inline with `format="binary"`: base64 of a UInt64 byte-count
//! header followed by the raw little-endian values. Output is byte-for-byte deterministic.

use std::io;
use std::path::Path;

use nalgebra::Vector3;

use super::atomic::write_atomic;

/// Borrowed per-point data for one output array.
#[derive(Debug, Clone, Copy)]
pub enum FieldData<'a> {
    /// Scalar `Float64` array.
    F64(&'a [f64]),
    /// `Float64` array with 3 components.
    Vec3(&'a [Vector3<f64>]),
    /// Scalar `UInt32` array.
    U32(&'a [u32]),
    /// Scalar `UInt8` array.
    U8(&'a [u8]),
}

impl FieldData<'_> {
    /// Number of points (tuples) in the array.
    pub fn len(&self) -> usize {
        match self {
            FieldData::F64(v) => v.len(),
            FieldData::Vec3(v) => v.len(),
            FieldData::U32(v) => v.len(),
            FieldData::U8(v) => v.len(),
        }
    }

    /// True if the array has no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named point-data array.
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    /// Array name shown in ParaView.
    pub name: &'a str,
    /// The values, one per point.
    pub data: FieldData<'a>,
}

/// One time step of a `.pvd` collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Simulation time of this step.
    pub time: f64,
    /// Data file path, relative to the `.pvd` file.
    pub file: String,
}

/// Encodes a `.vtu` document: the points, one `VTK_VERTEX` cell per point, and `fields` as
/// PointData arrays.
///
/// Fails with `InvalidInput` (naming the field) if a field's length differs from
/// `points.len()`.
pub fn encode_vtu(points: &[Vector3<f64>], fields: &[Field]) -> io::Result<Vec<u8>> {
    let n = points.len();
    for f in fields {
        if f.data.len() != n {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "vtu field '{}' has {} values but there are {n} points",
                    f.name,
                    f.data.len()
                ),
            ));
        }
    }

    // Rough size: ~41 raw bytes per point for points and cells, base64 adds a third.
    let mut out = Vec::with_capacity(1024 + n * 56);
    out.extend_from_slice(
        b"<?xml version=\"1.0\"?>\n\
          <VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
          \x20 <UnstructuredGrid>\n",
    );
    out.extend_from_slice(
        format!("    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n").as_bytes(),
    );

    out.extend_from_slice(b"      <PointData>\n");
    for f in fields {
        let (ty, comps, raw) = match f.data {
            FieldData::F64(v) => ("Float64", 1, le_bytes(v.iter().copied(), f64::to_le_bytes)),
            FieldData::Vec3(v) => ("Float64", 3, vec3_bytes(v)),
            FieldData::U32(v) => ("UInt32", 1, le_bytes(v.iter().copied(), u32::to_le_bytes)),
            FieldData::U8(v) => ("UInt8", 1, v.to_vec()),
        };
        data_array(&mut out, 8, ty, &escape_xml(f.name), comps, &raw);
    }
    out.extend_from_slice(b"      </PointData>\n");

    out.extend_from_slice(b"      <Points>\n");
    data_array(&mut out, 8, "Float64", "Points", 3, &vec3_bytes(points));
    out.extend_from_slice(b"      </Points>\n");

    // One vertex cell per point: connectivity i, offset i + 1, type 1 (VTK_VERTEX).
    let n64 = n as i64;
    out.extend_from_slice(b"      <Cells>\n");
    let conn = le_bytes(0..n64, i64::to_le_bytes);
    data_array(&mut out, 8, "Int64", "connectivity", 1, &conn);
    let offs = le_bytes(1..=n64, i64::to_le_bytes);
    data_array(&mut out, 8, "Int64", "offsets", 1, &offs);
    data_array(&mut out, 8, "UInt8", "types", 1, &vec![1u8; n]);
    out.extend_from_slice(b"      </Cells>\n");

    out.extend_from_slice(b"    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    Ok(out)
}

/// Encodes a `.vtu` (see [`encode_vtu`]) and writes it atomically to `path`.
pub fn write_vtu(path: &Path, points: &[Vector3<f64>], fields: &[Field]) -> io::Result<()> {
    write_atomic(path, &encode_vtu(points, fields)?)
}

/// Writes a `.pvd` collection listing `entries` in the given order, atomically.
///
/// Times are printed with `{:e}` (shortest round-trip exact form). Fails with
/// `InvalidInput` if a time is not finite.
pub fn write_pvd(path: &Path, entries: &[PvdEntry]) -> io::Result<()> {
    write_atomic(path, &encode_pvd(entries)?)
}

/// Encodes the `.pvd` document written by [`write_pvd`].
fn encode_pvd(entries: &[PvdEntry]) -> io::Result<Vec<u8>> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n\
         <VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
         \x20 <Collection>\n",
    );
    for e in entries {
        if !e.time.is_finite() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("pvd entry '{}' has non-finite time {}", e.file, e.time),
            ));
        }
        s.push_str(&format!(
            "    <DataSet timestep=\"{:e}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
            e.time,
            escape_xml(&e.file)
        ));
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    Ok(s.into_bytes())
}

/// Appends one inline binary `<DataArray>` element at the given indent.
fn data_array(out: &mut Vec<u8>, indent: usize, ty: &str, name: &str, comps: u32, raw: &[u8]) {
    let pad = " ".repeat(indent);
    let comps = if comps == 1 {
        String::new()
    } else {
        format!(" NumberOfComponents=\"{comps}\"")
    };
    out.extend_from_slice(
        format!("{pad}<DataArray type=\"{ty}\" Name=\"{name}\"{comps} format=\"binary\">")
            .as_bytes(),
    );
    let mut payload = Vec::with_capacity(8 + raw.len());
    payload.extend_from_slice(&(raw.len() as u64).to_le_bytes());
    payload.extend_from_slice(raw);
    base64_encode_into(&payload, out);
    out.extend_from_slice(b"</DataArray>\n");
}

/// Concatenates the little-endian bytes of every value.
fn le_bytes<T, const N: usize>(v: impl IntoIterator<Item = T>, f: fn(T) -> [u8; N]) -> Vec<u8> {
    v.into_iter().flat_map(f).collect()
}

/// Little-endian bytes of `x, y, z` for every vector.
fn vec3_bytes(v: &[Vector3<f64>]) -> Vec<u8> {
    v.iter()
        .flat_map(|p| [p.x, p.y, p.z])
        .flat_map(f64::to_le_bytes)
        .collect()
}

/// Escapes the five XML special characters for use in an attribute value.
fn escape_xml(s: &str) -> String {
    let mut r = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => r.push_str("&amp;"),
            '<' => r.push_str("&lt;"),
            '>' => r.push_str("&gt;"),
            '"' => r.push_str("&quot;"),
            '\'' => r.push_str("&apos;"),
            c => r.push(c),
        }
    }
    r
}

/// Appends the standard (RFC 4648, padded) base64 encoding of `input` to `out`.
fn base64_encode_into(input: &[u8], out: &mut Vec<u8>) {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    out.reserve(input.len().div_ceil(3) * 4);
    let mut chunks = input.chunks_exact(3);
    for c in &mut chunks {
        let b = u32::from(c[0]) << 16 | u32::from(c[1]) << 8 | u32::from(c[2]);
        out.extend([18, 12, 6, 0].map(|s| ALPHABET[(b >> s & 63) as usize]));
    }
    match *chunks.remainder() {
        [a] => {
            let b = u32::from(a) << 16;
            out.extend_from_slice(&[
                ALPHABET[(b >> 18) as usize],
                ALPHABET[(b >> 12 & 63) as usize],
            ]);
            out.extend_from_slice(b"==");
        }
        [a, c] => {
            let b = u32::from(a) << 16 | u32::from(c) << 8;
            out.extend([18, 12, 6].map(|s| ALPHABET[(b >> s & 63) as usize]));
            out.push(b'=');
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b64(s: &[u8]) -> String {
        let mut out = Vec::new();
        base64_encode_into(s, &mut out);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn base64_rfc4648_vectors() {
        let cases: [(&str, &str); 7] = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (input, expected) in cases {
            assert_eq!(b64(input.as_bytes()), expected, "input {input:?}");
        }
    }

    #[test]
    fn base64_all_byte_values() {
        assert_eq!(b64(&[0, 0, 0]), "AAAA");
        assert_eq!(b64(&[0xff, 0xff, 0xff]), "////");
        assert_eq!(b64(&[0xfb, 0xef, 0xbe]), "++++");
        assert_eq!(b64(&[0x00; 8]), "AAAAAAAAAAA=");
    }

    #[test]
    fn escapes_xml_attributes() {
        assert_eq!(escape_xml(r#"a<b>&"c'"#), "a&lt;b&gt;&amp;&quot;c&apos;");
    }

    #[test]
    fn pvd_rejects_non_finite_time() {
        let e = encode_pvd(&[PvdEntry {
            time: f64::NAN,
            file: "a.vtu".into(),
        }])
        .unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    }

    #[test]
    fn vtu_header_and_cells() {
        let pts = [Vector3::new(1.0, 2.0, 3.0)];
        let s = String::from_utf8(encode_vtu(&pts, &[]).unwrap()).unwrap();
        assert!(s.contains("header_type=\"UInt64\""));
        assert!(s.contains("NumberOfPoints=\"1\" NumberOfCells=\"1\""));
        // types payload: u64 length 1 then byte 1.
        assert!(s.contains(&format!(
            ">{}</DataArray>",
            b64(&[1, 0, 0, 0, 0, 0, 0, 0, 1])
        )));
    }
}
