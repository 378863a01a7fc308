//! The module structure of the whole workspace: no two source files import each other.
//!
//! Every crate's `src` (the binary's, each of `crates/*`, the Python binding's) is read as text.
//! In each file, outside comments, string literals and `#[cfg(test)]` items, every path that
//! starts with `crate::` or `super::` (grouped `use crate::{a, b::c}` included) is resolved to the
//! source file of the longest module prefix it names. Two files that each name the other form a
//! pair; the crate roots (`lib.rs`, `main.rs`) are left out, since every module is declared there.

// A test reads the sources; the file rule (`crates/clippy.toml`) is the library's.
#![allow(clippy::disallowed_methods)]

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// Pairs known to import each other, each being broken apart now. Every pair listed must still
/// exist (so that the list cannot go stale), and no other pair may: the list only shrinks, to
/// empty. Paths are from the workspace root.
const KNOWN_PAIRS: [(&str, &str); 0] = [];

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The `src` folders of every crate of the workspace and of the Python binding.
fn source_roots(root: &Path) -> Vec<PathBuf> {
    let mut roots = vec![root.join("src"), root.join("python/src")];
    let mut crates: Vec<PathBuf> = fs::read_dir(root.join("crates"))
        .expect("crates/")
        .map(|e| e.expect("a folder entry").path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    crates.sort();
    roots.extend(crates);
    roots.retain(|p| p.is_dir());
    roots
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .expect("a source folder")
        .map(|e| e.expect("a folder entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file under its crate's `src`: `scenario/raw.rs` -> `[scenario, raw]`,
/// `cli/mod.rs` -> `[cli]`, `lib.rs` -> `[]`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("a file under src");
    let mut segs: Vec<String> = rel
        .with_extension("")
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    if matches!(
        segs.last().map(String::as_str),
        Some("lib" | "main" | "mod")
    ) {
        segs.pop();
    }
    segs
}

/// The text with comments removed and string and character literals emptied, newlines kept.
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if c[i] == '\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
        } else if c[i] == 'r'
            && matches!(next, Some('"' | '#'))
            && (i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_'))
        {
            // a raw string r"..." or r#"..."#
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (0..hashes).all(|k| c.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                if c[j] == '\n' {
                    out.push('\n');
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                if c.get(i) == Some(&'\n') {
                    out.push('\n');
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' {
            // a character literal ('x', '\n', '\u{7f}'), not a lifetime
            let close = if next == Some('\\') {
                (i + 2..c.len().min(i + 12)).find(|&j| c[j] == '\'')
            } else {
                Some(i + 2).filter(|&j| c.get(j) == Some(&'\''))
            };
            match close {
                Some(j) => {
                    out.push_str("' '");
                    i = j + 1;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The code of a file outside its `#[cfg(test)]` items, and the names of the test-only child
/// modules it declares (`#[cfg(test)] mod tests;`).
fn without_test_items(code: &str) -> (String, Vec<String>) {
    let lines: Vec<&str> = code.lines().collect();
    let mut kept = String::new();
    let mut test_children = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim() != "#[cfg(test)]" {
            kept.push_str(lines[i]);
            kept.push('\n');
            i += 1;
            continue;
        }
        // skip the item that follows: up to its `;`, or to the brace that closes it
        let mut j = i + 1;
        let mut depth = 0i64;
        let mut opened = false;
        while j < lines.len() {
            let line = lines[j];
            let t = line.trim();
            if !opened && (t.starts_with("mod ") || t.starts_with("pub mod ")) && t.ends_with(';') {
                let name = t.trim_end_matches(';').rsplit(' ').next().unwrap_or("");
                test_children.push(name.to_string());
            }
            depth += line.matches('{').count() as i64 - line.matches('}').count() as i64;
            opened |= line.contains('{');
            j += 1;
            if (opened && depth <= 0) || (!opened && t.ends_with(';')) {
                break;
            }
        }
        i = j;
    }
    (kept, test_children)
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The module paths named by the `crate::` and `super::` paths of `code`, in the file of module
/// `module` (absolute, from the crate root).
fn references(code: &str, module: &[String]) -> Vec<Vec<String>> {
    let c: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        if !is_ident(c[i]) {
            i += 1;
            continue;
        }
        let start = i;
        while i < c.len() && is_ident(c[i]) {
            i += 1;
        }
        let word: String = c[start..i].iter().collect();
        let preceded = start >= 2 && c[start - 1] == ':' && c[start - 2] == ':';
        if preceded || !(word == "crate" || word == "super") || !at(&c, i, "::") {
            continue;
        }
        let mut base: Vec<String> = if word == "crate" {
            Vec::new()
        } else {
            module[..module.len().saturating_sub(1)].to_vec()
        };
        i += 2;
        loop {
            let (seg, end) = ident_at(&c, i);
            if seg == "super" && at(&c, end, "::") {
                base.pop();
                i = end + 2;
            } else {
                break;
            }
        }
        i = tree(&c, i, base, &mut out);
    }
    out
}

fn at(c: &[char], i: usize, s: &str) -> bool {
    s.chars().enumerate().all(|(k, x)| c.get(i + k) == Some(&x))
}

fn ident_at(c: &[char], mut i: usize) -> (String, usize) {
    while c.get(i).is_some_and(|x| x.is_whitespace()) {
        i += 1;
    }
    let start = i;
    while c.get(i).is_some_and(|&x| is_ident(x)) {
        i += 1;
    }
    (c[start..i].iter().collect(), i)
}

/// Reads a path tree (`a::b`, `a::{b, c::d}`) at `i` under `prefix`, pushing each path named.
fn tree(c: &[char], mut i: usize, mut prefix: Vec<String>, out: &mut Vec<Vec<String>>) -> usize {
    loop {
        while c.get(i).is_some_and(|x| x.is_whitespace()) {
            i += 1;
        }
        if c.get(i) == Some(&'{') {
            i += 1;
            loop {
                i = tree(c, i, prefix.clone(), out);
                while c.get(i).is_some_and(|x| x.is_whitespace()) {
                    i += 1;
                }
                match c.get(i) {
                    Some(',') => i += 1,
                    Some('}') => return i + 1,
                    _ => return i,
                }
                while c.get(i).is_some_and(|x| x.is_whitespace()) {
                    i += 1;
                }
                if c.get(i) == Some(&'}') {
                    return i + 1;
                }
            }
        }
        let (seg, end) = ident_at(c, i);
        if seg.is_empty() {
            out.push(prefix);
            return i;
        }
        if seg != "self" {
            prefix.push(seg);
        }
        i = end;
        if at(c, i, "::") {
            i += 2;
        } else {
            out.push(prefix);
            return i;
        }
    }
}

/// Every pair of files (workspace-relative, in order) that import each other.
fn mutual_imports() -> BTreeSet<(String, String)> {
    let root = workspace_root();
    let mut edges: BTreeSet<(String, String)> = BTreeSet::new();
    for src in source_roots(&root) {
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        let modules: BTreeMap<Vec<String>, PathBuf> = files
            .iter()
            .map(|f| (module_of(&src, f), f.clone()))
            .collect();
        let mut parsed = BTreeMap::new();
        let mut test_only: BTreeSet<Vec<String>> = BTreeSet::new();
        for (module, file) in &modules {
            let text = fs::read_to_string(file).expect("a readable source file");
            let (code, children) = without_test_items(&code_only(&text));
            for child in children {
                let mut m = module.clone();
                m.push(child);
                test_only.insert(m);
            }
            parsed.insert(module.clone(), code);
        }
        let name = |m: &Vec<String>| {
            modules[m]
                .strip_prefix(&root)
                .expect("under the root")
                .to_string_lossy()
                .replace('\\', "/")
        };
        for (module, code) in &parsed {
            if module.is_empty() || test_only.iter().any(|t| module.starts_with(t)) {
                continue;
            }
            for path in references(code, module) {
                let target = (1..=path.len())
                    .rev()
                    .map(|n| path[..n].to_vec())
                    .find(|p| modules.contains_key(p));
                if let Some(target) = target {
                    if &target != module && !test_only.contains(&target) {
                        edges.insert((name(module), name(&target)));
                    }
                }
            }
        }
    }
    edges
        .iter()
        .filter(|(a, b)| a < b && edges.contains(&(b.clone(), a.clone())))
        .cloned()
        .collect()
}

#[test]
fn no_two_source_files_import_each_other() {
    let pairs = mutual_imports();
    let known: BTreeSet<(String, String)> = KNOWN_PAIRS
        .iter()
        .map(|&(a, b)| (a.min(b).to_string(), a.max(b).to_string()))
        .collect();
    let gone: Vec<_> = known.difference(&pairs).collect();
    assert!(
        gone.is_empty(),
        "these pairs no longer import each other; remove them from KNOWN_PAIRS: {gone:?}"
    );
    let new: Vec<String> = pairs
        .difference(&known)
        .map(|(a, b)| format!("{a} <-> {b}"))
        .collect();
    assert!(
        new.is_empty(),
        "source files that import each other (move the shared item to the module it belongs \
         to, or to a third one):\n{}",
        new.join("\n")
    );
}

#[test]
fn the_reader_sees_what_a_file_names() {
    let module = vec!["scenario".to_string(), "raw".to_string()];
    let code = code_only(
        "use crate::{coverage::Map, plan::{self, Plan}};\n\
         use super::preset::X; // crate::comment::Y\n\
         let s = \"crate::string::Z\"; let c = '{';\n\
         fn f() { super::super::geo::flight::f(); crate::maps::g() }\n\
         #[cfg(test)]\nmod tests {\n    use crate::sweep::S;\n}\n",
    );
    let (code, _) = without_test_items(&code);
    let names: BTreeSet<String> = references(&code, &module)
        .iter()
        .map(|p| p.join("::"))
        .collect();
    let expected: BTreeSet<String> = [
        "coverage::Map",
        "plan",
        "plan::Plan",
        "scenario::preset::X",
        "geo::flight::f",
        "maps::g",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    assert_eq!(names, expected);
}
