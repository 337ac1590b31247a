//! Scenario files: a [`ScenarioSpec`] in TOML (`scenarios/*.toml`, docs/simulation.md "Scenario files"). An error
//! names the file, the line and the key: `my.toml:7: tracking.loss: 1.5 is outside [0, 1]`.
use std::ops::Range;
use std::path::{Path, PathBuf};

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::spec::ScenarioSpec;

/// A scenario read from a file: its description, and the file's text as it was read.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioFile {
    pub path: PathBuf,
    pub text: String,
    pub spec: ScenarioSpec,
}

/// Why a scenario file was refused: the file, the 1-based line and the dotted key where known.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenarioFileError {
    pub path: PathBuf,
    pub line: Option<usize>,
    pub key: Option<String>,
    pub message: String,
}

impl std::fmt::Display for ScenarioFileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(key) = &self.key {
            write!(f, ": {key}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScenarioFileError {}

impl ScenarioFile {
    /// Reads and checks the scenario file at `path`.
    pub fn read(path: &Path) -> Result<Self, ScenarioFileError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioFileError {
            path: path.to_path_buf(),
            line: None,
            key: None,
            message: format!("cannot read it: {e}"),
        })?;
        Self::parse(path, text)
    }

    /// Parses and checks `text`, the content of the file `path` (named in errors).
    pub fn parse(path: &Path, text: String) -> Result<Self, ScenarioFileError> {
        let error = |line, key, message| ScenarioFileError {
            path: path.to_path_buf(),
            line,
            key,
            message,
        };
        let tree = match DeTable::parse(&text) {
            Ok(tree) => tree,
            Err(e) => {
                let at = e.span().map(|s| s.start);
                return Err(error(
                    at.map(|a| line_of(&text, a)),
                    at.and_then(|a| key_on_line(&text, a)),
                    e.message().trim().to_string(),
                ));
            }
        };
        let spec: ScenarioSpec = match toml::from_str(&text) {
            Ok(spec) => spec,
            Err(e) => {
                let at = e.span().map(|s| s.start);
                let key = at.and_then(|a| key_at(tree.get_ref(), a));
                let message = e.message().trim();
                let message = if message.contains("exactly 1 element") {
                    one_variant_message(tree.get_ref(), key.as_deref())
                } else {
                    None
                }
                .unwrap_or_else(|| message.to_string());
                return Err(error(at.map(|a| line_of(&text, a)), key, message));
            }
        };
        if let Err(e) = spec.validate() {
            let span = span_of(tree.get_ref(), &e.key);
            return Err(error(
                span.map(|s| line_of(&text, s.start)),
                Some(e.key),
                e.message,
            ));
        }
        check_params(path, &text, tree.get_ref(), "controller", &spec.controller)?;
        Ok(Self {
            path: path.to_path_buf(),
            text,
            spec,
        })
    }

    /// The file's name without its extension: what a study labels its runs with.
    pub fn stem(&self) -> String {
        self.path.file_stem().map_or_else(
            || self.path.display().to_string(),
            |s| s.to_string_lossy().into_owned(),
        )
    }
}

/// Reads a file of controller parameters (`tact simulate --params`): a partial tree of the parameters'
/// one schema ([`tact_control::schema`]), in JSON for a `.json` file and TOML otherwise, checked against
/// the schema (an error names the file, the line and the field's path).
pub fn read_params(
    path: &Path,
) -> Result<serde_json::Map<String, serde_json::Value>, ScenarioFileError> {
    let error = |line, key, message| ScenarioFileError {
        path: path.to_path_buf(),
        line,
        key,
        message,
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| error(None, None, format!("cannot read it: {e}")))?;
    if path.extension().is_some_and(|e| e == "json") {
        let table: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(&text).map_err(|e| error(Some(e.line()), None, e.to_string()))?;
        if let Err(e) = tact_control::schema::check(&table) {
            // JSON has no spans to ask: the line where the refused field's last key is written.
            let last = e.path.rsplit(['.', '[']).next().unwrap_or("");
            let line = text
                .find(&format!("\"{last}\""))
                .map(|at| line_of(&text, at));
            return Err(error(line, Some(e.path), e.message));
        }
        return Ok(table);
    }
    let tree = DeTable::parse(&text).map_err(|e| {
        let at = e.span().map(|s| s.start);
        error(
            at.map(|a| line_of(&text, a)),
            at.and_then(|a| key_on_line(&text, a)),
            e.message().trim().to_string(),
        )
    })?;
    let table: serde_json::Map<String, serde_json::Value> = toml::from_str(&text).map_err(|e| {
        let at = e.span().map(|s| s.start);
        error(
            at.map(|a| line_of(&text, a)),
            at.and_then(|a| key_at(tree.get_ref(), a)),
            e.message().trim().to_string(),
        )
    })?;
    check_params(path, &text, tree.get_ref(), "", &table)?;
    Ok(table)
}

/// Checks the parameter table `table`, written at `prefix` of the file's `tree`: an error names the line
/// and the dotted key of the refused field (as written: a flat name where the file used one).
fn check_params(
    path: &Path,
    text: &str,
    tree: &DeTable<'_>,
    prefix: &str,
    table: &serde_json::Map<String, serde_json::Value>,
) -> Result<(), ScenarioFileError> {
    if table.is_empty() {
        return Ok(());
    }
    let Err(e) = tact_control::schema::check(table) else {
        return Ok(());
    };
    let written = |field: &str| {
        if prefix.is_empty() {
            field.to_string()
        } else {
            format!("{prefix}.{field}")
        }
    };
    // The path as the file wrote it: through the alias that leads to it, if one does.
    let key = tact_control::schema::ALIASES
        .iter()
        .find_map(|(alias, full)| {
            let rest = e.path.strip_prefix(full)?;
            (table.contains_key(*alias) && (rest.is_empty() || rest.starts_with(['.', '['])))
                .then(|| format!("{alias}{rest}"))
        })
        .unwrap_or_else(|| e.path.clone());
    let key = written(&key);
    let line = span_of(tree, &key).map(|s| line_of(text, s.start));
    Err(ScenarioFileError {
        path: path.to_path_buf(),
        line,
        key: Some(key),
        message: e.message,
    })
}

/// The keys whose value is one of several variants, with the variants' names: a table under such a key
/// holds exactly one of them.
const VARIANTS: [(&str, &str); 2] = [
    (
        "head",
        "head = \"absent\", [head.stand], [head.walk] or [[head.waypoints]]",
    ),
    (
        "gaze",
        "gaze = \"toward-path\", \"away-from-path\", \"along-walk\", { toward-point = [x, y, z] } or \
         { fixed = [dx, dy, dz] }",
    ),
];

/// For a variant key written as a table of other keys than one variant (`[head]` with `at = 0.2`), what
/// the variants are and what the table holds instead of serde's "wanted exactly 1 element".
fn one_variant_message(table: &DeTable<'_>, key: Option<&str>) -> Option<String> {
    let key = key?;
    let (_, variants) = VARIANTS.iter().find(|(k, _)| *k == key)?;
    let DeValue::Table(inner) = table.get(key)?.get_ref() else {
        return None;
    };
    let found: Vec<String> = inner.keys().map(|k| k.get_ref().to_string()).collect();
    Some(format!(
        "expected exactly one variant, {variants}; the table holds {}: {}",
        if found.len() == 1 {
            "the key"
        } else {
            "the keys"
        },
        found.join(", ")
    ))
}

/// The 1-based line of the byte `at` of `text`.
fn line_of(text: &str, at: usize) -> usize {
    let at = at.min(text.len());
    text.as_bytes()[..at]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The bare key assigned on the line of byte `at`, for a syntax error (the tree is not there to ask).
fn key_on_line(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or("");
    let (key, _) = line.split_once('=')?;
    let key = key.trim();
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    bare.then(|| key.to_string())
}

fn contains(span: &Range<usize>, at: usize) -> bool {
    span.start <= at && at < span.end.max(span.start + 1)
}

/// Every key of the tree with the spans of its key and value, dotted as [`super::SpecError`] spells them.
fn visit(table: &DeTable<'_>, prefix: &str, out: &mut Vec<(String, Range<usize>, Range<usize>)>) {
    for (k, v) in table.iter() {
        let name = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        out.push((name.clone(), k.span(), v.span()));
        visit_value(v, &name, out);
    }
}

fn visit_value(
    v: &Spanned<DeValue<'_>>,
    name: &str,
    out: &mut Vec<(String, Range<usize>, Range<usize>)>,
) {
    match v.get_ref() {
        DeValue::Table(t) => visit(t, name, out),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let indexed = format!("{name}[{i}]");
                out.push((indexed.clone(), item.span(), item.span()));
                visit_value(item, &indexed, out);
            }
        }
        _ => {}
    }
}

/// The most specific key whose key or value holds byte `at`.
fn key_at(table: &DeTable<'_>, at: usize) -> Option<String> {
    let mut all = Vec::new();
    visit(table, "", &mut all);
    all.into_iter()
        .flat_map(|(name, k, v)| [(name.clone(), k), (name, v)])
        .filter(|(_, span)| contains(span, at))
        .min_by_key(|(name, span)| (span.len(), usize::MAX - name.len()))
        .map(|(name, _)| name)
}

/// Where `key` is written (its key, or the element for an array index).
fn span_of(table: &DeTable<'_>, key: &str) -> Option<Range<usize>> {
    let mut all = Vec::new();
    visit(table, "", &mut all);
    // A key the file leaves to its default is not in the file: the nearest written parent is.
    let mut key = key;
    loop {
        if let Some((_, k, _)) = all.iter().find(|(name, _, _)| name == key) {
            return Some(k.clone());
        }
        key = &key[..key.rfind(['.', '['])?];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ScenarioFile, ScenarioFileError> {
        ScenarioFile::parse(Path::new("my.toml"), text.to_string())
    }

    #[test]
    fn errors_name_the_file_the_line_and_the_key() {
        let e = parse("[tracking]\nloss = 1.5\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "my.toml:2: tracking.loss: 1.5 is outside [0, 1]"
        );
        let e = parse("[head.stand]\nat = 0.2\nofset = 0.3\n").unwrap_err();
        assert_eq!(e.line, Some(3));
        assert_eq!(e.key.as_deref(), Some("head.stand.ofset"));
        assert!(e.message.contains("unknown field `ofset`"), "{e}");
        let e = parse("[[push]]\nforce = 1\ndirection = [0, 1, 0]\nfrom = 0.1\nto = 0.2\n\n[[push]]\nforce = \"hard\"\n").unwrap_err();
        assert_eq!(e.line, Some(8), "{e}");
        assert_eq!(e.key.as_deref(), Some("push[1].force"), "{e}");
        let e = parse("[head]\nat = 0.2\noffset = 0.3\n").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("head"), "{e}");
        assert_eq!(
            e.message,
            "expected exactly one variant, head = \"absent\", [head.stand], [head.walk] or \
             [[head.waypoints]]; the table holds the keys: at, offset"
        );
        let e = parse("times = \"phase\"\nloss = = 2\n").unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        assert_eq!(e.key.as_deref(), Some("loss"), "{e}");
    }
}
