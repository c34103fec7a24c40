//! VTU / PVD / CSV / atomic-write tests: write small files and parse them back minimally.

use fracporo::output::csv::write_csv;
use fracporo::output::{
    read_vtu_arrays, write_atomic, write_atomic_with, write_vtu, CellsRef, FieldData, Pvd, VtuPiece,
};
use std::io::{self, Write};
use std::path::Path;

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = tag[i..].find('"')? + i;
    Some(tag[i..j].to_string())
}

/// The XML part of a VTU file (everything before the appended block) and the appended bytes
/// (after the `_` marker, up to the closing tag).
fn split_appended(bytes: &[u8]) -> (String, &[u8]) {
    let open = b"<AppendedData encoding=\"raw\">\n   _";
    let i = bytes
        .windows(open.len())
        .position(|w| w == open)
        .expect("an appended raw block");
    let close = b"\n  </AppendedData>\n</VTKFile>\n";
    assert!(bytes.ends_with(close), "file ends with the closing tags");
    let xml = String::from_utf8(bytes[..i].to_vec()).expect("XML header is UTF-8");
    (xml, &bytes[i + open.len()..bytes.len() - close.len()])
}

/// (attributes of the opening tag, payload) of every DataArray, in file order. The arrays must
/// tile the appended block exactly, each as a UInt64 byte count and its bytes.
fn data_arrays(bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let (xml, data) = split_appended(bytes);
    let mut out = Vec::new();
    let mut next = 0;
    for t in xml.split("<DataArray").skip(1) {
        let open = t[..t.find("/>").expect("self-closing DataArray")].to_string();
        assert_eq!(attr(&open, "format").as_deref(), Some("appended"), "{open}");
        let offset: usize = attr(&open, "offset").unwrap().parse().unwrap();
        assert_eq!(offset, next, "arrays follow each other: {open}");
        let n = u64::from_le_bytes(data[offset..offset + 8].try_into().unwrap()) as usize;
        out.push((open, data[offset + 8..offset + 8 + n].to_vec()));
        next = offset + 8 + n;
    }
    assert_eq!(next, data.len(), "the arrays fill the appended block");
    out
}

fn f64s(b: &[u8]) -> Vec<f64> {
    b.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn i64s(b: &[u8]) -> Vec<i64> {
    b.chunks_exact(8)
        .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn no_temp_files(dir: &Path) -> bool {
    std::fs::read_dir(dir)
        .unwrap()
        .all(|e| !e.unwrap().file_name().to_string_lossy().contains(".tmp."))
}

#[test]
fn two_triangles_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.vtu");
    let pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let tris = [[0u32, 1, 2], [0, 2, 3]];
    let p = [1.0, 2.0, 3.0, 4.5];
    let u = [[0.1, -0.1], [0.2, 0.0], [0.0, 0.3], [1e-300, 7.0]];
    let cid = [10.0, 20.0];
    let stress = [[1.0, 2.0, 0.5, 3.0], [4.0, 5.0, 6.0, 7.0]];
    let piece = VtuPiece {
        points: &pts,
        cells: CellsRef::Triangles(&tris),
        point_data: vec![
            ("pressure", FieldData::Scalar(&p)),
            ("u", FieldData::Vector2(&u)),
        ],
        cell_data: vec![
            ("id", FieldData::Scalar(&cid)),
            ("stress", FieldData::PlaneTensor(&stress)),
        ],
    };
    write_vtu(&path, &piece).unwrap();
    // Set FRACPORO_KEEP_VTU=/some/dir to keep the file for an external check (meshio, ParaView).
    if let Ok(keep) = std::env::var("FRACPORO_KEEP_VTU") {
        std::fs::copy(&path, Path::new(&keep).join("output_two_triangles.vtu")).unwrap();
    }
    let bytes = std::fs::read(&path).unwrap();
    let xml = split_appended(&bytes).0;
    assert!(xml.starts_with("<?xml"));
    assert!(xml.contains("header_type=\"UInt64\""));
    assert!(xml.contains("NumberOfPoints=\"4\""));
    assert!(xml.contains("NumberOfCells=\"2\""));
    for tag in [
        "UnstructuredGrid",
        "Piece",
        "PointData",
        "CellData",
        "Points",
        "Cells",
    ] {
        assert_eq!(
            xml.matches(&format!("<{tag}")).count(),
            xml.matches(&format!("</{tag}>")).count(),
            "balanced <{tag}>"
        );
    }
    assert!(
        xml.contains("<CellData Scalars=\"id\" Tensors=\"stress\">"),
        "{xml}"
    );
    assert!(
        xml.contains("<PointData Scalars=\"pressure\" Vectors=\"u\">"),
        "{xml}"
    );
    let arrays = data_arrays(&bytes);
    let get = |name: &str| {
        arrays
            .iter()
            .find(|(a, _)| attr(a, "Name").as_deref() == Some(name))
            .unwrap_or_else(|| panic!("array {name}"))
    };
    let (a, b) = get("pressure");
    assert_eq!(attr(a, "NumberOfComponents").unwrap(), "1");
    assert_eq!(f64s(b), p.to_vec());
    let (a, b) = get("u");
    assert_eq!(attr(a, "NumberOfComponents").unwrap(), "3");
    let uu = f64s(b);
    assert_eq!(uu.len(), 12);
    for (i, v) in u.iter().enumerate() {
        assert_eq!(uu[3 * i], v[0]);
        assert_eq!(uu[3 * i + 1], v[1]);
        assert_eq!(uu[3 * i + 2], 0.0);
    }
    let (a, b) = get("stress");
    // VTK's symmetric tensor order XX, YY, ZZ, XY, YZ, XZ.
    assert_eq!(attr(a, "NumberOfComponents").unwrap(), "6");
    assert_eq!(
        f64s(b),
        vec![1.0, 2.0, 0.5, 3.0, 0.0, 0.0, 4.0, 5.0, 6.0, 7.0, 0.0, 0.0]
    );
    assert_eq!(f64s(&get("id").1), cid.to_vec());
    let xyz = f64s(&get("Points").1);
    assert_eq!(xyz, vec![0., 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.]);
    assert_eq!(i64s(&get("connectivity").1), vec![0, 1, 2, 0, 2, 3]);
    assert_eq!(i64s(&get("offsets").1), vec![3, 6]);
    assert_eq!(get("types").1, vec![5u8, 5]);
    // The library's reader (used by the CLI tests) reads the same arrays.
    let lib = read_vtu_arrays(&path).unwrap();
    assert_eq!(lib.len(), arrays.len());
    for (a, (open, b)) in lib.iter().zip(&arrays) {
        assert_eq!(Some(&a.name), attr(open, "Name").as_ref());
        assert_eq!(&a.bytes, b, "{}", a.name);
    }
    assert_eq!(lib[0].f64s(), p.to_vec());
    // A truncated file is refused with the file named.
    let cut = dir.path().join("cut.vtu");
    std::fs::write(&cut, &bytes[..bytes.len() - 40]).unwrap();
    let e = read_vtu_arrays(&cut).unwrap_err();
    assert_eq!(e.kind(), io::ErrorKind::InvalidData);
    assert!(e.to_string().contains("cut.vtu"), "{e}");
    std::fs::remove_file(&cut).unwrap();
    assert!(no_temp_files(dir.path()));
}

#[test]
fn lines_are_vtk_line_cells() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("f.vtu");
    let pts = [[0.0, 0.5], [0.5, 0.5], [1.0, 0.5]];
    let segs = [[0u32, 1], [1, 2]];
    let aperture = [1e-4, 2e-4];
    let piece = VtuPiece {
        points: &pts,
        cells: CellsRef::Lines(&segs),
        point_data: vec![],
        cell_data: vec![("aperture", FieldData::Scalar(&aperture))],
    };
    write_vtu(&path, &piece).unwrap();
    let arrays = data_arrays(&std::fs::read(&path).unwrap());
    let types = arrays
        .iter()
        .find(|(a, _)| attr(a, "Name").as_deref() == Some("types"))
        .unwrap();
    assert_eq!(types.1, vec![3u8, 3]);
    let offsets = arrays
        .iter()
        .find(|(a, _)| attr(a, "Name").as_deref() == Some("offsets"))
        .unwrap();
    assert_eq!(i64s(&offsets.1), vec![2, 4]);
}

#[test]
fn nan_is_rejected_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.vtu");
    let pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
    let tris = [[0u32, 1, 2]];
    let u = [[0.0, 0.0], [0.0, f64::NAN], [0.0, 0.0]];
    let piece = VtuPiece {
        points: &pts,
        cells: CellsRef::Triangles(&tris),
        point_data: vec![("u", FieldData::Vector2(&u))],
        cell_data: vec![],
    };
    let err = write_vtu(&path, &piece).unwrap_err();
    assert_eq!(err.kind(), io::ErrorKind::InvalidData);
    let msg = err.to_string();
    assert!(msg.contains("'u'") && msg.contains("index 1"), "{msg}");
    assert!(!path.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);

    // An existing good file is not replaced by a failed write.
    let ok = [[0.0, 0.0]; 3];
    let good = VtuPiece {
        point_data: vec![("u", FieldData::Vector2(&ok))],
        ..piece.clone()
    };
    write_vtu(&path, &good).unwrap();
    let before = std::fs::read(&path).unwrap();
    let inf = [f64::INFINITY];
    let bad_cell = VtuPiece {
        cell_data: vec![("k", FieldData::Scalar(&inf))],
        ..good.clone()
    };
    let err = write_vtu(&path, &bad_cell).unwrap_err();
    assert!(err.to_string().contains("'k'"));
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert!(no_temp_files(dir.path()));
}

#[test]
fn size_and_index_mismatches_are_rejected() {
    let pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
    let tris = [[0u32, 1, 3]];
    let dir = tempfile::tempdir().unwrap();
    let piece = VtuPiece {
        points: &pts,
        cells: CellsRef::Triangles(&tris),
        point_data: vec![],
        cell_data: vec![],
    };
    let e = write_vtu(&dir.path().join("a.vtu"), &piece).unwrap_err();
    assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    let tris = [[0u32, 1, 2]];
    let short = [1.0, 2.0];
    let piece = VtuPiece {
        points: &pts,
        cells: CellsRef::Triangles(&tris),
        point_data: vec![("p", FieldData::Scalar(&short))],
        cell_data: vec![],
    };
    let e = write_vtu(&dir.path().join("b.vtu"), &piece).unwrap_err();
    assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
}

#[test]
fn pvd_lists_entries_and_is_rewritten() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.pvd");
    let mut pvd = Pvd::new(&path);
    pvd.add(0.0, "matrix_0000.vtu", 0);
    pvd.add(0.0, "fracture_0000.vtu", 1);
    pvd.write().unwrap();
    pvd.add(1.5e-3, "matrix_0001.vtu", 0);
    pvd.add(1.5e-3, "fracture_0001.vtu", 1);
    pvd.write().unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    assert!(xml.contains("type=\"Collection\""));
    let sets: Vec<&str> = xml.lines().filter(|l| l.contains("<DataSet")).collect();
    assert_eq!(sets.len(), 4);
    assert_eq!(attr(sets[2], "file").unwrap(), "matrix_0001.vtu");
    assert_eq!(attr(sets[3], "part").unwrap(), "1");
    assert_eq!(
        attr(sets[3], "timestep").unwrap().parse::<f64>().unwrap(),
        1.5e-3
    );
    assert!(no_temp_files(dir.path()));
}

#[test]
fn atomic_write_with_error_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.txt");
    write_atomic(&path, b"first").unwrap();
    let r = write_atomic_with(&path, |w: &mut dyn Write| {
        w.write_all(b"half")?;
        Err(io::Error::other("boom"))
    });
    assert!(r.is_err());
    assert_eq!(std::fs::read(&path).unwrap(), b"first");
    assert!(no_temp_files(dir.path()));
    assert!(write_atomic(&dir.path().join("no/such/dir/x"), b"x").is_err());
}

#[test]
fn csv_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.csv");
    write_csv(&path, &["t", "err"], &[vec![0.0, 1e-12], vec![0.5, 0.25]]).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,err");
    let v: Vec<f64> = lines[1].split(',').map(|s| s.parse().unwrap()).collect();
    assert_eq!(v, vec![0.0, 1e-12]);
    assert_eq!(lines[2], "0.5,0.25");
    assert!(write_csv(&path, &["a"], &[vec![1.0, 2.0]]).is_err());
}
