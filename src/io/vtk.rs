//! Minimal VTK XML writers: particle `.vtu` files and `.pvd` time collections for ParaView.
//!
//! Data arrays are written inline with `format="binary"`: base64 of a UInt64 byte-count
//! header followed by the raw little-endian values. Output is byte-for-byte deterministic.

use std::io;
use std::path::Path;

use nalgebra::Vector3;

use super::atomic::{write_atomic, write_atomic_with};
use std::io::Write;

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
    let mut out = Vec::with_capacity(1024 + points.len() * 56);
    encode_vtu_to(&mut out, points, fields, None)?;
    Ok(out)
}

/// Encodes a `.vtu` (see [`encode_vtu`]) and writes it atomically to `path`, streaming: no
/// copy of the document or of an array is held (a 1.9M-particle substrate frame is 145 MB).
pub fn write_vtu(path: &Path, points: &[Vector3<f64>], fields: &[Field]) -> io::Result<()> {
    write_vtu_subset(path, points, fields, None)
}

/// Like [`write_vtu`] for the points `subset` (indices into `points` and every field; None:
/// all), without copying them out.
pub fn write_vtu_subset(
    path: &Path,
    points: &[Vector3<f64>],
    fields: &[Field],
    subset: Option<&[u32]>,
) -> io::Result<()> {
    // encode_vtu_to checks the fields before writing; on error the target stays untouched.
    write_atomic_with(path, |w| encode_vtu_to(w, points, fields, subset))
}

/// Fails with `InvalidInput` (naming the field) if a field's length differs from
/// `points.len()`, or if a subset index is out of range.
fn check_fields(
    points: &[Vector3<f64>],
    fields: &[Field],
    subset: Option<&[u32]>,
) -> io::Result<()> {
    let n = points.len();
    let invalid = |m: String| io::Error::new(io::ErrorKind::InvalidInput, m);
    for f in fields {
        if f.data.len() != n {
            return Err(invalid(format!(
                "vtu field '{}' has {} values but there are {n} points",
                f.name,
                f.data.len()
            )));
        }
    }
    if let Some(k) = subset.and_then(|s| s.iter().find(|&&k| k as usize >= n)) {
        return Err(invalid(format!(
            "vtu subset index {k} beyond the {n} points"
        )));
    }
    Ok(())
}

/// Streams the document to `w` (the points `subset`, or all).
fn encode_vtu_to(
    w: &mut dyn Write,
    points: &[Vector3<f64>],
    fields: &[Field],
    subset: Option<&[u32]>,
) -> io::Result<()> {
    check_fields(points, fields, subset)?;
    let n = subset.map_or(points.len(), <[u32]>::len);
    // The points' indices in file order.
    let at = |k: usize| subset.map_or(k, |s| s[k] as usize);
    w.write_all(
        b"<?xml version=\"1.0\"?>\n\
          <VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
          \x20 <UnstructuredGrid>\n",
    )?;
    w.write_all(format!("    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n").as_bytes())?;

    w.write_all(b"      <PointData>\n")?;
    for f in fields {
        let name = escape_xml(f.name);
        match f.data {
            FieldData::F64(v) => data_array(w, "Float64", &name, 1, n * 8, |b| {
                (0..n).try_for_each(|k| b.push(&v[at(k)].to_le_bytes()))
            })?,
            FieldData::Vec3(v) => data_array(w, "Float64", &name, 3, n * 24, |b| {
                (0..n).try_for_each(|k| push_vec3(b, &v[at(k)]))
            })?,
            FieldData::U32(v) => data_array(w, "UInt32", &name, 1, n * 4, |b| {
                (0..n).try_for_each(|k| b.push(&v[at(k)].to_le_bytes()))
            })?,
            FieldData::U8(v) => data_array(w, "UInt8", &name, 1, n, |b| {
                (0..n).try_for_each(|k| b.push(&[v[at(k)]]))
            })?,
        }
    }
    w.write_all(b"      </PointData>\n")?;

    w.write_all(b"      <Points>\n")?;
    data_array(w, "Float64", "Points", 3, n * 24, |b| {
        (0..n).try_for_each(|k| push_vec3(b, &points[at(k)]))
    })?;
    w.write_all(b"      </Points>\n")?;

    // One vertex cell per point: connectivity i, offset i + 1, type 1 (VTK_VERTEX).
    let n64 = n as i64;
    w.write_all(b"      <Cells>\n")?;
    data_array(w, "Int64", "connectivity", 1, n * 8, |b| {
        (0..n64).try_for_each(|i| b.push(&i.to_le_bytes()))
    })?;
    data_array(w, "Int64", "offsets", 1, n * 8, |b| {
        (1..=n64).try_for_each(|i| b.push(&i.to_le_bytes()))
    })?;
    data_array(w, "UInt8", "types", 1, n, |b| {
        (0..n).try_for_each(|_| b.push(&[1u8]))
    })?;
    w.write_all(b"      </Cells>\n")?;

    w.write_all(b"    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n")
}

fn push_vec3(b: &mut Base64Writer, p: &Vector3<f64>) -> io::Result<()> {
    for c in [p.x, p.y, p.z] {
        b.push(&c.to_le_bytes())?;
    }
    Ok(())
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

/// Writes one inline binary `<DataArray>` element (8 spaces of indent) whose `len` raw
/// bytes `fill` streams, after their UInt64 byte count.
fn data_array(
    w: &mut dyn Write,
    ty: &str,
    name: &str,
    comps: u32,
    len: usize,
    fill: impl FnOnce(&mut Base64Writer) -> io::Result<()>,
) -> io::Result<()> {
    let comps = if comps == 1 {
        String::new()
    } else {
        format!(" NumberOfComponents=\"{comps}\"")
    };
    w.write_all(
        format!("        <DataArray type=\"{ty}\" Name=\"{name}\"{comps} format=\"binary\">")
            .as_bytes(),
    )?;
    let mut b = Base64Writer::new(w);
    b.push(&(len as u64).to_le_bytes())?;
    fill(&mut b)?;
    b.finish()?;
    w.write_all(b"</DataArray>\n")
}

/// Streaming standard (RFC 4648, padded) base64: bytes pushed in any pieces give the
/// encoding of their concatenation.
struct Base64Writer<'a> {
    w: &'a mut dyn Write,
    /// Bytes not yet forming a full triple.
    carry: [u8; 3],
    carried: usize,
    buf: Vec<u8>,
}

impl<'a> Base64Writer<'a> {
    fn new(w: &'a mut dyn Write) -> Self {
        Self {
            w,
            carry: [0; 3],
            carried: 0,
            buf: Vec::with_capacity(BASE64_BUF + 4),
        }
    }

    fn push(&mut self, bytes: &[u8]) -> io::Result<()> {
        for &b in bytes {
            self.carry[self.carried] = b;
            self.carried += 1;
            if self.carried == 3 {
                let c = self.carry;
                let v = u32::from(c[0]) << 16 | u32::from(c[1]) << 8 | u32::from(c[2]);
                self.buf
                    .extend([18, 12, 6, 0].map(|s| BASE64_ALPHABET[(v >> s & 63) as usize]));
                self.carried = 0;
                if self.buf.len() >= BASE64_BUF {
                    self.w.write_all(&self.buf)?;
                    self.buf.clear();
                }
            }
        }
        Ok(())
    }

    /// Pads the last partial triple and writes everything out.
    fn finish(mut self) -> io::Result<()> {
        let c = self.carry;
        match self.carried {
            1 => {
                let v = u32::from(c[0]) << 16;
                self.buf.extend_from_slice(&[
                    BASE64_ALPHABET[(v >> 18) as usize],
                    BASE64_ALPHABET[(v >> 12 & 63) as usize],
                    b'=',
                    b'=',
                ]);
            }
            2 => {
                let v = u32::from(c[0]) << 16 | u32::from(c[1]) << 8;
                self.buf
                    .extend([18, 12, 6].map(|s| BASE64_ALPHABET[(v >> s & 63) as usize]));
                self.buf.push(b'=');
            }
            _ => {}
        }
        self.w.write_all(&self.buf)
    }
}

/// Output bytes buffered by [`Base64Writer`] between writes.
const BASE64_BUF: usize = 1 << 16;

const BASE64_ALPHABET: &[u8; 64] =
    b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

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
#[cfg(test)]
fn base64_encode_into(input: &[u8], out: &mut Vec<u8>) {
    let mut b = Base64Writer::new(out);
    b.push(input).expect("writing to a Vec");
    b.finish().expect("writing to a Vec");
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

    #[test]
    fn base64_pieces_encode_as_their_concatenation() {
        let data: Vec<u8> = (0..200_000u32).map(|i| (i * 7919 % 251) as u8).collect();
        let whole = b64(&data);
        for piece in [1, 2, 5, 64, 70_001] {
            let mut out = Vec::new();
            let mut b = Base64Writer::new(&mut out);
            for c in data.chunks(piece) {
                b.push(c).unwrap();
            }
            b.finish().unwrap();
            assert_eq!(String::from_utf8(out).unwrap(), whole, "pieces of {piece}");
        }
    }

    #[test]
    fn subset_is_the_encoding_of_the_copied_points() {
        let pts: Vec<_> = (0..50).map(|i| Vector3::new(i as f64, 0.5, -1.0)).collect();
        let t: Vec<f64> = (0..50).map(|i| 300.0 + i as f64).collect();
        let keep: Vec<u32> = (0..50).filter(|k| k % 3 != 1).collect();
        let field = |t| {
            [Field {
                name: "temperature",
                data: FieldData::F64(t),
            }]
        };
        let mut streamed = Vec::new();
        encode_vtu_to(&mut streamed, &pts, &field(&t), Some(&keep)).unwrap();
        let sub_pts: Vec<_> = keep.iter().map(|&k| pts[k as usize]).collect();
        let sub_t: Vec<f64> = keep.iter().map(|&k| t[k as usize]).collect();
        assert_eq!(streamed, encode_vtu(&sub_pts, &field(&sub_t)).unwrap());
        let bad = encode_vtu_to(&mut Vec::new(), &pts, &field(&t), Some(&[50])).unwrap_err();
        assert_eq!(bad.kind(), io::ErrorKind::InvalidInput);
    }
}
