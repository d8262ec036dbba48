//! The sweep's result files, append-only and crash-safe:
//! - `results.csv`: one row per finished deposition ([`header`]): every parameter, the seed,
//!   `N_p`, wall times, every scalar descriptor and `P_k` for k = 0…15 plus `p_16plus`
//!   (fraction with 16 or more contacts); the last column, `error`, is empty for a good row and
//!   otherwise says why the deposition or its descriptors failed (such rows are final: the
//!   same spec fails the same way again). Floats are Rust's shortest round-trip text.
//! - `curves.jsonl`: one JSON object per good row, `{"key", "g_r", "rho_r", "p_theta"}`.
//!
//! Every line is written with one `write` call, then the file is synced, curves first: a killed
//! sweep leaves at most one incomplete last line in each file, which [`ResultsFile::open`]
//! cuts off before appending, and a curves line whose row is missing is rewritten later
//! (readers keep the last line of a key).

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::analysis::{AngleHistogram, PairCorrelation, RadialSolidFraction};
use crate::deposit::{PackSpec, Protocol};
use crate::output::OutputError;
use crate::psd::{PsdParams, Spacing};

/// Number of `P_k` columns: `p_0` … `p_15`, then `p_16plus`.
pub const P_K_COLUMNS: usize = 17;

/// Name of the results table in the output directory.
pub const RESULTS_FILE: &str = "results.csv";

/// Name of the curves file in the output directory.
pub const CURVES_FILE: &str = "curves.jsonl";

/// Columns before the `P_k` columns.
const LEAD: [&str; 27] = [
    "key",
    "protocol",
    "span",
    "a",
    "b",
    "classes",
    "spacing",
    "per_class_min",
    "n_min",
    "n_max",
    "width",
    "seed",
    "n_particles",
    "deposit_s",
    "describe_s",
    "solid_fraction",
    "coordination",
    "anisotropy",
    "anisotropy_half",
    "psi4",
    "psi6",
    "contact_distance_ratio",
    "n_contacts",
    "window_y0",
    "window_y1",
    "c_u_analytic",
    "c_u_sample",
];

/// The header line of `results.csv` (without the newline).
pub fn header() -> String {
    let mut cols: Vec<String> = LEAD.iter().map(|s| s.to_string()).collect();
    cols.extend((0..P_K_COLUMNS - 1).map(|k| format!("p_{k}")));
    cols.push(format!("p_{}plus", P_K_COLUMNS - 1));
    cols.push("error".to_string());
    cols.join(",")
}

/// The unique key of a deposition: every parameter and the seed, as text.
pub fn run_key(s: &PackSpec) -> String {
    let p = &s.psd;
    format!(
        "{}|s={}|a={}|b={}|nc={}|{}|plc={}|nmin={}|nmax={}|w={}|seed={}",
        s.protocol,
        p.span,
        p.a,
        p.b,
        p.classes,
        spacing_name(p.spacing),
        p.per_class_min,
        p.n_min,
        p.n_max,
        s.width,
        s.seed
    )
}

fn spacing_name(s: Spacing) -> &'static str {
    match s {
        Spacing::Linear => "linear",
        Spacing::Geometric => "geometric",
    }
}

/// The scalar descriptors of a good deposition (SPEC §4).
#[derive(Clone, Debug, PartialEq)]
pub struct Scalars {
    /// Solid fraction ρ of the bulk window.
    pub solid_fraction: f64,
    /// Coordination z.
    pub coordination: f64,
    /// Fabric anisotropy a_c over [0, π).
    pub anisotropy: f64,
    /// Half-interval anisotropy (paper Fig. 21).
    pub anisotropy_half: f64,
    /// Bond order ψ4.
    pub psi4: f64,
    /// Bond order ψ6.
    pub psi6: f64,
    /// ℓ/⟨d⟩.
    pub contact_distance_ratio: f64,
    /// Contacts with at least one centre in the window.
    pub n_contacts: u64,
    /// Bulk window `[y0, y1]` in units of d_max.
    pub window: [f64; 2],
    /// Analytic C_u.
    pub c_u_analytic: f64,
    /// Empirical C_u of the drawn diameters (none for a monodisperse sample).
    pub c_u_sample: Option<f64>,
    /// `P_k` for k = 0…15, then the fraction with k ≥ 16.
    pub p_k: [f64; P_K_COLUMNS],
}

/// One row of `results.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The deposition's parameters and seed.
    pub spec: PackSpec,
    /// Discs placed (all of them, unless the engine failed).
    pub n_particles: u64,
    /// Wall time of the deposition in seconds (one thread).
    pub deposit_s: f64,
    /// Wall time of the descriptors in seconds.
    pub describe_s: f64,
    /// The descriptors; `None` when `error` is set.
    pub scalars: Option<Scalars>,
    /// Why the deposition or its descriptors failed (one line).
    pub error: Option<String>,
}

/// The curves of a good deposition, one line of `curves.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curves {
    /// The row's key ([`run_key`]).
    pub key: String,
    /// g(r), r in units of ⟨d⟩.
    pub g_r: PairCorrelation,
    /// ρ(r), r in units of ⟨d⟩.
    pub rho_r: RadialSolidFraction,
    /// P(θ).
    pub p_theta: AngleHistogram,
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

impl Row {
    /// The row's key ([`run_key`]).
    pub fn key(&self) -> String {
        run_key(&self.spec)
    }

    /// The CSV line, `\n`-terminated. The error text has its newlines replaced by spaces; it
    /// is the last column, so it may hold commas.
    pub fn to_line(&self) -> String {
        let s = &self.spec;
        let p = &s.psd;
        let mut f: Vec<String> = vec![
            self.key(),
            s.protocol.to_string(),
            p.span.to_string(),
            p.a.to_string(),
            p.b.to_string(),
            p.classes.to_string(),
            spacing_name(p.spacing).to_string(),
            p.per_class_min.to_string(),
            p.n_min.to_string(),
            p.n_max.to_string(),
            s.width.to_string(),
            s.seed.to_string(),
            self.n_particles.to_string(),
            self.deposit_s.to_string(),
            self.describe_s.to_string(),
        ];
        match &self.scalars {
            Some(d) => {
                f.extend(
                    [
                        d.solid_fraction,
                        d.coordination,
                        d.anisotropy,
                        d.anisotropy_half,
                        d.psi4,
                        d.psi6,
                        d.contact_distance_ratio,
                    ]
                    .iter()
                    .map(f64::to_string),
                );
                f.push(d.n_contacts.to_string());
                f.push(d.window[0].to_string());
                f.push(d.window[1].to_string());
                f.push(d.c_u_analytic.to_string());
                f.push(opt(d.c_u_sample));
                f.extend(d.p_k.iter().map(f64::to_string));
            }
            None => f.extend(std::iter::repeat_n(
                String::new(),
                LEAD.len() - 15 + P_K_COLUMNS,
            )),
        }
        f.push(
            self.error
                .as_deref()
                .unwrap_or("")
                .replace(['\n', '\r'], " "),
        );
        let mut line = f.join(",");
        line.push('\n');
        line
    }

    /// Parse one line (without its newline) written by [`Row::to_line`].
    pub fn parse(line: &str) -> Result<Row, String> {
        let n = LEAD.len() + P_K_COLUMNS;
        let f: Vec<&str> = line.splitn(n + 1, ',').collect();
        if f.len() != n + 1 {
            return Err(format!("expected {} fields, found {}", n + 1, f.len()));
        }
        let num = |k: usize| -> Result<f64, String> {
            f[k].parse::<f64>()
                .map_err(|_| format!("column {}: `{}` is not a number", k + 1, f[k]))
        };
        let int = |k: usize| -> Result<u64, String> {
            f[k].parse::<u64>()
                .map_err(|_| format!("column {}: `{}` is not an integer", k + 1, f[k]))
        };
        let protocol: Protocol = f[1].parse().map_err(|e| format!("column 2: {e}"))?;
        let spacing = match f[6] {
            "linear" => Spacing::Linear,
            "geometric" => Spacing::Geometric,
            other => return Err(format!("column 7: unknown spacing `{other}`")),
        };
        let spec = PackSpec {
            psd: PsdParams {
                span: num(2)?,
                a: num(3)?,
                b: num(4)?,
                d_max: 1.0,
                classes: u32::try_from(int(5)?).map_err(|e| format!("column 6: {e}"))?,
                spacing,
                per_class_min: int(7)?,
                n_min: int(8)?,
                n_max: int(9)?,
            },
            protocol,
            width: num(10)?,
            seed: int(11)?,
        };
        if run_key(&spec) != f[0] {
            return Err(format!(
                "key `{}` does not match the row's parameters",
                f[0]
            ));
        }
        let error = (!f[n].is_empty()).then(|| f[n].to_string());
        let scalars = if f[15].is_empty() {
            if error.is_none() {
                return Err("a row with neither descriptors nor error".to_string());
            }
            None
        } else {
            let mut p_k = [0.0; P_K_COLUMNS];
            for (k, slot) in p_k.iter_mut().enumerate() {
                *slot = num(LEAD.len() + k)?;
            }
            Some(Scalars {
                solid_fraction: num(15)?,
                coordination: num(16)?,
                anisotropy: num(17)?,
                anisotropy_half: num(18)?,
                psi4: num(19)?,
                psi6: num(20)?,
                contact_distance_ratio: num(21)?,
                n_contacts: int(22)?,
                window: [num(23)?, num(24)?],
                c_u_analytic: num(25)?,
                c_u_sample: if f[26].is_empty() {
                    None
                } else {
                    Some(num(26)?)
                },
                p_k,
            })
        };
        Ok(Row {
            spec,
            n_particles: int(12)?,
            deposit_s: num(13)?,
            describe_s: num(14)?,
            scalars,
            error,
        })
    }
}

/// The complete lines of `text` (an incomplete last line — no `\n` — is left out) and the
/// byte length they cover.
fn complete_lines(text: &str) -> (Vec<&str>, usize) {
    let end = text.rfind('\n').map_or(0, |i| i + 1);
    (text[..end].lines().collect(), end)
}

fn read_text(path: &Path) -> Result<Option<String>, OutputError> {
    match std::fs::read(path) {
        Ok(bytes) => Ok(Some(String::from_utf8_lossy(&bytes).into_owned())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(OutputError::Read {
            path: path.to_path_buf(),
            source,
        }),
    }
}

/// Parse the rows of a `results.csv` text; `path` names it in errors. The header must match
/// [`header`]; an incomplete last line is ignored. Returns the rows and the byte length of the
/// complete part.
pub fn parse_results(text: &str, path: &Path) -> Result<(Vec<Row>, usize), OutputError> {
    let bad = |line: usize, message: String| OutputError::Format {
        path: path.to_path_buf(),
        line,
        message,
    };
    let (lines, end) = complete_lines(text);
    let Some(first) = lines.first() else {
        return Ok((Vec::new(), 0));
    };
    if *first != header() {
        return Err(bad(
            1,
            "header differs from this polypack's results.csv columns; use a new --out".into(),
        ));
    }
    let rows = lines[1..]
        .iter()
        .enumerate()
        .map(|(k, l)| Row::parse(l).map_err(|m| bad(k + 2, m)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((rows, end))
}

/// Parse a `curves.jsonl` text: the last complete line of each key wins; an incomplete last
/// line is ignored.
pub fn parse_curves(text: &str, path: &Path) -> Result<HashMap<String, Curves>, OutputError> {
    let (lines, _) = complete_lines(text);
    let mut out = HashMap::new();
    for (k, l) in lines.iter().enumerate() {
        let c: Curves = serde_json::from_str(l).map_err(|e| OutputError::Format {
            path: path.to_path_buf(),
            line: k + 1,
            message: e.to_string(),
        })?;
        out.insert(c.key.clone(), c);
    }
    Ok(out)
}

/// Read `DIR/results.csv` and `DIR/curves.jsonl` (absent files read as empty).
pub fn load(dir: &Path) -> Result<(Vec<Row>, HashMap<String, Curves>), OutputError> {
    let rp = dir.join(RESULTS_FILE);
    let cp = dir.join(CURVES_FILE);
    let rows = match read_text(&rp)? {
        Some(t) => parse_results(&t, &rp)?.0,
        None => Vec::new(),
    };
    let curves = match read_text(&cp)? {
        Some(t) => parse_curves(&t, &cp)?,
        None => HashMap::new(),
    };
    Ok((rows, curves))
}

/// The two result files opened for appending.
pub struct ResultsFile {
    csv: File,
    curves: File,
    dir: PathBuf,
}

/// Open `path` for appending after cutting it to its first `keep` bytes.
fn open_cut(path: &Path, keep: usize) -> Result<File, OutputError> {
    let fail = |source| OutputError::Write {
        path: path.to_path_buf(),
        source,
    };
    let mut f = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(fail)?;
    let mut current = Vec::new();
    f.read_to_end(&mut current).map_err(fail)?;
    if current.len() != keep {
        f.set_len(keep as u64).map_err(fail)?;
        f.sync_all().map_err(fail)?;
    }
    f.seek(SeekFrom::End(0)).map_err(fail)?;
    Ok(f)
}

impl ResultsFile {
    /// Open (or create) the result files in `dir` and return the rows already there. An
    /// incomplete last line in either file is cut off; a file with a foreign header or a
    /// malformed complete line is refused.
    pub fn open(dir: &Path) -> Result<(ResultsFile, Vec<Row>), OutputError> {
        let rp = dir.join(RESULTS_FILE);
        let cp = dir.join(CURVES_FILE);
        let (rows, keep) = match read_text(&rp)? {
            Some(t) => parse_results(&t, &rp)?,
            None => (Vec::new(), 0),
        };
        let curves_keep = match read_text(&cp)? {
            Some(t) => {
                parse_curves(&t, &cp)?;
                complete_lines(&t).1
            }
            None => 0,
        };
        let mut file = ResultsFile {
            csv: open_cut(&rp, keep)?,
            curves: open_cut(&cp, curves_keep)?,
            dir: dir.to_path_buf(),
        };
        if keep == 0 {
            let h = format!("{}\n", header());
            file.write_synced(true, h.as_bytes())?;
        }
        Ok((file, rows))
    }

    fn write_synced(&mut self, csv: bool, bytes: &[u8]) -> Result<(), OutputError> {
        let (f, name) = if csv {
            (&mut self.csv, RESULTS_FILE)
        } else {
            (&mut self.curves, CURVES_FILE)
        };
        f.write_all(bytes)
            .and_then(|()| f.sync_data())
            .map_err(|source| OutputError::Write {
                path: self.dir.join(name),
                source,
            })
    }

    /// Append a finished deposition: its curves line (if any), then its row, each synced.
    pub fn append(&mut self, row: &Row, curves: Option<&Curves>) -> Result<(), OutputError> {
        if let Some(c) = curves {
            let mut line = serde_json::to_string(c).map_err(|e| OutputError::Write {
                path: self.dir.join(CURVES_FILE),
                source: std::io::Error::other(e),
            })?;
            line.push('\n');
            self.write_synced(false, line.as_bytes())?;
        }
        self.write_synced(true, row.to_line().as_bytes())
    }
}
