//! The layout's rules, checked over the source: the stage folders of `lib.rs` only use their
//! own or earlier stages, and modules that are not ancestors of each other use each other in
//! no cycle. Test code (`#[cfg(test)]` modules, `tests.rs`) is not counted: a test may drive a
//! later stage to check an earlier one.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Stage folders in pipeline order (`rng` is shared by all and uses nothing).
const STAGES: &[&str] = &[
    "rng",
    "io",
    "perception",
    "skill",
    "policy",
    "motion",
    "handover",
    "robot",
    "learning",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("src/ is readable").flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// `src/skill/dmp/learn.rs` → `["skill", "dmp", "learn"]`; `mod.rs` names its folder.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("under src/");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib") {
        parts.pop();
    }
    parts
}

/// The text without test code: from a `#[cfg(test)]` line on (the suite keeps its test
/// modules at the end of a file).
fn non_test(text: &str) -> &str {
    match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    }
}

/// Path references of a file: `crate::a::b` and `super::a` (with `use` tree braces
/// expanded), each resolved against `module`.
fn references(text: &str, module: &[String]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let parent = module[..module.len().saturating_sub(1)].to_vec();
    for (root, base) in [("crate::", Vec::new()), ("super::", parent)] {
        let mut from = 0;
        while let Some(i) = text[from..].find(root) {
            let start = from + i;
            from = start + root.len();
            let before = start.checked_sub(1).map(|k| bytes[k]);
            if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_' || c == b':') {
                continue;
            }
            tree(&text[from..], base.clone(), &mut out);
        }
    }
    out
}

/// Expands one path or `use` tree at the start of `text` below `prefix`.
fn tree(text: &str, mut prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
    let mut rest = text.trim_start();
    loop {
        if let Some(inner) = rest.strip_prefix('{') {
            // split the group at top-level commas
            let (mut depth, mut item_start) = (0usize, 0usize);
            for (k, c) in inner.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => {
                        tree(&inner[item_start..k], prefix.clone(), out);
                        return;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        tree(&inner[item_start..k], prefix.clone(), out);
                        item_start = k + 1;
                    }
                    _ => {}
                }
            }
            return;
        }
        let ident: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if ident.is_empty() {
            break;
        }
        rest = &rest[ident.len()..];
        if ident != "self" {
            prefix.push(ident);
        }
        match rest.trim_start().strip_prefix("::") {
            Some(r) => rest = r.trim_start(),
            None => break,
        }
    }
    if !prefix.is_empty() {
        out.push(prefix);
    }
}

/// The longest known module that `path` starts with.
fn resolve(path: &[String], modules: &BTreeSet<Vec<String>>) -> Option<Vec<String>> {
    (1..=path.len())
        .rev()
        .map(|n| path[..n].to_vec())
        .find(|p| modules.contains(p))
}

fn is_ancestor(a: &[String], b: &[String]) -> bool {
    a.len() <= b.len() && b[..a.len()] == *a
}

fn graph() -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(&src, f)).collect();
    let mut g: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for f in &files {
        let m = module_of(&src, f);
        if m.last()
            .is_some_and(|x| x == "tests" || x == "architecture")
        {
            continue;
        }
        let text = std::fs::read_to_string(f).expect("readable");
        let deps = g.entry(m.clone()).or_default();
        for r in references(non_test(&text), &m) {
            if let Some(to) = resolve(&r, &modules) {
                if !is_ancestor(&to, &m) && !is_ancestor(&m, &to) {
                    deps.insert(to);
                }
            }
        }
    }
    g
}

#[test]
fn stages_only_use_earlier_stages() {
    let stage = |m: &[String]| m.first().and_then(|s| STAGES.iter().position(|x| x == s));
    let mut bad = Vec::new();
    for (from, deps) in graph() {
        let Some(a) = stage(&from) else { continue };
        for to in deps {
            if let Some(b) = stage(&to) {
                if b > a || (STAGES[b] != "rng" && a == 0) {
                    bad.push(format!("{} uses {}", from.join("::"), to.join("::")));
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "a stage uses a later stage:\n{}",
        bad.join("\n")
    );
}

#[test]
fn modules_use_each_other_in_no_cycle() {
    let g = graph();
    // depth-first search for a back edge
    fn visit(
        m: &Vec<String>,
        g: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        state: &mut BTreeMap<Vec<String>, u8>,
        stack: &mut Vec<Vec<String>>,
    ) -> Option<Vec<String>> {
        state.insert(m.clone(), 1);
        stack.push(m.clone());
        for to in g.get(m).into_iter().flatten() {
            match state.get(to) {
                Some(1) => {
                    let i = stack.iter().position(|x| x == to).unwrap_or(0);
                    let mut cycle: Vec<String> = stack[i..].iter().map(|x| x.join("::")).collect();
                    cycle.push(to.join("::"));
                    return Some(cycle);
                }
                Some(_) => {}
                None => {
                    if let Some(c) = visit(to, g, state, stack) {
                        return Some(c);
                    }
                }
            }
        }
        stack.pop();
        state.insert(m.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in g.keys() {
        if !state.contains_key(m) {
            if let Some(c) = visit(m, &g, &mut state, &mut Vec::new()) {
                panic!("modules use each other in a cycle: {}", c.join(" -> "));
            }
        }
    }
}

#[test]
fn the_checker_sees_references() {
    let m: Vec<String> = ["skill", "dmp", "learn"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let r = references(
        "use crate::{io::bag::X, motion::kinematics};\nuse super::preprocess::y;",
        &m,
    );
    assert!(
        r.contains(&vec!["io".into(), "bag".into(), "X".into()]),
        "{r:?}"
    );
    assert!(
        r.contains(&vec!["motion".into()])
            || r.contains(&vec!["motion".into(), "kinematics".into()]),
        "{r:?}"
    );
    assert!(
        r.contains(&vec![
            "skill".into(),
            "dmp".into(),
            "preprocess".into(),
            "y".into()
        ]),
        "{r:?}"
    );
}
