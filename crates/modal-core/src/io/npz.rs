//! NPZ, the project's own binary format: a zip archive of `.npy` arrays, as
//! written by `numpy.savez` (stored) or `numpy.savez_compressed` (deflate).
//!
//! | array | dtype | shape | unit / meaning |
//! |---|---|---|---|
//! | `node_ids` | integer (`<i8` written) | (n_nodes,) | user node ids, >= 0 |
//! | `coords` (optional) | float (`<f8`) | (n_nodes, 3) | node coordinates (m) |
//! | `freqs_hz` | float | (n_modes,) | natural frequencies (Hz) |
//! | `damping` | float | (n_modes,) or (1,) | modal damping ratios |
//! | `dofs` | unicode `<U2` (also any `<Un`, `>Un` or bytes `\|Sn`) | (n_dofs,) | `"x" "y" "z" "rx" "ry" "rz"` |
//! | `shapes` | float | (n_nodes, n_dofs, n_modes) | mass-normalised shapes (1/sqrt(kg)) |
//! | `mode_numbers` (optional) | integer | (n_modes,) | 1-based mode numbers |
//!
//! The DOF labels are a fixed-width unicode array, which `np.savez` writes
//! and `np.load(..., allow_pickle=False)` reads without pickle:
//! `np.array(["x", "y", "rz"])` is `<U2`. Object arrays (pickles) are
//! rejected. Integer arrays may be `i1`..`i8` or `u1`..`u8`, float arrays
//! `f4` or `f8`, either byte order; C or Fortran order. Shapes in an NPZ are
//! mass-normalised by definition ([`MassNormalisation::Stated`](super::MassNormalisation::Stated)).
//!
//! ```python
//! np.savez("model.npz", node_ids=np.array([1, 2]), coords=xyz,
//!          freqs_hz=f, damping=z, dofs=np.array(["x", "y", "z"]),
//!          shapes=phi, mode_numbers=np.arange(1, len(f) + 1))
//! ```

use std::io::{Read, Seek, Write};

use super::assemble::{assemble, Post};
use super::{Format, IoError, ReadReport};
use crate::model::{Dof, ModalData, ModalModel};

fn aerr(array: &str, expected: impl Into<String>, found: impl Into<String>) -> IoError {
    IoError::Array {
        array: array.to_string(),
        expected: expected.into(),
        found: found.into(),
    }
}

/// Element type of an `.npy` array.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Float,
    Int,
    Uint,
    /// UTF-32 code units per element.
    Unicode,
    /// Bytes per element.
    Bytes,
}

/// A parsed `.npy` file.
struct Npy {
    kind: Kind,
    little: bool,
    size: usize,
    shape: Vec<usize>,
    fortran: bool,
    data: Vec<u8>,
}

/// Reads the `.npy` header of array `name` from `r`: the header text.
fn read_header(name: &str, r: &mut impl Read) -> Result<String, IoError> {
    let bad = |e: std::io::Error| aerr(name, "a complete .npy header", e.to_string());
    let mut pre = [0u8; 8];
    r.read_exact(&mut pre).map_err(bad)?;
    if &pre[..6] != b"\x93NUMPY" {
        return Err(aerr(name, "an .npy file (magic \\x93NUMPY)", "other bytes"));
    }
    let hlen = match pre[6] {
        1 => {
            let mut l = [0u8; 2];
            r.read_exact(&mut l).map_err(bad)?;
            u16::from_le_bytes(l) as u64
        }
        2 | 3 => {
            let mut l = [0u8; 4];
            r.read_exact(&mut l).map_err(bad)?;
            u32::from_le_bytes(l) as u64
        }
        v => return Err(aerr(name, ".npy format version 1, 2 or 3", format!("version {v}"))),
    };
    if hlen > MAX_HEADER {
        return Err(aerr(
            name,
            format!("a .npy header of at most {MAX_HEADER} bytes"),
            format!("{hlen} bytes"),
        ));
    }
    let mut header = Vec::with_capacity(hlen as usize);
    r.take(hlen).read_to_end(&mut header).map_err(bad)?;
    if header.len() as u64 != hlen {
        return Err(aerr(name, "a complete .npy header", "a truncated file"));
    }
    String::from_utf8(header).map_err(|_| aerr(name, "an ASCII .npy header", "non-ASCII bytes"))
}

/// Reads array `name` from `r` (an `.npy` stream): the header first, then
/// exactly the data bytes its shape and dtype imply, refused before any of
/// them is read when that is more than [`MAX_ENTRY`].
fn read_npy(name: &str, r: &mut impl Read) -> Result<Npy, IoError> {
    let header = read_header(name, r)?;
    let header = header.as_str();
    let descr =
        dict_str(header, "descr").ok_or_else(|| aerr(name, "a header with 'descr': '<type>'", header.trim()))?;
    let fortran = match dict_raw(header, "fortran_order").map(|s| s.trim_start()) {
        Some(s) if s.starts_with("True") => true,
        Some(s) if s.starts_with("False") => false,
        _ => return Err(aerr(name, "a header with 'fortran_order': True/False", header.trim())),
    };
    let shape = dict_raw(header, "shape")
        .and_then(parse_shape)
        .ok_or_else(|| aerr(name, "a header with 'shape': (n, ...)", header.trim()))?;
    let d = descr.as_bytes();
    if d.len() < 3 {
        return Err(aerr(name, "a dtype such as '<f8'", descr));
    }
    let little = match d[0] {
        b'<' | b'|' | b'=' => true,
        b'>' => false,
        _ => return Err(aerr(name, "a dtype with byte order '<', '>' or '|'", descr)),
    };
    let kind = match d[1] {
        b'f' => Kind::Float,
        b'i' => Kind::Int,
        b'u' => Kind::Uint,
        b'U' => Kind::Unicode,
        b'S' | b'a' => Kind::Bytes,
        _ => return Err(aerr(name, "a numeric or string dtype (no objects, no pickle)", descr)),
    };
    let size: usize = descr[2..].parse().map_err(|_| aerr(name, "a dtype size", descr))?;
    let ok = match kind {
        Kind::Float => size == 4 || size == 8,
        Kind::Int | Kind::Uint => matches!(size, 1 | 2 | 4 | 8),
        Kind::Unicode | Kind::Bytes => (1..=64).contains(&size),
    };
    if !ok {
        return Err(aerr(
            name,
            "f4/f8, i1..i8, u1..u8 or a string of 1 to 64 characters",
            descr,
        ));
    }
    let item = if kind == Kind::Unicode { 4 * size } else { size };
    let count = shape.iter().try_fold(1u64, |a, &s| a.checked_mul(s as u64));
    let nbytes = count
        .and_then(|c| c.checked_mul(item as u64))
        .filter(|&n| n <= MAX_ENTRY);
    let Some(nbytes) = nbytes else {
        return Err(aerr(
            name,
            format!("at most {MAX_ENTRY} bytes (1 GiB) of data per array"),
            format!(
                "shape {shape:?} of {item}-byte items: {} bytes",
                count
                    .and_then(|c| c.checked_mul(item as u64))
                    .map_or("more than 2^64".into(), |n| n.to_string())
            ),
        ));
    };
    // Grown as the bytes come: a header may claim more than the entry holds.
    let mut data = Vec::with_capacity(nbytes.min(1 << 24) as usize);
    r.take(nbytes + 1)
        .read_to_end(&mut data)
        .map_err(|e| aerr(name, "a readable zip entry", e.to_string()))?;
    if data.len() as u64 != nbytes {
        return Err(aerr(
            name,
            format!("{nbytes} bytes of data for shape {shape:?}"),
            if (data.len() as u64) > nbytes {
                "more".to_string()
            } else {
                format!("{} bytes", data.len())
            },
        ));
    }
    Ok(Npy {
        kind,
        little,
        size,
        shape,
        fortran,
        data,
    })
}

/// The text after `'key':` in a Python dict literal.
fn dict_raw<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let pat1 = format!("'{key}':");
    let pat2 = format!("\"{key}\":");
    let i = header
        .find(&pat1)
        .map(|i| i + pat1.len())
        .or_else(|| header.find(&pat2).map(|i| i + pat2.len()))?;
    Some(&header[i..])
}

/// A quoted string value of a dict literal.
fn dict_str<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let raw = dict_raw(header, key)?.trim_start();
    let q = raw.chars().next().filter(|&c| c == '\'' || c == '"')?;
    let rest = &raw[1..];
    Some(&rest[..rest.find(q)?])
}

/// `(3, 4)`, `(5,)`, `()`.
fn parse_shape(raw: &str) -> Option<Vec<usize>> {
    let raw = raw.trim_start().strip_prefix('(')?;
    let inner = &raw[..raw.find(')')?];
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().ok())
        .collect()
}

impl Npy {
    fn count(&self) -> usize {
        self.shape.iter().product()
    }

    fn item(&self) -> usize {
        if self.kind == Kind::Unicode {
            4 * self.size
        } else {
            self.size
        }
    }

    fn bytes_of(&self, i: usize) -> &[u8] {
        let w = self.item();
        &self.data[i * w..(i + 1) * w]
    }

    fn word(&self, i: usize) -> u64 {
        let b = self.bytes_of(i);
        let mut buf = [0u8; 8];
        if self.little {
            buf[..b.len()].copy_from_slice(b);
            u64::from_le_bytes(buf)
        } else {
            buf[8 - b.len()..].copy_from_slice(b);
            u64::from_be_bytes(buf)
        }
    }

    /// Values in C order as f64.
    fn floats(&self, name: &str) -> Result<Vec<f64>, IoError> {
        let v: Vec<f64> = match self.kind {
            Kind::Float if self.size == 8 => (0..self.count()).map(|i| f64::from_bits(self.word(i))).collect(),
            Kind::Float => (0..self.count())
                .map(|i| f32::from_bits(self.word(i) as u32) as f64)
                .collect(),
            Kind::Int | Kind::Uint => self.ints(name)?.into_iter().map(|x| x as f64).collect(),
            _ => return Err(aerr(name, "a numeric array", "strings")),
        };
        Ok(self.c_order(v))
    }

    /// Values in C order as i128 (holds every i64 and u64).
    fn ints(&self, name: &str) -> Result<Vec<i128>, IoError> {
        let bits = 8 * self.size as u32;
        let v = match self.kind {
            Kind::Int => (0..self.count())
                .map(|i| {
                    let w = self.word(i);
                    // Sign-extend from `bits`.
                    ((w << (64 - bits)) as i64 >> (64 - bits)) as i128
                })
                .collect(),
            Kind::Uint => (0..self.count()).map(|i| self.word(i) as i128).collect(),
            _ => return Err(aerr(name, "an integer array", format!("{:?}", self.kind))),
        };
        Ok(self.c_order(v))
    }

    fn strings(&self, name: &str) -> Result<Vec<String>, IoError> {
        let v = match self.kind {
            Kind::Unicode => (0..self.count())
                .map(|i| {
                    self.bytes_of(i)
                        .chunks_exact(4)
                        .map(|c| {
                            if self.little {
                                u32::from_le_bytes([c[0], c[1], c[2], c[3]])
                            } else {
                                u32::from_be_bytes([c[0], c[1], c[2], c[3]])
                            }
                        })
                        .take_while(|&u| u != 0)
                        .map(|u| char::from_u32(u).unwrap_or('\u{fffd}'))
                        .collect()
                })
                .collect(),
            Kind::Bytes => (0..self.count())
                .map(|i| {
                    self.bytes_of(i)
                        .iter()
                        .take_while(|&&b| b != 0)
                        .map(|&b| b as char)
                        .collect()
                })
                .collect(),
            _ => return Err(aerr(name, "a string array ('<U2')", format!("{:?}", self.kind))),
        };
        Ok(v)
    }

    /// Reorders Fortran-order data to C order.
    fn c_order<T: Copy>(&self, v: Vec<T>) -> Vec<T> {
        if !self.fortran || self.shape.len() < 2 {
            return v;
        }
        let nd = self.shape.len();
        let mut out = Vec::with_capacity(v.len());
        let mut idx = vec![0usize; nd];
        for _ in 0..v.len() {
            // Fortran offset of the C-order index `idx`.
            let mut off = 0;
            let mut stride = 1;
            for (d, &i) in idx.iter().enumerate() {
                off += i * stride;
                stride *= self.shape[d];
            }
            out.push(v[off]);
            for d in (0..nd).rev() {
                idx[d] += 1;
                if idx[d] < self.shape[d] {
                    break;
                }
                idx[d] = 0;
            }
        }
        out
    }

    fn expect_shape(&self, name: &str, shape: &[usize]) -> Result<(), IoError> {
        if self.shape != shape {
            return Err(aerr(name, format!("shape {shape:?}"), format!("{:?}", self.shape)));
        }
        Ok(())
    }
}

/// Largest data of one `.npy` entry (bytes, 1 GiB: 134 million f8 values,
/// e.g. 220 000 nodes x 6 DOFs x 100 modes): a larger shape is refused
/// from its header, before anything is inflated (a guard against zip bombs).
pub const MAX_ENTRY: u64 = 1 << 30;

/// Largest `.npy` header (bytes).
const MAX_HEADER: u64 = 1 << 16;

/// The array `name` (entry `name.npy`), `None` if the archive has no such entry.
fn entry<R: Read + Seek>(zip: &mut zip::ZipArchive<R>, name: &str) -> Result<Option<Npy>, IoError> {
    let file = format!("{name}.npy");
    let mut f = match zip.by_name(&file) {
        Ok(f) => f,
        Err(zip::result::ZipError::FileNotFound) => return Ok(None),
        Err(e) => return Err(aerr(name, "a readable zip entry", e.to_string())),
    };
    read_npy(name, &mut f).map(Some)
}

/// Reads an NPZ model (see the [module docs](self)).
pub fn read_npz<R: Read + Seek>(reader: R) -> Result<(ModalModel, ReadReport), IoError> {
    let mut zip = zip::ZipArchive::new(reader).map_err(|e| aerr("(archive)", "a zip archive", e.to_string()))?;
    let get = |zip: &mut zip::ZipArchive<R>, name: &str| {
        entry(zip, name)?.ok_or_else(|| aerr(name, format!("an entry {name}.npy"), "none"))
    };
    let ids = get(&mut zip, "node_ids")?;
    let freqs = get(&mut zip, "freqs_hz")?;
    let damping = get(&mut zip, "damping")?;
    let dofs = get(&mut zip, "dofs")?;
    let shapes = get(&mut zip, "shapes")?;
    let coords = entry(&mut zip, "coords")?;
    let numbers = entry(&mut zip, "mode_numbers")?;
    let mut report = ReadReport::new(Format::Npz);

    if ids.shape.len() != 1 {
        return Err(aerr("node_ids", "a 1-D array", format!("shape {:?}", ids.shape)));
    }
    let n = ids.shape[0];
    let node_ids = ids
        .ints("node_ids")?
        .into_iter()
        .map(|v| u64::try_from(v).map_err(|_| aerr("node_ids", "node ids >= 0", v.to_string())))
        .collect::<Result<Vec<u64>, _>>()?;
    if freqs.shape.len() != 1 {
        return Err(aerr("freqs_hz", "a 1-D array", format!("shape {:?}", freqs.shape)));
    }
    let m = freqs.shape[0];
    if damping.shape.len() != 1 {
        return Err(aerr("damping", "a 1-D array", format!("shape {:?}", damping.shape)));
    }
    if dofs.shape.len() != 1 {
        return Err(aerr("dofs", "a 1-D array", format!("shape {:?}", dofs.shape)));
    }
    let dof_labels = dofs
        .strings("dofs")?
        .iter()
        .map(|s| {
            s.parse::<Dof>()
                .map_err(|_| aerr("dofs", "labels x y z rx ry rz", s.as_str()))
        })
        .collect::<Result<Vec<Dof>, _>>()?;
    shapes.expect_shape("shapes", &[n, dof_labels.len(), m])?;
    let coordinates = match coords {
        Some(c) => {
            c.expect_shape("coords", &[n, 3])?;
            Some(
                c.floats("coords")?
                    .chunks_exact(3)
                    .map(|p| [p[0], p[1], p[2]])
                    .collect(),
            )
        }
        None => {
            report
                .notes
                .push("no coords array: model without coordinates".to_string());
            None
        }
    };
    let mode_numbers = match numbers {
        Some(a) => {
            a.expect_shape("mode_numbers", &[m])?;
            Some(
                a.ints("mode_numbers")?
                    .into_iter()
                    .map(|v| {
                        u32::try_from(v).map_err(|_| aerr("mode_numbers", "mode numbers in 0..2^32", v.to_string()))
                    })
                    .collect::<Result<Vec<u32>, _>>()?,
            )
        }
        None => {
            report
                .notes
                .push("no mode_numbers array: modes numbered 1, 2, ...".to_string());
            None
        }
    };
    let data = ModalData {
        frequencies_hz: freqs.floats("freqs_hz")?,
        damping: damping.floats("damping")?,
        node_ids,
        dofs: dof_labels,
        shapes: shapes.floats("shapes")?,
        coordinates,
        mode_numbers,
    };
    assemble(data, Post::default(), report)
}

/// One `.npy` file: version 1.0 header padded to a multiple of 64 bytes;
/// `descr` is the numpy dtype string (`"<f8"`, `"<U4"`), `shape` the C-order
/// shape and `data` the little-endian element bytes.
pub fn npy_bytes(descr: &str, shape: &[usize], data: &[u8]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
    let shape_txt = if shape.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_txt}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    out
}

/// Little-endian bytes of `v`, the data of a `"<f8"` array.
pub fn f64_bytes(v: impl IntoIterator<Item = f64>) -> Vec<u8> {
    v.into_iter().flat_map(f64::to_le_bytes).collect()
}

/// Writes the model as NPZ (stored, uncompressed; see the [module docs](self)).
pub fn write_npz<W: Write + Seek>(model: &ModalModel, writer: W) -> Result<(), IoError> {
    let n = model.n_nodes();
    let m = model.n_modes();
    let mut entries: Vec<(&str, Vec<u8>)> = vec![
        (
            "node_ids",
            npy_bytes(
                "<i8",
                &[n],
                &model
                    .node_ids()
                    .iter()
                    .flat_map(|&v| (v as i64).to_le_bytes())
                    .collect::<Vec<u8>>(),
            ),
        ),
        ("freqs_hz", npy_bytes("<f8", &[m], &f64_bytes(model.frequencies_hz()))),
        (
            "damping",
            npy_bytes("<f8", &[m], &f64_bytes(model.damping().iter().copied())),
        ),
        (
            "dofs",
            npy_bytes(
                "<U2",
                &[model.dofs().len()],
                &model
                    .dofs()
                    .iter()
                    .flat_map(|d| {
                        let mut c: Vec<u32> = d.as_str().chars().map(u32::from).collect();
                        c.resize(2, 0);
                        c.into_iter().flat_map(u32::to_le_bytes)
                    })
                    .collect::<Vec<u8>>(),
            ),
        ),
        (
            "shapes",
            npy_bytes(
                "<f8",
                &[n, model.dofs().len(), m],
                &f64_bytes(model.shapes().iter().copied()),
            ),
        ),
        (
            "mode_numbers",
            npy_bytes(
                "<i8",
                &[m],
                &model
                    .mode_numbers()
                    .iter()
                    .flat_map(|&v| (v as i64).to_le_bytes())
                    .collect::<Vec<u8>>(),
            ),
        ),
    ];
    if let Some(c) = model.coordinates() {
        entries.insert(
            1,
            (
                "coords",
                npy_bytes("<f8", &[n, 3], &f64_bytes(c.iter().flatten().copied())),
            ),
        );
    }
    let mut zip = zip::ZipWriter::new(writer);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .large_file(true);
    for (name, bytes) in entries {
        zip.start_file(format!("{name}.npy"), options)
            .map_err(|e| aerr(name, "a writable zip entry", e.to_string()))?;
        zip.write_all(&bytes)?;
    }
    zip.finish()
        .map_err(|e| aerr("(archive)", "a writable zip archive", e.to_string()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`read_npy`] on the bytes of one `.npy` file.
    fn parse_npy(name: &str, bytes: Vec<u8>) -> Result<Npy, IoError> {
        read_npy(name, &mut bytes.as_slice())
    }
    use std::io::Cursor;

    #[test]
    fn headers_parse() {
        let b = npy_bytes("<f8", &[2, 3], &[0u8; 48]);
        assert_eq!(b.len() % 16, 0);
        let a = parse_npy("a", b).unwrap();
        assert_eq!(a.shape, vec![2, 3]);
        assert_eq!(parse_shape("(5,), }"), Some(vec![5]));
        assert_eq!(parse_shape("()"), Some(vec![]));
        assert!(parse_npy("a", npy_bytes("|O8", &[1], &[0u8; 8])).is_err());
        assert!(parse_npy("a", npy_bytes("<f8", &[2], &[0u8; 8])).is_err());
        assert!(parse_npy("a", b"\x93NUMPY\x01\x00\xff\xff".to_vec()).is_err());
    }

    #[test]
    fn fortran_order_and_big_endian_are_read() {
        let mut a = parse_npy(
            "a",
            npy_bytes(
                ">i4",
                &[2, 3],
                &(0..6i32).flat_map(i32::to_be_bytes).collect::<Vec<u8>>(),
            ),
        )
        .unwrap();
        assert_eq!(a.ints("a").unwrap(), vec![0, 1, 2, 3, 4, 5]);
        a.fortran = true;
        assert_eq!(a.ints("a").unwrap(), vec![0, 2, 4, 1, 3, 5]);
        let s = parse_npy("s", npy_bytes("|S2", &[2], b"x\0rz")).unwrap();
        assert_eq!(s.strings("s").unwrap(), vec!["x", "rz"]);
        let i = parse_npy("i", npy_bytes("<i2", &[1], &(-3i16).to_le_bytes())).unwrap();
        assert_eq!(i.ints("i").unwrap(), vec![-3]);
    }

    #[test]
    fn round_trip() {
        let model = ModalModel::new(ModalData {
            frequencies_hz: vec![1.0, 2.5],
            damping: vec![0.01, 0.02],
            node_ids: vec![7, 3],
            dofs: vec![Dof::Y, Dof::Rz],
            shapes: (0..8).map(|v| v as f64 / 3.0).collect(),
            coordinates: Some(vec![[0.0, 1.0, 2.0], [0.5, 0.25, 0.125]]),
            mode_numbers: Some(vec![2, 9]),
        })
        .unwrap();
        let mut buf = Cursor::new(Vec::new());
        write_npz(&model, &mut buf).unwrap();
        let (back, report) = read_npz(Cursor::new(buf.into_inner())).unwrap();
        assert!(report.notes.is_empty());
        assert_eq!(back.shapes(), model.shapes());
        assert_eq!(back.dofs(), model.dofs());
        assert_eq!(back.mode_numbers(), &[2, 9]);
        assert_eq!(back.coordinates(), model.coordinates());
        assert_eq!(back.frequencies_hz(), model.frequencies_hz());
        assert!(read_npz(Cursor::new(b"PK\x03\x04 not really".to_vec())).is_err());
    }
}
