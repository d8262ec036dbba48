//! Generates the Rust message types from the ROS 2 `.msg` files under `msgs/<package>/msg/`,
//! the single source of truth of the wire format. The output (`$OUT_DIR/msgs.rs`) is included
//! by `src/msgs/mod.rs`: one module per package, one struct per message, with its constants,
//! serde derives and an implementation of `crate::msgs::cdr::RosMessage` (XCDR1 encode and
//! decode, ROS / DDS type names, the MCAP `ros2msg` schema text).
//!
//! Supported `.msg` syntax: primitive types (`bool byte char int8..uint64 float32 float64`),
//! `string`, other messages (`pkg/Name`, `pkg/msg/Name` or `Name` in the same package),
//! unbounded sequences `T[]`, fixed arrays `T[N]` (N ≤ 32), constants `TYPE NAME=value` of a
//! primitive or string type, `#` comments. Anything else (bounded strings or sequences,
//! `wstring`, default values) fails the build with the file and line.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::{env, fs};

fn main() {
    if let Err(e) = run() {
        eprintln!("error generating message types: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let manifest = env::var("CARGO_MANIFEST_DIR").map_err(|e| e.to_string())?;
    let root = Path::new(&manifest).join("msgs");
    println!("cargo:rerun-if-changed=msgs");
    let defs = load(&root)?;
    let code = generate(&defs)?;
    let out = PathBuf::from(env::var("OUT_DIR").map_err(|e| e.to_string())?).join("msgs.rs");
    fs::write(&out, code).map_err(|e| format!("{}: {e}", out.display()))
}

/// A message type: package and name.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Key {
    pkg: String,
    name: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Prim {
    Bool,
    Byte,
    Char,
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Prim {
    fn parse(s: &str) -> Option<Prim> {
        Some(match s {
            "bool" => Prim::Bool,
            "byte" => Prim::Byte,
            "char" => Prim::Char,
            "int8" => Prim::I8,
            "uint8" => Prim::U8,
            "int16" => Prim::I16,
            "uint16" => Prim::U16,
            "int32" => Prim::I32,
            "uint32" => Prim::U32,
            "int64" => Prim::I64,
            "uint64" => Prim::U64,
            "float32" => Prim::F32,
            "float64" => Prim::F64,
            _ => return None,
        })
    }

    /// Rust type, which is also the suffix of the `CdrReader::read_*` / `CdrWriter::write_*`
    /// methods.
    fn rust(self) -> &'static str {
        match self {
            Prim::Bool => "bool",
            Prim::Byte | Prim::Char | Prim::U8 => "u8",
            Prim::I8 => "i8",
            Prim::I16 => "i16",
            Prim::U16 => "u16",
            Prim::I32 => "i32",
            Prim::U32 => "u32",
            Prim::I64 => "i64",
            Prim::U64 => "u64",
            Prim::F32 => "f32",
            Prim::F64 => "f64",
        }
    }

    fn size(self) -> usize {
        match self {
            Prim::Bool | Prim::Byte | Prim::Char | Prim::I8 | Prim::U8 => 1,
            Prim::I16 | Prim::U16 => 2,
            Prim::I32 | Prim::U32 | Prim::F32 => 4,
            Prim::I64 | Prim::U64 | Prim::F64 => 8,
        }
    }
}

#[derive(Clone, Debug)]
enum Base {
    Prim(Prim),
    Str,
    Msg(Key),
}

#[derive(Clone, Copy, Debug)]
enum Array {
    Scalar,
    Fixed(usize),
    Seq,
}

struct Field {
    name: String,
    base: Base,
    array: Array,
    type_text: String,
    doc: Vec<String>,
}

struct Constant {
    name: String,
    base: Base,
    value: String,
    doc: Vec<String>,
}

struct MsgDef {
    key: Key,
    text: String,
    doc: Vec<String>,
    fields: Vec<Field>,
    constants: Vec<Constant>,
}

fn load(root: &Path) -> Result<BTreeMap<Key, MsgDef>, String> {
    let mut defs = BTreeMap::new();
    let pkgs = fs::read_dir(root).map_err(|e| format!("{}: {e}", root.display()))?;
    for pkg in pkgs {
        let pkg = pkg.map_err(|e| e.to_string())?.path();
        let msg_dir = pkg.join("msg");
        if !msg_dir.is_dir() {
            continue;
        }
        let pkg_name = file_name(&pkg)?;
        let files = fs::read_dir(&msg_dir).map_err(|e| format!("{}: {e}", msg_dir.display()))?;
        for file in files {
            let path = file.map_err(|e| e.to_string())?.path();
            if path.extension().and_then(|e| e.to_str()) != Some("msg") {
                continue;
            }
            let name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .ok_or_else(|| format!("{}: file name is not UTF-8", path.display()))?
                .to_string();
            let text = fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            let key = Key {
                pkg: pkg_name.clone(),
                name,
            };
            let def = parse(key.clone(), &text).map_err(|e| format!("{}:{e}", path.display()))?;
            defs.insert(key, def);
        }
    }
    for def in defs.values() {
        for f in &def.fields {
            if let Base::Msg(k) = &f.base {
                if !defs.contains_key(k) {
                    return Err(format!(
                        "{}/{}: field `{}` uses unknown type {}/{}",
                        def.key.pkg, def.key.name, f.name, k.pkg, k.name
                    ));
                }
            }
        }
    }
    Ok(defs)
}

fn file_name(p: &Path) -> Result<String, String> {
    p.file_name()
        .and_then(|s| s.to_str())
        .map(str::to_string)
        .ok_or_else(|| format!("{}: name is not UTF-8", p.display()))
}

/// Parses one `.msg` file. Errors start with the 1-based line number.
fn parse(key: Key, text: &str) -> Result<MsgDef, String> {
    let mut doc = Vec::new();
    let mut pending: Vec<String> = Vec::new();
    let mut in_header = true;
    let mut fields = Vec::new();
    let mut constants = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if let Some(c) = line.strip_prefix('#') {
            pending.push(c.trim().to_string());
            continue;
        }
        if in_header {
            doc = std::mem::take(&mut pending);
            in_header = false;
        }
        if line.is_empty() {
            pending.clear();
            continue;
        }
        let item_doc = std::mem::take(&mut pending);
        parse_item(&key, line, item_doc, &mut fields, &mut constants)
            .map_err(|e| format!("{}: {e}", i + 1))?;
    }
    if fields.is_empty() {
        return Err("0: a message needs at least one field".to_string());
    }
    Ok(MsgDef {
        key,
        text: text.trim_end().to_string(),
        doc,
        fields,
        constants,
    })
}

fn parse_item(
    key: &Key,
    line: &str,
    doc: Vec<String>,
    fields: &mut Vec<Field>,
    constants: &mut Vec<Constant>,
) -> Result<(), String> {
    let (type_text, rest) = line
        .split_once(char::is_whitespace)
        .ok_or_else(|| format!("expected `TYPE NAME`, found `{line}`"))?;
    let (base_text, array) = parse_array(type_text)?;
    let base = parse_base(key, base_text)?;
    if let Some((name, value)) = rest.split_once('=') {
        let name = name.trim().to_string();
        if !matches!(array, Array::Scalar) || matches!(base, Base::Msg(_)) {
            return Err(format!(
                "constant {name} must have a primitive or string type"
            ));
        }
        if !is_constant_name(&name) {
            return Err(format!("constant name `{name}` must match [A-Z][A-Z0-9_]*"));
        }
        let value = match base {
            Base::Str => value.trim().to_string(),
            _ => strip_comment(value).trim().to_string(),
        };
        constants.push(Constant {
            name,
            base,
            value,
            doc,
        });
        return Ok(());
    }
    let mut words = strip_comment(rest).split_whitespace();
    let name = words
        .next()
        .ok_or_else(|| format!("missing field name in `{line}`"))?
        .to_string();
    if words.next().is_some() {
        return Err(format!("default values are not supported (field `{name}`)"));
    }
    if !is_field_name(&name) {
        return Err(format!("field name `{name}` must match [a-z][a-z0-9_]*"));
    }
    if fields.iter().any(|f: &Field| f.name == name) {
        return Err(format!("duplicate field `{name}`"));
    }
    fields.push(Field {
        name,
        base,
        array,
        type_text: type_text.to_string(),
        doc,
    });
    Ok(())
}

fn strip_comment(s: &str) -> &str {
    s.split_once('#').map_or(s, |(a, _)| a)
}

fn is_field_name(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_lowercase())
        && c.all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_')
}

fn is_constant_name(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_uppercase())
        && c.all(|ch| ch.is_ascii_uppercase() || ch.is_ascii_digit() || ch == '_')
}

fn parse_array(t: &str) -> Result<(&str, Array), String> {
    let Some((base, rest)) = t.split_once('[') else {
        return Ok((t, Array::Scalar));
    };
    let inner = rest
        .strip_suffix(']')
        .ok_or_else(|| format!("malformed array type `{t}`"))?;
    if inner.is_empty() {
        return Ok((base, Array::Seq));
    }
    let n: usize = inner
        .parse()
        .map_err(|_| format!("unsupported array bound in `{t}` (only T[] and T[N])"))?;
    if n == 0 || n > 32 {
        return Err(format!("fixed array length {n} in `{t}` must be in 1..=32"));
    }
    Ok((base, Array::Fixed(n)))
}

fn parse_base(key: &Key, t: &str) -> Result<Base, String> {
    if let Some(p) = Prim::parse(t) {
        return Ok(Base::Prim(p));
    }
    if t == "string" {
        return Ok(Base::Str);
    }
    if t.starts_with("string<") || t.starts_with("wstring") {
        return Err(format!("type `{t}` is not supported"));
    }
    let parts: Vec<&str> = t.split('/').collect();
    let (pkg, name) = match parts.as_slice() {
        [name] if *name == "Header" => ("std_msgs", "Header"),
        [name] => (key.pkg.as_str(), *name),
        [pkg, name] | [pkg, "msg", name] => (*pkg, *name),
        _ => return Err(format!("malformed type name `{t}`")),
    };
    if !name.starts_with(|c: char| c.is_ascii_uppercase())
        || !name.chars().all(|c| c.is_ascii_alphanumeric())
    {
        return Err(format!("malformed message type name `{t}`"));
    }
    Ok(Base::Msg(Key {
        pkg: pkg.to_string(),
        name: name.to_string(),
    }))
}

const RUST_KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "dyn", "else", "enum", "extern", "false",
    "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub",
    "ref", "return", "static", "struct", "trait", "true", "type", "unsafe", "use", "where",
    "while", "abstract", "become", "box", "do", "final", "macro", "override", "priv", "try",
    "typeof", "unsized", "virtual", "yield",
];

fn ident(name: &str) -> Result<String, String> {
    if matches!(name, "self" | "super" | "crate") {
        return Err(format!("field name `{name}` cannot be a Rust identifier"));
    }
    Ok(if RUST_KEYWORDS.contains(&name) {
        format!("r#{name}")
    } else {
        name.to_string()
    })
}

fn msg_path(k: &Key) -> String {
    format!("super::{}::{}", k.pkg, k.name)
}

fn base_rust(b: &Base) -> String {
    match b {
        Base::Prim(p) => p.rust().to_string(),
        Base::Str => "String".to_string(),
        Base::Msg(k) => msg_path(k),
    }
}

/// Lower bound of the encoded size in bytes (alignment padding not counted).
fn min_size(
    defs: &BTreeMap<Key, MsgDef>,
    key: &Key,
    memo: &mut BTreeMap<Key, usize>,
    visiting: &mut BTreeSet<Key>,
) -> Result<usize, String> {
    if let Some(&n) = memo.get(key) {
        return Ok(n);
    }
    if !visiting.insert(key.clone()) {
        return Err(format!("{}/{} contains itself", key.pkg, key.name));
    }
    let def = &defs[key];
    let mut total = 0;
    for f in &def.fields {
        let elem = match &f.base {
            Base::Prim(p) => p.size(),
            Base::Str => 4,
            Base::Msg(k) => min_size(defs, k, memo, visiting)?,
        };
        total += match f.array {
            Array::Scalar => elem,
            Array::Fixed(n) => n * elem,
            Array::Seq => 4,
        };
    }
    visiting.remove(key);
    memo.insert(key.clone(), total);
    Ok(total)
}

/// Every message type `key` depends on, each once, depth first in field order.
fn dependencies(defs: &BTreeMap<Key, MsgDef>, key: &Key, out: &mut Vec<Key>) {
    for f in &defs[key].fields {
        if let Base::Msg(k) = &f.base {
            if !out.contains(k) {
                out.push(k.clone());
                dependencies(defs, k, out);
            }
        }
    }
}

/// The MCAP `ros2msg` schema: the definition followed by every dependency's definition.
fn schema_text(defs: &BTreeMap<Key, MsgDef>, key: &Key) -> String {
    let mut deps = Vec::new();
    dependencies(defs, key, &mut deps);
    let mut s = defs[key].text.clone();
    for d in deps {
        s.push('\n');
        s.push_str(&"=".repeat(80));
        let _ = write!(s, "\nMSG: {}/{}\n", d.pkg, d.name);
        s.push_str(&defs[&d].text);
    }
    s
}

fn doc_lines(out: &mut String, indent: &str, doc: &[String], fallback: &str) {
    let lines: Vec<&str> = doc
        .iter()
        .map(String::as_str)
        .filter(|l| !l.is_empty())
        .collect();
    if lines.is_empty() {
        let _ = writeln!(out, "{indent}#[doc = {fallback:?}]");
    } else {
        for l in lines {
            let _ = writeln!(out, "{indent}#[doc = {:?}]", format!(" {l}"));
        }
    }
}

fn constant_value(c: &Constant) -> Result<String, String> {
    let v = c.value.as_str();
    let bad = || format!("bad value `{v}` for constant {}", c.name);
    Ok(match &c.base {
        Base::Str => {
            let unquoted = ['"', '\'']
                .iter()
                .find_map(|q| v.strip_prefix(*q).and_then(|s| s.strip_suffix(*q)))
                .unwrap_or(v);
            format!("{unquoted:?}")
        }
        Base::Prim(Prim::Bool) => match v {
            "true" | "True" | "1" => "true".to_string(),
            "false" | "False" | "0" => "false".to_string(),
            _ => return Err(bad()),
        },
        Base::Prim(p @ (Prim::F32 | Prim::F64)) => {
            let x: f64 = v.parse().map_err(|_| bad())?;
            if !x.is_finite() {
                return Err(bad());
            }
            if *p == Prim::F32 {
                format!("{:?}", x as f32)
            } else {
                format!("{x:?}")
            }
        }
        Base::Prim(p) => {
            let x: i128 = v.parse().map_err(|_| bad())?;
            let (lo, hi): (i128, i128) = match p {
                Prim::I8 => (i8::MIN.into(), i8::MAX.into()),
                Prim::I16 => (i16::MIN.into(), i16::MAX.into()),
                Prim::I32 => (i32::MIN.into(), i32::MAX.into()),
                Prim::I64 => (i64::MIN.into(), i64::MAX.into()),
                Prim::U16 => (0, u16::MAX.into()),
                Prim::U32 => (0, u32::MAX.into()),
                Prim::U64 => (0, u64::MAX.into()),
                _ => (0, u8::MAX.into()),
            };
            if x < lo || x > hi {
                return Err(bad());
            }
            x.to_string()
        }
        Base::Msg(_) => return Err(bad()),
    })
}

fn is_bytes(b: &Base) -> bool {
    matches!(b, Base::Prim(Prim::U8 | Prim::Byte | Prim::Char))
}

/// Statement writing one element `v` (a reference) of an array field.
fn write_elem(b: &Base) -> String {
    match b {
        Base::Prim(p) => format!("w.write_{}(*v);", p.rust()),
        Base::Str => "w.write_str(v);".to_string(),
        Base::Msg(_) => "v.write_cdr(w);".to_string(),
    }
}

/// Expression reading one element.
fn read_elem(b: &Base) -> String {
    match b {
        Base::Prim(p) => format!("r.read_{}()?", p.rust()),
        Base::Str => "r.read_string()?".to_string(),
        Base::Msg(k) => format!("{}::read_cdr(r)?", msg_path(k)),
    }
}

/// The access paths (from `self`) of every 8-byte scalar of `key` in CDR order, if the
/// message is made of nothing else (scalar `float64`, `int64`, `uint64` fields and messages
/// made the same way): its CDR is then these values back to back after one alignment to 8,
/// with no padding between them.
fn plain8_paths(defs: &BTreeMap<Key, MsgDef>, key: &Key, prefix: &str) -> Option<Vec<String>> {
    let mut paths = Vec::new();
    for f in &defs[key].fields {
        if !matches!(f.array, Array::Scalar) {
            return None;
        }
        let path = format!("{prefix}.{}", ident(&f.name).ok()?);
        match &f.base {
            Base::Prim(Prim::F64 | Prim::I64 | Prim::U64) => paths.push(path),
            Base::Msg(k) => paths.extend(plain8_paths(defs, k, &path)?),
            _ => return None,
        }
    }
    Some(paths)
}

fn write_field(f: &Field, id: &str) -> String {
    let acc = format!("self.{id}");
    match (f.array, &f.base) {
        (Array::Scalar, Base::Prim(p)) => format!("w.write_{}({acc});", p.rust()),
        (Array::Scalar, Base::Str) => format!("w.write_str(&{acc});"),
        (Array::Scalar, Base::Msg(_)) => format!("{acc}.write_cdr(w);"),
        (Array::Fixed(_), b) if is_bytes(b) => format!("w.write_bytes(&{acc});"),
        (Array::Seq, b) if is_bytes(b) => {
            format!("w.write_len({acc}.len()); w.write_bytes(&{acc});")
        }
        (Array::Fixed(_), b) => format!("for v in &{acc} {{ {} }}", write_elem(b)),
        (Array::Seq, b) => format!(
            "w.write_len({acc}.len()); for v in &{acc} {{ {} }}",
            write_elem(b)
        ),
    }
}

fn read_field(f: &Field, elem_min: usize) -> String {
    match (f.array, &f.base) {
        (Array::Scalar, b) => read_elem(b),
        (Array::Fixed(n), b) if is_bytes(b) => {
            format!("{{ let mut a = [0u8; {n}]; a.copy_from_slice(r.read_bytes({n})?); a }}")
        }
        (Array::Seq, b) if is_bytes(b) => {
            "{ let n = r.read_len(1)?; r.read_bytes(n)?.to_vec() }".to_string()
        }
        (Array::Fixed(n), b) => format!(
            "{{ let mut a: [{}; {n}] = Default::default(); for x in a.iter_mut() {{ *x = {}; }} a }}",
            base_rust(b),
            read_elem(b)
        ),
        (Array::Seq, b) => format!(
            "{{ let n = r.read_len({elem_min})?; let mut v = Vec::with_capacity(n); \
             for _ in 0..n {{ v.push({}); }} v }}",
            read_elem(b)
        ),
    }
}

fn generate(defs: &BTreeMap<Key, MsgDef>) -> Result<String, String> {
    let mut memo = BTreeMap::new();
    let mut out = String::from("// Generated by build.rs from msgs/**/msg/*.msg. Do not edit.\n");
    let mut by_pkg: BTreeMap<&str, Vec<&MsgDef>> = BTreeMap::new();
    for d in defs.values() {
        by_pkg.entry(&d.key.pkg).or_default().push(d);
    }
    for (pkg, msgs) in by_pkg {
        let _ = writeln!(
            out,
            "#[doc = {:?}]\npub mod {pkg} {{\n    use crate::msgs::cdr::{{CdrError, CdrReader, CdrWriter, RosMessage}};\n",
            format!(" Messages of the ROS 2 package `{pkg}` (from `msgs/{pkg}/msg/`).")
        );
        for d in msgs {
            let name = &d.key.name;
            doc_lines(
                &mut out,
                "    ",
                &d.doc,
                &format!(" The ROS 2 message `{pkg}/msg/{name}`."),
            );
            let _ = writeln!(
                out,
                "    #[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]\n    pub struct {name} {{"
            );
            for f in &d.fields {
                doc_lines(
                    &mut out,
                    "        ",
                    &f.doc,
                    &format!(" `{} {}`.", f.type_text, f.name),
                );
                let ty = match f.array {
                    Array::Scalar => base_rust(&f.base),
                    Array::Fixed(n) => format!("[{}; {n}]", base_rust(&f.base)),
                    Array::Seq => format!("Vec<{}>", base_rust(&f.base)),
                };
                let _ = writeln!(out, "        pub {}: {ty},", ident(&f.name)?);
            }
            out.push_str("    }\n\n");
            if !d.constants.is_empty() {
                let _ = writeln!(out, "    impl {name} {{");
                for c in &d.constants {
                    doc_lines(
                        &mut out,
                        "        ",
                        &c.doc,
                        &format!(" Constant `{}` of `{pkg}/{name}`.", c.name),
                    );
                    let ty = match &c.base {
                        Base::Str => "&str".to_string(),
                        b => base_rust(b),
                    };
                    let _ = writeln!(
                        out,
                        "        pub const {}: {ty} = {};",
                        c.name,
                        constant_value(c).map_err(|e| format!("{pkg}/{name}: {e}"))?
                    );
                }
                out.push_str("    }\n\n");
            }
            let min = min_size(defs, &d.key, &mut memo, &mut BTreeSet::new())?;
            let _ = writeln!(out, "    impl RosMessage for {name} {{");
            let _ = writeln!(
                out,
                "        const ROS_TYPE_NAME: &'static str = {:?};",
                format!("{pkg}/msg/{name}")
            );
            let _ = writeln!(
                out,
                "        const DDS_TYPE_NAME: &'static str = {:?};",
                format!("{pkg}::msg::dds_::{name}_")
            );
            let _ = writeln!(
                out,
                "        const MSG_DEFINITION: &'static str = {:?};",
                schema_text(defs, &d.key)
            );
            let _ = writeln!(out, "        const CDR_MIN_SIZE: usize = {min};");
            out.push_str("        fn write_cdr(&self, w: &mut CdrWriter<'_>) {\n");
            match plain8_paths(defs, &d.key, "self") {
                Some(paths) if !paths.is_empty() => {
                    out.push_str("            w.write_words(&[\n");
                    for p in paths {
                        let _ = writeln!(out, "                {p}.to_le_bytes(),");
                    }
                    out.push_str("            ]);\n");
                }
                _ => {
                    for f in &d.fields {
                        let _ = writeln!(out, "            {}", write_field(f, &ident(&f.name)?));
                    }
                }
            }
            out.push_str("        }\n");
            out.push_str(
                "        fn read_cdr(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {\n            Ok(Self {\n",
            );
            for f in &d.fields {
                let elem_min = match &f.base {
                    Base::Prim(p) => p.size(),
                    Base::Str => 4,
                    Base::Msg(k) => min_size(defs, k, &mut memo, &mut BTreeSet::new())?,
                };
                let _ = writeln!(
                    out,
                    "                {}: {},",
                    ident(&f.name)?,
                    read_field(f, elem_min)
                );
            }
            out.push_str("            })\n        }\n    }\n\n");
        }
        out.push_str("}\n\n");
    }
    Ok(out)
}
