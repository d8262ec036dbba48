//! The particle list as CSV: header `id,x,y,diameter`, one row per disc in deposition order,
//! lengths in the unit of `d_max`, floats in Rust's `{}` f64 form (the shortest text that reads
//! back to the same bits), so a written file reads back bit-exactly. Supports are not stored.

use std::fmt::Write as _;
use std::path::Path;

use super::{atomic, OutputError};
use crate::geometry::Particle;

/// The header line.
pub const HEADER: &str = "id,x,y,diameter";

/// The CSV text of `particles`, header included, one `\n`-terminated line per disc.
pub fn to_csv(particles: &[Particle]) -> String {
    let mut s = String::with_capacity(HEADER.len() + 1 + particles.len() * 64);
    s.push_str(HEADER);
    s.push('\n');
    for p in particles {
        // Writing to a String cannot fail.
        let _ = writeln!(s, "{},{},{},{}", p.id, p.x, p.y, p.diameter);
    }
    s
}

/// Write `particles` to `path` atomically.
pub fn write(path: &Path, particles: &[Particle]) -> Result<(), OutputError> {
    atomic::write_file(path, to_csv(particles).as_bytes())
}

/// Parse CSV text written by [`to_csv`]; `path` only names the source in errors. The discs
/// come back with no supports (`[None, None]`), since the CSV does not hold them.
pub fn parse(text: &str, path: &Path) -> Result<Vec<Particle>, OutputError> {
    let bad = |line: usize, message: String| OutputError::Format {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h.trim_end() == HEADER => {}
        other => {
            return Err(bad(
                1,
                format!(
                    "expected header `{HEADER}`, found `{}`",
                    other.unwrap_or("")
                ),
            ))
        }
    }
    let mut out = Vec::new();
    for (k, line) in lines.enumerate() {
        let n = k + 2;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.trim_end().split(',').collect();
        if fields.len() != 4 {
            return Err(bad(n, format!("expected 4 fields, found {}", fields.len())));
        }
        let id = fields[0]
            .parse::<u32>()
            .map_err(|e| bad(n, format!("id `{}`: {e}", fields[0])))?;
        let mut v = [0.0; 3];
        for (slot, (text, name)) in v
            .iter_mut()
            .zip(fields[1..].iter().zip(["x", "y", "diameter"]))
        {
            *slot = text
                .parse::<f64>()
                .map_err(|e| bad(n, format!("{name} `{text}`: {e}")))?;
        }
        out.push(Particle {
            id,
            x: v[0],
            y: v[1],
            diameter: v[2],
            supports: [None, None],
        });
    }
    Ok(out)
}

/// Read a file written by [`write()`].
pub fn read(path: &Path) -> Result<Vec<Particle>, OutputError> {
    let text = std::fs::read_to_string(path).map_err(|source| OutputError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn particle(id: u32, x: f64, y: f64, diameter: f64) -> Particle {
        Particle {
            id,
            x,
            y,
            diameter,
            supports: [None, None],
        }
    }

    #[test]
    fn exact_text() {
        let ps = [
            particle(0, 0.5, 0.1, 0.2),
            particle(1, 1e-300, 12345.678, 1.0),
        ];
        let s = to_csv(&ps);
        assert!(s.starts_with("id,x,y,diameter\n0,0.5,0.1,0.2\n1,"));
        assert_eq!(s.lines().count(), 3);
    }

    #[test]
    fn file_round_trip_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("particles.csv");
        let ps = vec![particle(0, 0.1 + 0.2, 1.0 / 3.0, 0.015_228_426_395_939_087)];
        write(&path, &ps).unwrap();
        assert_eq!(read(&path).unwrap(), ps);
        let e = parse("id,x,y\n", &path).unwrap_err();
        assert!(e.to_string().contains(":1:"), "{e}");
        let e = parse("id,x,y,diameter\n0,1,2\n", &path).unwrap_err();
        assert!(e.to_string().contains(":2: expected 4 fields"), "{e}");
        let e = parse("id,x,y,diameter\n0,1,zz,1\n", &path).unwrap_err();
        assert!(e.to_string().contains("y `zz`"), "{e}");
    }

    /// Any f64 but NaN (whose payload `{}` does not keep), including ±0, subnormals and ±inf.
    fn num() -> impl Strategy<Value = f64> {
        any::<f64>().prop_filter("not NaN", |v| !v.is_nan())
    }

    proptest! {
        #[test]
        fn round_trip_is_bit_exact(
            rows in proptest::collection::vec((any::<u32>(), num(), num(), num()), 0..50)
        ) {
            let ps: Vec<Particle> = rows.iter().map(|&(i, x, y, d)| particle(i, x, y, d)).collect();
            let back = parse(&to_csv(&ps), Path::new("mem")).unwrap();
            prop_assert_eq!(back.len(), ps.len());
            for (a, b) in ps.iter().zip(&back) {
                prop_assert_eq!(a.id, b.id);
                prop_assert_eq!(a.x.to_bits(), b.x.to_bits());
                prop_assert_eq!(a.y.to_bits(), b.y.to_bits());
                prop_assert_eq!(a.diameter.to_bits(), b.diameter.to_bits());
            }
        }
    }
}
