//! The documentation's links, checked: every relative link of `README.md` and `docs/*.md`
//! names a file that exists and, with a `#anchor`, a heading of that file (GitHub's slugs);
//! the README stays short and links every file of `docs/`.

use std::path::{Path, PathBuf};

/// The longest the README may get: what the project is, how to start, where to go next.
const README_MAX_LINES: usize = 250;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `README.md` and every `docs/*.md`, sorted.
fn markdown_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/ is readable")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    files.sort();
    files.insert(0, root().join("README.md"));
    files
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The text outside fenced code blocks (```), where links are links.
fn prose(text: &str) -> Vec<&str> {
    let mut in_code = false;
    text.lines()
        .filter(|l| {
            if l.trim_start().starts_with("```") {
                in_code = !in_code;
                return false;
            }
            !in_code
        })
        .collect()
}

/// The targets of the Markdown links `[text](target)` of a line, outside inline code.
fn link_targets(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_code = false;
    let chars: Vec<char> = line.chars().collect();
    for i in 0..chars.len() {
        match chars[i] {
            '`' => in_code = !in_code,
            ']' if !in_code && chars.get(i + 1) == Some(&'(') => {
                let rest: String = chars[i + 2..].iter().collect();
                if let Some(end) = rest.find(')') {
                    out.push(rest[..end].trim().to_string());
                }
            }
            _ => {}
        }
    }
    out
}

/// GitHub's anchor of a heading: lower case, spaces → '-', other punctuation than '-' and
/// '_' dropped.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of a file's headings (`#` lines outside code blocks).
fn anchors(text: &str) -> Vec<String> {
    prose(text)
        .into_iter()
        .filter_map(|l| {
            let title = l.trim_start_matches('#');
            (l.starts_with('#') && title.starts_with(' ')).then(|| slug(title))
        })
        .collect()
}

fn is_external(target: &str) -> bool {
    ["http://", "https://", "mailto:"]
        .iter()
        .any(|p| target.starts_with(p))
}

#[test]
fn every_relative_link_resolves() {
    let mut bad = Vec::new();
    let mut checked = 0;
    for file in markdown_files() {
        let text = read(&file);
        let dir = file.parent().expect("a file has a folder");
        for (n, line) in prose(&text).into_iter().enumerate() {
            for target in link_targets(line) {
                if is_external(&target) {
                    continue;
                }
                checked += 1;
                let (path, anchor) = match target.split_once('#') {
                    Some((p, a)) => (p, Some(a)),
                    None => (target.as_str(), None),
                };
                let to = if path.is_empty() {
                    file.clone()
                } else {
                    dir.join(path)
                };
                let place = format!("{} (prose line {}): ({target})", file.display(), n + 1);
                if !to.exists() {
                    bad.push(format!("{place}: no file {}", to.display()));
                } else if let Some(anchor) = anchor {
                    if !anchors(&read(&to)).iter().any(|a| a == anchor) {
                        bad.push(format!("{place}: no heading #{anchor} in {}", to.display()));
                    }
                }
            }
        }
    }
    assert!(
        checked > 0,
        "no relative links found: is the link parser broken?"
    );
    assert!(bad.is_empty(), "broken links:\n{}", bad.join("\n"));
}

#[test]
fn the_readme_is_short_and_links_every_docs_file() {
    let readme = read(&root().join("README.md"));
    let lines = readme.lines().count();
    assert!(
        lines <= README_MAX_LINES,
        "README.md has {lines} lines, at most {README_MAX_LINES}: move details to docs/"
    );
    let linked: Vec<String> = prose(&readme).into_iter().flat_map(link_targets).collect();
    for file in &markdown_files()[1..] {
        let name = format!("docs/{}", file.file_name().unwrap().to_string_lossy());
        assert!(
            linked
                .iter()
                .any(|t| t.split('#').next() == Some(name.as_str())),
            "README.md does not link {name}"
        );
    }
}

#[test]
fn slugs_are_githubs() {
    assert_eq!(
        slug("Training the policy (`handover train`)"),
        "training-the-policy-handover-train"
    );
    assert_eq!(slug("Security (SROS2)"), "security-sros2");
    assert_eq!(
        slug("DMP roll-outs vs movement_primitives"),
        "dmp-roll-outs-vs-movement_primitives"
    );
    assert_eq!(link_targets("see [a](x.md#b) and `[c](d)`"), vec!["x.md#b"]);
}
