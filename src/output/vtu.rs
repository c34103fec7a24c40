//! VTK XML UnstructuredGrid (.vtu) writer for triangles (VTK_TRIANGLE = 5) or line segments
//! (VTK_LINE = 3), with point and cell data.
//!
//! Format: `format="binary"` inline base64, `header_type="UInt64"`, little endian; for each
//! array the 8-byte byte-count header and the raw data are base64-encoded together (the layout
//! VTK uses for uncompressed binary data). Coordinates and fields are Float64, connectivity and
//! offsets Int64, cell types UInt8. 2D points and 2D vectors are written with three components
//! (z = 0) so that ParaView's filters (Warp By Vector, Glyph) work directly.
//!
//! Non-finite values are refused: the writer returns `io::ErrorKind::InvalidData` naming the
//! array and the first bad index, and no file is created or replaced.

use super::atomic::write_atomic_with;
use base64::engine::general_purpose::STANDARD;
use base64::write::EncoderWriter;
use std::io::{self, Write};
use std::path::Path;

/// VTK cell type id of a triangle.
pub const VTK_TRIANGLE: u8 = 5;
/// VTK cell type id of a line segment.
pub const VTK_LINE: u8 = 3;

/// One data array attached to points or cells.
#[derive(Debug, Clone, Copy)]
pub enum FieldData<'a> {
    /// One value per entity.
    Scalar(&'a [f64]),
    /// A 2D vector per entity, written as 3 components with z = 0.
    Vector2(&'a [[f64; 2]]),
    /// A 3D vector per entity.
    Vector3(&'a [[f64; 3]]),
    /// A symmetric 2D tensor per entity as `[xx, yy, xy]`, written as a full 3x3 tensor
    /// (9 components, zz = xz = yz = 0) which ParaView recognises as a tensor.
    SymTensor2(&'a [[f64; 3]]),
}

impl FieldData<'_> {
    fn len(&self) -> usize {
        match self {
            FieldData::Scalar(v) => v.len(),
            FieldData::Vector2(v) => v.len(),
            FieldData::Vector3(v) => v.len(),
            FieldData::SymTensor2(v) => v.len(),
        }
    }

    fn ncomp(&self) -> usize {
        match self {
            FieldData::Scalar(_) => 1,
            FieldData::Vector2(_) | FieldData::Vector3(_) => 3,
            FieldData::SymTensor2(_) => 9,
        }
    }

    /// Index of the first entity with a non-finite component.
    fn first_non_finite(&self) -> Option<usize> {
        match self {
            FieldData::Scalar(v) => v.iter().position(|x| !x.is_finite()),
            FieldData::Vector2(v) => v.iter().position(|x| x.iter().any(|c| !c.is_finite())),
            FieldData::Vector3(v) => v.iter().position(|x| x.iter().any(|c| !c.is_finite())),
            FieldData::SymTensor2(v) => v.iter().position(|x| x.iter().any(|c| !c.is_finite())),
        }
    }

    /// Streams the little-endian Float64 values (2D vectors padded with z = 0, symmetric
    /// tensors as full 3x3) into `w`: `len() * ncomp() * 8` bytes.
    fn write_bytes(&self, w: &mut dyn Write) -> io::Result<()> {
        let le = |x: f64| x.to_le_bytes();
        match self {
            FieldData::Scalar(v) => write_le(w, v.iter().copied(), le),
            FieldData::Vector2(v) => write_le(w, v.iter().flat_map(|x| [x[0], x[1], 0.0]), le),
            FieldData::Vector3(v) => write_le(w, v.iter().flatten().copied(), le),
            FieldData::SymTensor2(v) => write_le(
                w,
                v.iter()
                    .flat_map(|t| [t[0], t[2], 0.0, t[2], t[1], 0.0, 0.0, 0.0, 0.0]),
                le,
            ),
        }
    }
}

/// The cells of a piece.
#[derive(Debug, Clone, Copy)]
pub enum CellsRef<'a> {
    /// Triangles (0-based point indices), written as VTK_TRIANGLE.
    Triangles(&'a [[u32; 3]]),
    /// Line segments (0-based point indices), written as VTK_LINE.
    Lines(&'a [[u32; 2]]),
}

impl CellsRef<'_> {
    fn len(&self) -> usize {
        match self {
            CellsRef::Triangles(c) => c.len(),
            CellsRef::Lines(c) => c.len(),
        }
    }
    fn nodes_per_cell(&self) -> usize {
        match self {
            CellsRef::Triangles(_) => 3,
            CellsRef::Lines(_) => 2,
        }
    }
    fn vtk_type(&self) -> u8 {
        match self {
            CellsRef::Triangles(_) => VTK_TRIANGLE,
            CellsRef::Lines(_) => VTK_LINE,
        }
    }
    fn flat(&self) -> Vec<u32> {
        match self {
            CellsRef::Triangles(c) => c.iter().flatten().copied().collect(),
            CellsRef::Lines(c) => c.iter().flatten().copied().collect(),
        }
    }
}

/// One unstructured-grid piece: 2D points (z = 0), cells, and named data arrays.
#[derive(Debug, Clone)]
pub struct VtuPiece<'a> {
    pub points: &'a [[f64; 2]],
    pub cells: CellsRef<'a>,
    pub point_data: Vec<(&'a str, FieldData<'a>)>,
    pub cell_data: Vec<(&'a str, FieldData<'a>)>,
}

fn invalid_input(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes one `<DataArray>`: base64 of (UInt64 byte count header ++ data), the VTK uncompressed
/// inline binary layout. `data` streams the `nbytes` bytes of the array into the encoder (no copy
/// of the whole array is made: a million-cell output writes hundreds of MB).
fn write_array(
    w: &mut dyn Write,
    indent: &str,
    ty: &str,
    name: Option<&str>,
    ncomp: usize,
    nbytes: usize,
    data: &mut dyn FnMut(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    write!(w, "{indent}<DataArray type=\"{ty}\"")?;
    if let Some(n) = name {
        write!(w, " Name=\"{}\"", xml_escape(n))?;
    }
    writeln!(w, " NumberOfComponents=\"{ncomp}\" format=\"binary\">")?;
    write!(w, "{indent}  ")?;
    {
        let mut enc = EncoderWriter::new(&mut *w, &STANDARD);
        enc.write_all(&(nbytes as u64).to_le_bytes())?;
        let mut counted = Counted {
            inner: &mut enc,
            n: 0,
        };
        data(&mut counted)?;
        if counted.n != nbytes {
            return Err(invalid_input(format!(
                "DataArray {name:?}: {} bytes written, {nbytes} announced",
                counted.n
            )));
        }
        enc.finish()?;
    }
    writeln!(w)?;
    writeln!(w, "{indent}</DataArray>")
}

/// Counts the bytes that pass through.
struct Counted<'a> {
    inner: &'a mut dyn Write,
    n: usize,
}

impl Write for Counted<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let k = self.inner.write(buf)?;
        self.n += k;
        Ok(k)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

/// Streams little-endian values through a small buffer.
fn write_le<T, const N: usize>(
    w: &mut dyn Write,
    values: impl Iterator<Item = T>,
    to_le: impl Fn(T) -> [u8; N],
) -> io::Result<()> {
    let mut buf = Vec::with_capacity(1 << 16);
    for v in values {
        buf.extend_from_slice(&to_le(v));
        if buf.len() >= (1 << 16) - N {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

fn check_fields(kind: &str, fields: &[(&str, FieldData)], n: usize) -> io::Result<()> {
    for (i, (name, f)) in fields.iter().enumerate() {
        if f.len() != n {
            return Err(invalid_input(format!(
                "{kind} field '{name}' has {} entries, expected {n}",
                f.len()
            )));
        }
        if fields[..i].iter().any(|(other, _)| other == name) {
            return Err(invalid_input(format!(
                "duplicate {kind} field name '{name}'"
            )));
        }
        if let Some(bad) = f.first_non_finite() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{kind} field '{name}' has a non-finite value at index {bad}"),
            ));
        }
    }
    Ok(())
}

/// Checks a piece: field sizes, cell indices, finiteness of coordinates and data.
pub fn validate(piece: &VtuPiece) -> io::Result<()> {
    let np = piece.points.len();
    if let Some(bad) = piece
        .points
        .iter()
        .position(|x| !x[0].is_finite() || !x[1].is_finite())
    {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("point coordinates have a non-finite value at index {bad}"),
        ));
    }
    let flat = piece.cells.flat();
    if let Some(pos) = flat.iter().position(|&i| i as usize >= np) {
        let k = piece.cells.nodes_per_cell();
        return Err(invalid_input(format!(
            "cell {} refers to point {} but there are {np} points",
            pos / k,
            flat[pos]
        )));
    }
    check_fields("point", &piece.point_data, np)?;
    check_fields("cell", &piece.cell_data, piece.cells.len())?;
    Ok(())
}

fn write_data_section(
    w: &mut dyn Write,
    tag: &str,
    fields: &[(&str, FieldData)],
) -> io::Result<()> {
    let scalars = fields
        .iter()
        .find(|(_, f)| matches!(f, FieldData::Scalar(_)))
        .map(|(n, _)| *n);
    let vectors = fields
        .iter()
        .find(|(_, f)| matches!(f, FieldData::Vector2(_) | FieldData::Vector3(_)))
        .map(|(n, _)| *n);
    write!(w, "      <{tag}")?;
    if let Some(s) = scalars {
        write!(w, " Scalars=\"{}\"", xml_escape(s))?;
    }
    if let Some(v) = vectors {
        write!(w, " Vectors=\"{}\"", xml_escape(v))?;
    }
    writeln!(w, ">")?;
    for (name, f) in fields {
        let nbytes = f.len() * f.ncomp() * 8;
        write_array(
            w,
            "        ",
            "Float64",
            Some(name),
            f.ncomp(),
            nbytes,
            &mut |w| f.write_bytes(w),
        )?;
    }
    writeln!(w, "      </{tag}>")
}

/// Writes the piece as a complete .vtu document into `w` (no validation; see [`validate`]).
pub fn write_vtu_to(w: &mut dyn Write, piece: &VtuPiece) -> io::Result<()> {
    let np = piece.points.len();
    let nc = piece.cells.len();
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">"
    )?;
    write_data_section(w, "PointData", &piece.point_data)?;
    write_data_section(w, "CellData", &piece.cell_data)?;

    writeln!(w, "      <Points>")?;
    let pts = FieldData::Vector2(piece.points);
    write_array(
        w,
        "        ",
        "Float64",
        Some("Points"),
        3,
        np * 24,
        &mut |w| pts.write_bytes(w),
    )?;
    writeln!(w, "      </Points>")?;

    writeln!(w, "      <Cells>")?;
    let k = piece.cells.nodes_per_cell();
    let conn = piece.cells.flat();
    write_array(
        w,
        "        ",
        "Int64",
        Some("connectivity"),
        1,
        conn.len() * 8,
        &mut |w| write_le(w, conn.iter().map(|&i| i as i64), i64::to_le_bytes),
    )?;
    write_array(
        w,
        "        ",
        "Int64",
        Some("offsets"),
        1,
        nc * 8,
        &mut |w| write_le(w, (1..=nc as i64).map(|c| c * k as i64), i64::to_le_bytes),
    )?;
    let types = vec![piece.cells.vtk_type(); nc];
    write_array(w, "        ", "UInt8", Some("types"), 1, nc, &mut |w| {
        w.write_all(&types)
    })?;
    writeln!(w, "      </Cells>")?;

    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
}

/// Validates the piece and writes it to `path` atomically.
pub fn write_vtu(path: &Path, piece: &VtuPiece) -> io::Result<()> {
    validate(piece)?;
    write_atomic_with(path, |w| write_vtu_to(w, piece))
}
