//! VTK XML UnstructuredGrid (.vtu) writer for triangles (VTK_TRIANGLE = 5) or line segments
//! (VTK_LINE = 3), with point and cell data, and a reader of the files it writes.
//!
//! Format: every `<DataArray>` is `format="appended"` with an `offset` into one
//! `<AppendedData encoding="raw">` block at the end of the file (`header_type="UInt64"`, little
//! endian): each array there is an 8-byte byte count followed by its raw bytes. This is the layout
//! ParaView's own writer uses by default; it is a third smaller than inline base64 and needs no
//! encoding. Coordinates and fields are Float64, connectivity and offsets Int64, cell types UInt8.
//! 2D points and 2D vectors are written with three components (z = 0) so that ParaView's filters
//! (Warp By Vector, Glyph) work directly; symmetric tensors with six (VTK's XX, YY, ZZ, XY, YZ,
//! XZ; VTK 9 and ParaView 5.8 on read them as symmetric tensors).
//!
//! Non-finite values are refused: the writer returns `io::ErrorKind::InvalidData` naming the
//! array and the first bad index, and no file is created or replaced.

use super::atomic::write_atomic_with;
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
    /// A symmetric tensor of a plane problem per entity as `[xx, yy, zz, xy]` (xz = yz = 0),
    /// written with 6 components in VTK's order XX, YY, ZZ, XY, YZ, XZ.
    PlaneTensor(&'a [[f64; 4]]),
    /// An index per entity (a mesh number), written as Int64.
    Ids(&'a [u32]),
}

impl FieldData<'_> {
    fn len(&self) -> usize {
        match self {
            FieldData::Scalar(v) => v.len(),
            FieldData::Vector2(v) => v.len(),
            FieldData::Vector3(v) => v.len(),
            FieldData::PlaneTensor(v) => v.len(),
            FieldData::Ids(v) => v.len(),
        }
    }

    fn ncomp(&self) -> usize {
        match self {
            FieldData::Scalar(_) | FieldData::Ids(_) => 1,
            FieldData::Vector2(_) | FieldData::Vector3(_) => 3,
            FieldData::PlaneTensor(_) => 6,
        }
    }

    /// Index of the first entity with a non-finite component.
    fn first_non_finite(&self) -> Option<usize> {
        match self {
            FieldData::Scalar(v) => v.iter().position(|x| !x.is_finite()),
            FieldData::Vector2(v) => v.iter().position(|x| x.iter().any(|c| !c.is_finite())),
            FieldData::Vector3(v) => v.iter().position(|x| x.iter().any(|c| !c.is_finite())),
            FieldData::PlaneTensor(v) => v.iter().position(|x| x.iter().any(|c| !c.is_finite())),
            FieldData::Ids(_) => None,
        }
    }

    /// The VTK type of the values.
    fn vtk_type(&self) -> &'static str {
        match self {
            FieldData::Ids(_) => "Int64",
            _ => "Float64",
        }
    }

    /// Streams the little-endian values (2D vectors padded with z = 0, tensors as XX, YY, ZZ, XY,
    /// 0, 0, indices as Int64) into `w`: `len() * ncomp() * 8` bytes.
    fn write_bytes(&self, w: &mut dyn Write) -> io::Result<()> {
        let le = |x: f64| x.to_le_bytes();
        match self {
            FieldData::Scalar(v) => write_le(w, v.iter().copied(), le),
            FieldData::Vector2(v) => write_le(w, v.iter().flat_map(|x| [x[0], x[1], 0.0]), le),
            FieldData::Vector3(v) => write_le(w, v.iter().flatten().copied(), le),
            FieldData::PlaneTensor(v) => write_le(
                w,
                v.iter().flat_map(|t| [t[0], t[1], t[2], t[3], 0.0, 0.0]),
                le,
            ),
            FieldData::Ids(v) => write_le(w, v.iter().map(|&i| i64::from(i)), i64::to_le_bytes),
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
    /// The point indices of all cells, cell after cell.
    fn node_ids(&self) -> Box<dyn Iterator<Item = u32> + '_> {
        match self {
            CellsRef::Triangles(c) => Box::new(c.iter().flatten().copied()),
            CellsRef::Lines(c) => Box::new(c.iter().flatten().copied()),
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

/// What one array of the appended block holds.
enum Payload<'a> {
    Field(FieldData<'a>),
    Connectivity(CellsRef<'a>),
    Offsets(CellsRef<'a>),
    Types(CellsRef<'a>),
}

/// One `<DataArray>` of the file: its XML attributes and where its bytes come from.
struct Array<'a> {
    ty: &'static str,
    name: &'a str,
    ncomp: usize,
    payload: Payload<'a>,
}

impl Array<'_> {
    /// The attributes every tag of the array has, in a .vtu (`DataArray`) or a .pvtu
    /// (`PDataArray`).
    fn attributes(&self) -> String {
        format!(
            "type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\"",
            self.ty,
            xml_escape(self.name),
            self.ncomp
        )
    }

    fn nbytes(&self) -> usize {
        match &self.payload {
            Payload::Field(f) => f.len() * f.ncomp() * 8,
            Payload::Connectivity(c) => c.len() * c.nodes_per_cell() * 8,
            Payload::Offsets(c) => c.len() * 8,
            Payload::Types(c) => c.len(),
        }
    }

    fn write_bytes(&self, w: &mut dyn Write) -> io::Result<()> {
        let i64le = i64::to_le_bytes;
        match &self.payload {
            Payload::Field(f) => f.write_bytes(w),
            Payload::Connectivity(c) => write_le(w, c.node_ids().map(i64::from), i64le),
            Payload::Offsets(c) => {
                let k = c.nodes_per_cell() as i64;
                write_le(w, (1..=c.len() as i64).map(|i| i * k), i64le)
            }
            Payload::Types(c) => write_le(w, (0..c.len()).map(|_| c.vtk_type()), |t| [t]),
        }
    }

    /// Writes the array's bytes into the appended block: the UInt64 byte count, then the data.
    fn write_appended(&self, w: &mut dyn Write) -> io::Result<()> {
        let nbytes = self.nbytes();
        w.write_all(&(nbytes as u64).to_le_bytes())?;
        let mut counted = Counted { inner: w, n: 0 };
        self.write_bytes(&mut counted)?;
        if counted.n != nbytes {
            return Err(invalid_input(format!(
                "DataArray '{}': {} bytes written, {nbytes} announced",
                self.name, counted.n
            )));
        }
        Ok(())
    }
}

fn field_arrays<'a>(fields: &[(&'a str, FieldData<'a>)]) -> Vec<Array<'a>> {
    fields
        .iter()
        .map(|&(name, f)| Array {
            ty: f.vtk_type(),
            name,
            ncomp: f.ncomp(),
            payload: Payload::Field(f),
        })
        .collect()
}

/// The `Points` array of `points` (three components, z = 0).
fn points_array<'a>(points: &'a [[f64; 2]]) -> Array<'a> {
    Array {
        ty: "Float64",
        name: "Points",
        ncomp: 3,
        payload: Payload::Field(FieldData::Vector2(points)),
    }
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
    if let Some((pos, i)) = piece
        .cells
        .node_ids()
        .enumerate()
        .find(|&(_, i)| i as usize >= np)
    {
        let k = piece.cells.nodes_per_cell();
        return Err(invalid_input(format!(
            "cell {} refers to point {i} but there are {np} points",
            pos / k
        )));
    }
    check_fields("point", &piece.point_data, np)?;
    check_fields("cell", &piece.cell_data, piece.cells.len())?;
    Ok(())
}

/// The attributes that mark a section's active scalars, vectors and tensors.
fn active_attributes(fields: &[(&str, FieldData)]) -> String {
    let first =
        |pred: fn(&FieldData) -> bool| fields.iter().find(|(_, f)| pred(f)).map(|(n, _)| *n);
    let mut out = String::new();
    for (key, name) in [
        ("Scalars", first(|f| matches!(f, FieldData::Scalar(_)))),
        (
            "Vectors",
            first(|f| matches!(f, FieldData::Vector2(_) | FieldData::Vector3(_))),
        ),
        ("Tensors", first(|f| matches!(f, FieldData::PlaneTensor(_)))),
    ] {
        if let Some(n) = name {
            out.push_str(&format!(" {key}=\"{}\"", xml_escape(n)));
        }
    }
    out
}

/// Writes the `<DataArray>` tags of `arrays`, advancing `offset` through the appended block.
fn write_tags(w: &mut dyn Write, arrays: &[Array], offset: &mut usize) -> io::Result<()> {
    for a in arrays {
        writeln!(
            w,
            "        <DataArray {} format=\"appended\" offset=\"{offset}\"/>",
            a.attributes()
        )?;
        *offset += 8 + a.nbytes();
    }
    Ok(())
}

/// Writes the piece as a complete .vtu document into `w` (no validation; see [`validate`]).
pub fn write_vtu_to(w: &mut dyn Write, piece: &VtuPiece) -> io::Result<()> {
    let np = piece.points.len();
    let nc = piece.cells.len();
    let point_data = field_arrays(&piece.point_data);
    let cell_data = field_arrays(&piece.cell_data);
    let points = [points_array(piece.points)];
    let cells = [
        Array {
            ty: "Int64",
            name: "connectivity",
            ncomp: 1,
            payload: Payload::Connectivity(piece.cells),
        },
        Array {
            ty: "Int64",
            name: "offsets",
            ncomp: 1,
            payload: Payload::Offsets(piece.cells),
        },
        Array {
            ty: "UInt8",
            name: "types",
            ncomp: 1,
            payload: Payload::Types(piece.cells),
        },
    ];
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
    let mut offset = 0;
    for (tag, attrs, arrays) in [
        (
            "PointData",
            active_attributes(&piece.point_data),
            &point_data[..],
        ),
        (
            "CellData",
            active_attributes(&piece.cell_data),
            &cell_data[..],
        ),
        ("Points", String::new(), &points[..]),
        ("Cells", String::new(), &cells[..]),
    ] {
        writeln!(w, "      <{tag}{attrs}>")?;
        write_tags(w, arrays, &mut offset)?;
        writeln!(w, "      </{tag}>")?;
    }
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    write!(w, "  <AppendedData encoding=\"raw\">\n   _")?;
    for a in point_data
        .iter()
        .chain(&cell_data)
        .chain(&points)
        .chain(&cells)
    {
        a.write_appended(w)?;
    }
    writeln!(w, "\n  </AppendedData>")?;
    writeln!(w, "</VTKFile>")
}

/// Writes the .pvtu index of a grid split into pieces: `sources` are the pieces' files relative to
/// the .pvtu, `template` one of them (every piece has the same arrays).
pub fn write_pvtu(path: &Path, template: &VtuPiece, sources: &[String]) -> io::Result<()> {
    let tags = |w: &mut dyn Write, arrays: &[Array]| -> io::Result<()> {
        for a in arrays {
            writeln!(w, "      <PDataArray {}/>", a.attributes())?;
        }
        Ok(())
    };
    write_atomic_with(path, |w| {
        writeln!(w, "<?xml version=\"1.0\"?>")?;
        writeln!(
            w,
            "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
        )?;
        writeln!(w, "  <PUnstructuredGrid GhostLevel=\"0\">")?;
        for (tag, fields) in [
            ("PPointData", &template.point_data),
            ("PCellData", &template.cell_data),
        ] {
            writeln!(w, "    <{tag}{}>", active_attributes(fields))?;
            tags(w, &field_arrays(fields))?;
            writeln!(w, "    </{tag}>")?;
        }
        writeln!(w, "    <PPoints>")?;
        tags(w, &[points_array(&[])])?;
        writeln!(w, "    </PPoints>")?;
        for s in sources {
            writeln!(w, "    <Piece Source=\"{}\"/>", xml_escape(s))?;
        }
        writeln!(w, "  </PUnstructuredGrid>")?;
        writeln!(w, "</VTKFile>")
    })
}

/// Validates the piece and writes it to `path` atomically.
pub fn write_vtu(path: &Path, piece: &VtuPiece) -> io::Result<()> {
    validate(piece)?;
    write_atomic_with(path, |w| write_vtu_to(w, piece))
}

/// One array read back from a .vtu file in the layout [`write_vtu`] writes.
#[derive(Debug, Clone, PartialEq)]
pub struct VtuArray {
    /// The section it is in: `PointData`, `CellData`, `Points` or `Cells`.
    pub section: String,
    /// The `Name` attribute.
    pub name: String,
    /// The `type` attribute (`Float64`, `Int64`, `UInt8`).
    pub ty: String,
    /// The `NumberOfComponents` attribute.
    pub ncomp: usize,
    /// The raw little-endian bytes (without the byte-count header).
    pub bytes: Vec<u8>,
}

impl VtuArray {
    /// The values of a Float64 array.
    pub fn f64s(&self) -> Vec<f64> {
        let le = |c: &[u8]| f64::from_le_bytes(c.try_into().expect("8 bytes"));
        self.bytes.chunks_exact(8).map(le).collect()
    }

    /// The values of an Int64 array.
    pub fn i64s(&self) -> Vec<i64> {
        let le = |c: &[u8]| i64::from_le_bytes(c.try_into().expect("8 bytes"));
        self.bytes.chunks_exact(8).map(le).collect()
    }
}

fn attribute(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = tag[i..].find('"')? + i;
    Some(tag[i..j].to_string())
}

/// Reads every `<DataArray>` of a .vtu file written by [`write_vtu`] (appended raw data with
/// UInt64 byte counts), in file order. For checks and tests; not a general VTK reader.
pub fn read_vtu_arrays(path: &Path) -> io::Result<Vec<VtuArray>> {
    let bytes = std::fs::read(path)?;
    let bad = |what: &str| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{}: {what}", path.display()),
        )
    };
    let tag = b"<AppendedData encoding=\"raw\">";
    let start = bytes
        .windows(tag.len())
        .position(|w| w == tag)
        .ok_or_else(|| bad("no <AppendedData encoding=\"raw\"> block"))?;
    let marker = bytes[start..]
        .iter()
        .position(|&b| b == b'_')
        .ok_or_else(|| bad("no '_' opening the appended data"))?;
    let base = start + marker + 1;
    let xml = std::str::from_utf8(&bytes[..start]).map_err(|_| bad("XML header is not UTF-8"))?;
    let mut out = Vec::new();
    let mut section = String::new();
    for t in xml.split('<') {
        for s in ["PointData", "CellData", "Points", "Cells"] {
            if t.starts_with(s) && t[s.len()..].starts_with([' ', '>']) {
                section = s.to_string();
            }
        }
        let Some(t) = t.strip_prefix("DataArray") else {
            continue;
        };
        let t = &t[..t.find('>').ok_or_else(|| bad("unterminated <DataArray"))?];
        let get = |k: &str| attribute(t, k).ok_or_else(|| bad(&format!("DataArray without {k}")));
        let name = get("Name")?;
        let offset: usize = get("offset")?
            .parse()
            .map_err(|_| bad(&format!("offset of '{name}'")))?;
        let ncomp = get("NumberOfComponents")?
            .parse()
            .map_err(|_| bad(&format!("NumberOfComponents of '{name}'")))?;
        let at = base + offset;
        let head = bytes
            .get(at..at + 8)
            .ok_or_else(|| bad(&format!("'{name}' starts past the end")))?;
        let n = u64::from_le_bytes(head.try_into().expect("8 bytes")) as usize;
        let data = bytes
            .get(at + 8..at + 8 + n)
            .ok_or_else(|| bad(&format!("'{name}' ends past the end")))?;
        out.push(VtuArray {
            section: section.clone(),
            name,
            ty: get("type")?,
            ncomp,
            bytes: data.to_vec(),
        });
    }
    Ok(out)
}
