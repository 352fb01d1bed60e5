//! Integration tests for the VTK writers and atomic file writing (read back with `vtkio`).

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use splat::io::atomic::{write_atomic, write_atomic_with};
use splat::io::vtk::{Field, FieldData, PvdEntry, encode_vtu, write_pvd, write_vtu};
use vtkio::model::{
    Attribute, CellType, DataSet, IOBuffer, Piece, UnstructuredGridPiece, VertexNumbers,
};

/// A fresh, empty scratch directory unique to this process and call.
fn scratch_dir(tag: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "splat-vtk-test-{}-{tag}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn dir_entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

/// Points plus density, velocity, id and kind fields.
type Sample = (
    Vec<Vector3<f64>>,
    Vec<f64>,
    Vec<Vector3<f64>>,
    Vec<u32>,
    Vec<u8>,
);

/// Deterministic pseudo-random values (xorshift) including awkward floats.
fn sample(n: usize) -> Sample {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let mut f = move || (next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
    let pts: Vec<_> = (0..n)
        .map(|_| Vector3::new(f(), f() * 1e-6, f() * 1e6))
        .collect();
    let mut rho: Vec<f64> = (0..n).map(|_| 1000.0 + f()).collect();
    rho[0] = f64::MIN_POSITIVE;
    rho[1] = -0.0;
    rho[2] = f64::MAX;
    let vel: Vec<_> = (0..n)
        .map(|i| Vector3::new(f(), -f(), i as f64 * 0.1))
        .collect();
    let id: Vec<u32> = (0..n as u32)
        .map(|i| i.wrapping_mul(2_654_435_761))
        .collect();
    let kind: Vec<u8> = (0..n).map(|i| (i % 256) as u8).collect();
    (pts, rho, vel, id, kind)
}

/// Reads `path` with vtkio and returns its single inline unstructured-grid piece.
fn read_piece(path: &Path) -> UnstructuredGridPiece {
    let vtk = vtkio::Vtk::import(path).expect("vtkio failed to read the .vtu");
    match vtk.data {
        DataSet::UnstructuredGrid { pieces, .. } => {
            assert_eq!(pieces.len(), 1);
            match pieces.into_iter().next().unwrap() {
                Piece::Inline(p) => *p,
                other => panic!("expected inline piece, got {other:?}"),
            }
        }
        other => panic!("expected UnstructuredGrid, got {other:?}"),
    }
}

/// Finds a point-data array by name; returns (components, buffer).
fn point_array<'a>(piece: &'a UnstructuredGridPiece, name: &str) -> (u32, &'a IOBuffer) {
    for a in &piece.data.point {
        if let Attribute::DataArray(da) = a
            && da.name == name
        {
            return (da.elem.num_comp(), &da.data);
        }
    }
    panic!("point array {name} not found");
}

fn flat(v: &[Vector3<f64>]) -> Vec<f64> {
    v.iter().flat_map(|p| [p.x, p.y, p.z]).collect()
}

/// Bitwise f64 comparison (exact, and distinguishes -0.0).
fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn vtu_round_trips_through_vtkio() {
    let n = 1000;
    let (pts, rho, vel, id, kind) = sample(n);
    let fields = [
        Field {
            name: "density",
            data: FieldData::F64(&rho),
        },
        Field {
            name: "velocity",
            data: FieldData::Vec3(&vel),
        },
        Field {
            name: "id",
            data: FieldData::U32(&id),
        },
        Field {
            name: "kind",
            data: FieldData::U8(&kind),
        },
    ];
    let dir = scratch_dir("roundtrip");
    let path = dir.join("frame_000000.vtu");
    write_vtu(&path, &pts, &fields).unwrap();
    assert_eq!(dir_entries(&dir), ["frame_000000.vtu"]);

    let piece = read_piece(&path);
    assert_eq!(piece.num_points(), n);
    match &piece.points {
        IOBuffer::F64(v) => assert_eq!(bits(v), bits(&flat(&pts))),
        other => panic!("points not Float64: {:?}", other.scalar_type()),
    }

    // One VTK_VERTEX cell per point.
    assert_eq!(piece.cells.types, vec![CellType::Vertex; n]);
    match &piece.cells.cell_verts {
        VertexNumbers::XML {
            connectivity,
            offsets,
        } => {
            assert_eq!(*connectivity, (0..n as u64).collect::<Vec<_>>());
            assert_eq!(*offsets, (1..=n as u64).collect::<Vec<_>>());
        }
        other => panic!("unexpected cell layout {other:?}"),
    }

    assert_eq!(piece.data.point.len(), 4);
    match point_array(&piece, "density") {
        (1, IOBuffer::F64(v)) => assert_eq!(bits(v), bits(&rho)),
        (c, b) => panic!("density: {c} comps, {:?}", b.scalar_type()),
    }
    match point_array(&piece, "velocity") {
        (3, IOBuffer::F64(v)) => assert_eq!(bits(v), bits(&flat(&vel))),
        (c, b) => panic!("velocity: {c} comps, {:?}", b.scalar_type()),
    }
    match point_array(&piece, "id") {
        (1, IOBuffer::U32(v)) => assert_eq!(*v, id),
        (c, b) => panic!("id: {c} comps, {:?}", b.scalar_type()),
    }
    match point_array(&piece, "kind") {
        (1, IOBuffer::U8(v)) => assert_eq!(*v, kind),
        (c, b) => panic!("kind: {c} comps, {:?}", b.scalar_type()),
    }
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn vtu_header_format() {
    let bytes = encode_vtu(&[Vector3::zeros()], &[]).unwrap();
    let s = String::from_utf8(bytes).unwrap();
    assert!(s.starts_with("<?xml version=\"1.0\"?>\n"));
    assert!(s.contains(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    ));
    assert!(s.contains("type=\"Int64\" Name=\"connectivity\""));
    assert!(s.contains("type=\"Int64\" Name=\"offsets\""));
    assert!(s.contains("type=\"UInt8\" Name=\"types\""));
    assert!(
        s.contains("type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"binary\"")
    );
}

#[test]
fn encode_is_deterministic() {
    let (pts, rho, vel, id, kind) = sample(257);
    let fields = [
        Field {
            name: "density",
            data: FieldData::F64(&rho),
        },
        Field {
            name: "velocity",
            data: FieldData::Vec3(&vel),
        },
        Field {
            name: "id",
            data: FieldData::U32(&id),
        },
        Field {
            name: "kind",
            data: FieldData::U8(&kind),
        },
    ];
    let a = encode_vtu(&pts, &fields).unwrap();
    let b = encode_vtu(&pts, &fields).unwrap();
    assert_eq!(a, b);

    let dir = scratch_dir("determinism");
    write_vtu(&dir.join("a.vtu"), &pts, &fields).unwrap();
    write_vtu(&dir.join("b.vtu"), &pts, &fields).unwrap();
    assert_eq!(fs::read(dir.join("a.vtu")).unwrap(), a);
    assert_eq!(fs::read(dir.join("b.vtu")).unwrap(), a);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn zero_points() {
    let empty_f: [f64; 0] = [];
    let empty_v: [Vector3<f64>; 0] = [];
    let fields = [
        Field {
            name: "density",
            data: FieldData::F64(&empty_f),
        },
        Field {
            name: "velocity",
            data: FieldData::Vec3(&empty_v),
        },
    ];
    let dir = scratch_dir("zero");
    let path = dir.join("empty.vtu");
    write_vtu(&path, &[], &fields).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    assert!(text.contains("NumberOfPoints=\"0\" NumberOfCells=\"0\""));

    let piece = read_piece(&path);
    assert_eq!(piece.num_points(), 0);
    assert!(piece.cells.types.is_empty());
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn length_mismatch_names_the_field() {
    let pts = vec![Vector3::zeros(); 3];
    let ok = [1.0, 2.0, 3.0];
    let short = [1u32, 2];
    let fields = [
        Field {
            name: "density",
            data: FieldData::F64(&ok),
        },
        Field {
            name: "neighbour_count",
            data: FieldData::U32(&short),
        },
    ];
    let err = encode_vtu(&pts, &fields).unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
    assert!(err.to_string().contains("neighbour_count"), "{err}");

    // write_vtu propagates the error and creates nothing.
    let dir = scratch_dir("mismatch");
    let err = write_vtu(&dir.join("bad.vtu"), &pts, &fields).unwrap_err();
    assert!(err.to_string().contains("neighbour_count"), "{err}");
    assert!(dir_entries(&dir).is_empty());
    fs::remove_dir_all(&dir).unwrap();
}

/// Returns the value of attribute `key` in an XML start tag's text.
fn attr<'a>(tag: &'a str, key: &str) -> &'a str {
    let pat = format!(" {key}=\"");
    let start = tag
        .find(&pat)
        .unwrap_or_else(|| panic!("no {key} in {tag}"))
        + pat.len();
    let len = tag[start..].find('"').unwrap();
    &tag[start..start + len]
}

/// Checks that all tags are balanced and returns the tag texts (between `<` and `>`).
fn check_xml_tags(text: &str) -> Vec<&str> {
    let mut stack: Vec<&str> = Vec::new();
    let mut tags = Vec::new();
    let mut rest = text;
    while let Some(open) = rest.find('<') {
        let close = rest[open..].find('>').expect("unterminated tag") + open;
        let tag = &rest[open + 1..close];
        assert!(!tag.contains('<'), "malformed tag {tag}");
        tags.push(tag);
        let name = tag
            .trim_start_matches('/')
            .split([' ', '/'])
            .next()
            .unwrap();
        if tag.starts_with('?') || tag.ends_with('/') {
            // declaration or self-closing
        } else if tag.starts_with('/') {
            assert_eq!(stack.pop(), Some(name), "mismatched </{name}>");
        } else {
            stack.push(name);
        }
        rest = &rest[close + 1..];
    }
    assert!(stack.is_empty(), "unclosed tags {stack:?}");
    assert!(rest.trim().is_empty());
    tags
}

#[test]
fn pvd_lists_entries_in_order() {
    let dir = scratch_dir("pvd");
    let entries = vec![
        PvdEntry {
            time: 0.0,
            file: "frames/frame_000000.vtu".into(),
        },
        PvdEntry {
            time: 1e-7,
            file: "frames/frame_000001.vtu".into(),
        },
        PvdEntry {
            time: 0.1 + 0.2,
            file: "frames/frame_000002.vtu".into(),
        },
        PvdEntry {
            time: 2.5e-3,
            file: "frames/a&b.vtu".into(),
        },
    ];
    let path = dir.join("run.pvd");
    write_pvd(&path, &entries).unwrap();
    assert_eq!(dir_entries(&dir), ["run.pvd"]);

    let text = fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("<?xml version=\"1.0\"?>\n"));
    let tags = check_xml_tags(&text);
    let root = tags.iter().find(|t| t.starts_with("VTKFile")).unwrap();
    assert_eq!(attr(root, "type"), "Collection");
    assert!(tags.contains(&"Collection"));
    let datasets: Vec<_> = tags.iter().filter(|t| t.starts_with("DataSet ")).collect();
    assert_eq!(datasets.len(), entries.len());
    for (tag, e) in datasets.iter().zip(&entries) {
        let t: f64 = attr(tag, "timestep").parse().unwrap();
        assert_eq!(
            t.to_bits(),
            e.time.to_bits(),
            "time must round-trip exactly"
        );
        assert_eq!(attr(tag, "file").replace("&amp;", "&"), e.file);
    }
    assert!(text.contains("file=\"frames/a&amp;b.vtu\""));

    // Rewriting replaces the collection atomically.
    write_pvd(&path, &entries[..1]).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    assert_eq!(
        check_xml_tags(&text)
            .iter()
            .filter(|t| t.starts_with("DataSet "))
            .count(),
        1
    );
    assert_eq!(dir_entries(&dir), ["run.pvd"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn empty_pvd_is_well_formed() {
    let dir = scratch_dir("pvd-empty");
    let path = dir.join("empty.pvd");
    write_pvd(&path, &[]).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    let tags = check_xml_tags(&text);
    assert!(!tags.iter().any(|t| t.starts_with("DataSet")));
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn write_atomic_leaves_no_temp_file() {
    let dir = scratch_dir("atomic");
    let path = dir.join("state.json");
    write_atomic(&path, b"first").unwrap();
    write_atomic(&path, b"second, longer").unwrap();
    write_atomic_with(&path, |w| {
        w.write_all(b"streamed ")?;
        w.write_all(b"third")
    })
    .unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"streamed third");
    assert_eq!(dir_entries(&dir), ["state.json"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn failing_write_returns_error_and_creates_nothing() {
    let dir = scratch_dir("atomic-fail");
    let missing = dir.join("does-not-exist");
    let target = missing.join("out.vtu");
    assert!(write_atomic(&target, b"data").is_err());
    assert!(write_vtu(&target, &[Vector3::zeros()], &[]).is_err());
    assert!(!missing.exists());
    assert!(dir_entries(&dir).is_empty());

    // A writer error midway removes the temp file and keeps the old contents.
    let path = dir.join("keep.txt");
    write_atomic(&path, b"old").unwrap();
    let err = write_atomic_with(&path, |w| {
        w.write_all(&[b'x'; 100_000])?;
        Err(std::io::Error::other("simulated failure"))
    })
    .unwrap_err();
    assert_eq!(err.to_string(), "simulated failure");
    assert_eq!(fs::read(&path).unwrap(), b"old");
    assert_eq!(dir_entries(&dir), ["keep.txt"]);
    fs::remove_dir_all(&dir).unwrap();
}
