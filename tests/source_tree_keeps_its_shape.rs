//! The tree is the architecture (issue 22): no import cycle between the folders of `src/`, none
//! between the parts of `control/`, no function over 120 lines and no file over 600 code lines.
//!
//! Run it alone with `cargo test --release --test source_tree_keeps_its_shape`; it reads `src/`
//! as text, so it needs no tool beyond cargo.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const LONGEST_FUNCTION: usize = 120;
const LARGEST_FILE: usize = 600;
/// bindgen's output: generated, exempt.
const GENERATED: &[&str] = &["mujoco/sys.rs"];
/// Not cut yet (issue 22's debt, each at most this long): the list may only shrink — an entry
/// that grows, or is short now, fails as a new one would.
const NOT_CUT_YET: &[(&str, usize)] = &[];

/// One source file: its module path (`["control", "tasks", "posture"]`) and its text with the
/// comments and literals blanked out (line breaks kept, so line numbers hold).
struct Source {
    rel: String,
    module: Vec<String>,
    code: String,
}

fn sources() -> Vec<Source> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    walk(&root, &mut files);
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let rel = p
                .strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let mut module: Vec<String> = rel
                .trim_end_matches(".rs")
                .split('/')
                .map(String::from)
                .collect();
            if module.last().is_some_and(|m| m == "mod") {
                module.pop();
            }
            let code = blank_comments_and_literals(&std::fs::read_to_string(&p).unwrap());
            Source { rel, module, code }
        })
        .collect()
}

/// Replaces comments, string and char literals with spaces (keeping line breaks).
fn blank_comments_and_literals(s: &str) -> String {
    let b: Vec<char> = s.chars().collect();
    let mut out = String::with_capacity(s.len());
    let mut i = 0;
    let blank = |c: char| if c == '\n' { '\n' } else { ' ' };
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(b[i]));
                    i += 1;
                }
            }
        } else if c == 'r' && (next == Some('#') || next == Some('"')) && !ident_before(&b, i) {
            // A raw string r#"…"#: find its hashes, then its end.
            let mut j = i + 1;
            while j < b.len() && b[j] == '#' {
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            let hashes = j - i - 1;
            let mut k = j + 1;
            loop {
                if k >= b.len() {
                    break;
                }
                if b[k] == '"' && (0..hashes).all(|h| b.get(k + 1 + h) == Some(&'#')) {
                    k += 1 + hashes;
                    break;
                }
                k += 1;
            }
            out.push('"');
            for &x in &b[i + 1..k.saturating_sub(1).max(i + 1)] {
                out.push(blank(x));
            }
            out.push('"');
            i = k;
        } else if c == '"' {
            out.push('"');
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < b.len() {
                    out.push(blank(b[i]));
                    i += 1;
                }
            }
            out.push('"');
            i += 1;
        } else if c == '\'' {
            // A char literal ('x', '\n', '\u{..}'), not a lifetime ('a).
            let end = if next == Some('\\') {
                b[i + 2..]
                    .iter()
                    .position(|&x| x == '\'')
                    .map(|p| i + 2 + p)
            } else if b.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match end {
                Some(e) => {
                    out.push_str(&" ".repeat(e - i + 1));
                    i = e + 1;
                }
                None => {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident_before(b: &[char], i: usize) -> bool {
    i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_')
}

/// The text without its `#[cfg(test)]` items: tests may import what they like.
fn without_tests(code: &str) -> String {
    let mut out = String::new();
    let mut rest = code;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let after = &rest[at..];
        // Skip to the end of the item: its `;` or its balanced braces.
        let mut depth = 0usize;
        let mut end = after.len();
        for (k, ch) in after.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = k + 1;
                        break;
                    }
                }
                ';' if depth == 0 => {
                    end = k + 1;
                    break;
                }
                _ => {}
            }
        }
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// Every `crate::…` path the code names, `use crate::{a::b, c}` groups expanded one level.
fn crate_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("crate::") {
        let tail = &rest[at + "crate::".len()..];
        if tail.starts_with('{') {
            let close = tail.find('}').unwrap_or(tail.len());
            // Groups nest rarely; the first segment of each entry is what matters.
            for part in tail[1..close].split(',') {
                let seg = segments(part.trim());
                if !seg.is_empty() {
                    out.push(seg);
                }
            }
        } else {
            out.push(segments(tail));
        }
        rest = tail;
    }
    out
}

fn segments(s: &str) -> Vec<String> {
    let end = s
        .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
        .unwrap_or(s.len());
    s[..end]
        .split("::")
        .filter(|x| !x.is_empty())
        .map(String::from)
        .collect()
}

/// The module a path lands in: the longest prefix that is a file of the tree.
fn resolve(path: &[String], modules: &BTreeSet<Vec<String>>) -> Option<Vec<String>> {
    (1..=path.len())
        .rev()
        .map(|k| path[..k].to_vec())
        .find(|p| modules.contains(p))
}

/// Import graph between the parts `part` picks out of a module path (None: not counted).
fn graph(part: impl Fn(&[String]) -> Option<String>) -> BTreeMap<String, BTreeSet<String>> {
    let srcs = sources();
    let modules: BTreeSet<Vec<String>> = srcs.iter().map(|s| s.module.clone()).collect();
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for s in &srcs {
        let Some(from) = part(&s.module) else {
            continue;
        };
        for p in crate_paths(&without_tests(&s.code)) {
            if let Some(to) = resolve(&p, &modules).and_then(|m| part(&m)) {
                if to != from {
                    g.entry(from.clone()).or_default().insert(to);
                }
            }
        }
    }
    g
}

/// The cycles of `g` (strongly connected components of more than one node), each with its
/// edges, for the failure message.
fn cycles(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    let nodes: BTreeSet<&String> = g.keys().chain(g.values().flatten()).collect();
    let reach = |from: &String| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(n) = stack.pop() {
            for m in g.get(&n).into_iter().flatten() {
                if seen.insert(m.clone()) {
                    stack.push(m.clone());
                }
            }
        }
        seen
    };
    let reached: BTreeMap<&String, BTreeSet<String>> =
        nodes.iter().map(|n| (*n, reach(n))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for n in &nodes {
        if done.contains(*n) || !reached[n].contains(*n) {
            continue;
        }
        let scc: Vec<&String> = nodes
            .iter()
            .copied()
            .filter(|m| reached[n].contains(*m) && reached[m].contains(*n))
            .collect();
        let edges: Vec<String> = scc
            .iter()
            .flat_map(|a| {
                g.get(*a)
                    .into_iter()
                    .flatten()
                    .filter(|b| scc.contains(b))
                    .map(move |b| format!("{a} → {b}"))
            })
            .collect();
        out.push(edges.join(", "));
        done.extend(scc.into_iter().cloned());
    }
    out
}

#[test]
fn no_folder_of_src_imports_one_that_imports_it_back() {
    let g = graph(|m| m.first().cloned());
    let c = cycles(&g);
    assert!(c.is_empty(), "import cycles between src/'s folders: {c:#?}");
}

#[test]
fn no_part_of_control_imports_one_that_imports_it_back() {
    let g = graph(|m| (m.len() >= 2 && m[0] == "control").then(|| m[1].clone()));
    assert!(
        g.contains_key("controller"),
        "the graph sees control/'s imports"
    );
    let c = cycles(&g);
    assert!(c.is_empty(), "import cycles inside control/: {c:#?}");
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    g.entry("c".into()).or_default().insert("a".into());
    g.entry("c".into()).or_default().insert("d".into());
    assert_eq!(cycles(&g), vec!["a → b, b → c, c → a".to_string()]);
    let paths = crate_paths(&blank_comments_and_literals(
        "use crate::{a::b, c};\n// crate::x::y\nlet s = \"crate::z\"; crate::d::e(1);",
    ));
    assert_eq!(paths, vec![vec!["a", "b"], vec!["c"], vec!["d", "e"]]);
}

/// Functions longer than `LONGEST_FUNCTION` lines, from their `fn` line to their closing brace.
fn long_functions(s: &Source) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = s.code.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        let starts = [
            "fn ",
            "pub fn ",
            "pub(crate) fn ",
            "pub(super) fn ",
            "const fn ",
            "pub const fn ",
        ]
        .iter()
        .any(|p| t.starts_with(p));
        if !starts {
            continue;
        }
        let mut depth = 0i64;
        let mut opened = false;
        for (j, l2) in lines.iter().enumerate().skip(i) {
            for ch in l2.chars() {
                match ch {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    ';' if !opened && depth == 0 => break,
                    _ => {}
                }
            }
            if !opened && l2.contains(';') {
                break;
            }
            if opened && depth == 0 {
                let n = j - i + 1;
                if n > LONGEST_FUNCTION {
                    let name: String = t
                        .split("fn ")
                        .nth(1)
                        .unwrap_or("")
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    out.push((format!("src/{} fn {name}", s.rel), n, i + 1));
                }
                break;
            }
        }
    }
    out
}

#[test]
fn no_function_is_over_120_lines_and_no_file_over_600_code_lines() {
    let mut found = Vec::new();
    for s in sources()
        .iter()
        .filter(|s| !GENERATED.contains(&s.rel.as_str()))
    {
        found.extend(long_functions(s).into_iter().map(|(what, n, _)| (what, n)));
        let code_lines = s.code.lines().filter(|l| !l.trim().is_empty()).count();
        if code_lines > LARGEST_FILE {
            found.push((format!("src/{}: file", s.rel), code_lines));
        }
    }
    let too_long: Vec<String> = found
        .iter()
        .filter(|(what, n)| !NOT_CUT_YET.iter().any(|(w, most)| w == what && n <= most))
        .map(|(what, n)| format!("{what}: {n} lines"))
        .collect();
    assert!(too_long.is_empty(), "too long: {too_long:#?}");
    let cut: Vec<&str> = NOT_CUT_YET
        .iter()
        .filter(|(w, _)| !found.iter().any(|(what, _)| what == w))
        .map(|(w, _)| *w)
        .collect();
    assert!(
        cut.is_empty(),
        "short now, take them off NOT_CUT_YET: {cut:?}"
    );
}

#[test]
fn the_length_check_sees_a_long_function() {
    let body = "    let x = 1;\n".repeat(LONGEST_FUNCTION);
    let s = Source {
        rel: "x.rs".into(),
        module: vec!["x".into()],
        code: blank_comments_and_literals(&format!("fn long() {{\n{body}}}\nfn short() {{ }}\n")),
    };
    let found = long_functions(&s);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].0, "src/x.rs fn long");
}
