//! Every figure is produced and is not empty: each SVG parses as a tree of tags with plot elements and
//! text, each PNG has the PNG signature, its header's size and more than a few KB. Quick mode (less data,
//! short runs) keeps this under half a minute; what the figures show is asserted by the claim tests
//! (`tests/claims.rs`, `crates/tact-figures/tests/fig1.rs`, `crates/tact-risk/tests/risk.rs`), not here.
use std::path::PathBuf;

use tact_figures::{FIGURES, Settings, generate, write_numbers};

fn out_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tact-figures-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Checks that `svg` is a balanced tree of tags (XML-ish: comments, declarations and self-closing tags
/// allowed) and returns how many tags of each name it holds.
fn svg_tags(svg: &str) -> Result<std::collections::BTreeMap<String, usize>, String> {
    let mut stack: Vec<String> = Vec::new();
    let mut counts = std::collections::BTreeMap::new();
    let mut rest = svg;
    while let Some(open) = rest.find('<') {
        rest = &rest[open + 1..];
        let close = rest.find('>').ok_or("a tag is not closed")?;
        let tag = &rest[..close];
        rest = &rest[close + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let top = stack.pop().ok_or(format!("</{name}> closes nothing"))?;
            if top != name.trim() {
                return Err(format!("</{name}> closes <{top}>"));
            }
            continue;
        }
        let name: String = tag
            .split(|c: char| c.is_whitespace() || c == '/')
            .next()
            .unwrap_or("")
            .to_string();
        if name.is_empty() {
            return Err(format!("empty tag <{tag}>"));
        }
        *counts.entry(name.clone()).or_insert(0) += 1;
        if !tag.ends_with('/') {
            stack.push(name);
        }
    }
    if let Some(top) = stack.pop() {
        return Err(format!("<{top}> is never closed"));
    }
    Ok(counts)
}

#[test]
fn every_figure_is_produced_and_is_not_empty() {
    let dir = out_dir();
    let settings = Settings {
        quick: true,
        ..Settings::default()
    };
    let generated = generate(&dir, &settings, |_| {}).unwrap();
    let numbers = write_numbers(&dir, &generated.numbers).unwrap();
    assert_eq!(generated.files.len(), 2 * FIGURES.len());
    for (name, _) in FIGURES {
        let svg_path = dir.join(format!("{name}.svg"));
        let svg = std::fs::read_to_string(&svg_path).unwrap();
        assert!(
            svg.starts_with("<svg"),
            "{name}.svg does not start with <svg"
        );
        let tags = svg_tags(&svg).unwrap_or_else(|e| panic!("{name}.svg: {e}"));
        let plot_elements: usize = ["polyline", "path", "line", "rect", "circle", "polygon"]
            .iter()
            .map(|t| tags.get(*t).copied().unwrap_or(0))
            .sum();
        let texts = tags.get("text").copied().unwrap_or(0);
        assert!(
            plot_elements > 50,
            "{name}.svg: {plot_elements} plot elements ({tags:?})"
        );
        assert!(texts > 20, "{name}.svg: {texts} texts");
        assert!(
            svg.contains(" [") && svg.contains(']'),
            "{name}.svg: no axis unit"
        );

        let png = std::fs::read(dir.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png: not a PNG");
        assert_eq!(&png[12..16], b"IHDR");
        let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert!(
            width >= 800 && height >= 500,
            "{name}.png: {width}×{height}"
        );
        assert!(png.len() > 20_000, "{name}.png: {} bytes", png.len());
    }
    let json = std::fs::read_to_string(numbers).unwrap();
    for key in ["fig1", "fig3", "fig4", "fig5", "fig6", "modes"] {
        assert!(
            json.contains(&format!("\"{key}\": {{")),
            "numbers.json lacks {key}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_svg_checker_rejects_broken_files() {
    assert!(svg_tags("<svg><g></svg>").is_err());
    assert!(svg_tags("<svg><rect/>").is_err());
    assert!(svg_tags("<svg><rect").is_err());
    let ok = svg_tags("<?xml?><svg><!-- c --><g><rect x=\"1\"/><text>a</text></g></svg>").unwrap();
    assert_eq!(ok["rect"], 1);
    assert_eq!(ok["text"], 1);
}
