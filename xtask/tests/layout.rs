//! The workspace layout holds (docs/DESIGN.md, "Layers"): no module imports a module that imports
//! it back, no source file outgrows one idea, and the plant and application crates do not pull in
//! the board or BLAS crates.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."))
}

/// The library and binary sources of every crate whose module graph must be acyclic.
const CRATE_SOURCES: &[&str] = &[
    "fw-core/src",
    "host-sim/plant/src",
    "host-sim/certificate/src",
    "host-sim/src",
    "boards/board-common/src",
    "boards/fw-core-c/src",
];

/// Longest non-test source file, lines (the "~700").
const MAX_SOURCE_LINES: usize = 720;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn is_test_file(p: &Path) -> bool {
    let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
    name == "tests.rs" || name.ends_with("_tests.rs") || p.components().any(|c| c.as_os_str() == "tests")
}

/// Module path of a file under `src` (`a/b.rs` and `a/b/mod.rs` → `[a, b]`; `lib.rs` → `[]`), and the
/// crate it belongs to: `lib`, or `bin:<name>` for `src/bin/<name>.rs` and `src/bin/<name>/…`.
fn module_of(src: &Path, file: &Path) -> Option<(String, Vec<String>)> {
    let rel = file.strip_prefix(src).ok()?;
    let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().trim_end_matches(".rs").to_string()).collect();
    let mut krate = String::from("lib");
    if parts.first().is_some_and(|p| p == "bin") && parts.len() >= 2 {
        krate = format!("bin:{}", parts[1]);
        parts.drain(..2);
    }
    if parts.last().is_some_and(|l| l == "mod" || l == "lib" || l == "main") {
        parts.pop();
    }
    Some((krate, parts))
}

/// Where a file's inline unit-test module (`#[cfg(test)] mod name {`) begins, or its length.
fn test_module_start(text: &str) -> usize {
    let mut from = 0;
    while let Some(at) = text[from..].find("#[cfg(test)]") {
        let start = from + at;
        let after = text[start + "#[cfg(test)]".len()..].trim_start();
        let inline = after.strip_prefix("mod ").is_some_and(|r| {
            let r = r.trim_start_matches(|c: char| c.is_alphanumeric() || c == '_').trim_start();
            r.starts_with('{')
        });
        if inline {
            return start;
        }
        from = start + 1;
    }
    text.len()
}

/// The text before the file's inline unit-test module, with line comments removed.
fn code_of(text: &str) -> String {
    let text = &text[..test_module_start(text)];
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// Every module-relative path a file names, as segment lists starting with `crate`, `super` or
/// `self`: `use` trees expanded (`use crate::{a, b::{c, d}}`), inline `crate::x::y` / `super::x`
/// paths, and paths through a child module (`child::Item`, which is `self::child::Item`).
fn paths_named(code: &str, children: &BTreeSet<String>) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let chars: Vec<char> = code.chars().collect();
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut i = 0;
    while i < chars.len() {
        let boundary = i == 0 || !(ident(chars[i - 1]) || chars[i - 1] == ':');
        if !(boundary && ident(chars[i])) {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len() && ident(chars[j]) {
            j += 1;
        }
        let word: String = chars[i..j].iter().collect();
        let follows_path = chars.get(j) == Some(&':') && chars.get(j + 1) == Some(&':');
        let anchored = matches!(word.as_str(), "crate" | "super" | "self") || children.contains(&word);
        if !(follows_path && anchored) {
            i = j;
            continue;
        }
        // Read the path or use tree to its end.
        let (mut depth, mut k) = (0, j);
        while k < chars.len() {
            let c = chars[k];
            if c == '{' {
                depth += 1;
            } else if c == '}' {
                if depth == 0 {
                    break;
                }
                depth -= 1;
                if depth == 0 {
                    k += 1;
                    break;
                }
            } else if depth == 0 && !(ident(c) || c == ':' || c == '*') {
                break;
            }
            k += 1;
        }
        let tree: String = chars[i..k].iter().collect();
        let prefix = if children.contains(&word) { vec!["self".to_string()] } else { Vec::new() };
        expand(&tree, &prefix, &mut out);
        i = k.max(j);
    }
    out
}

fn expand(tree: &str, prefix: &[String], out: &mut Vec<Vec<String>>) {
    let tree: String = tree.chars().filter(|c| !c.is_whitespace()).collect();
    match tree.find('{') {
        None => {
            let mut p = prefix.to_vec();
            p.extend(tree.split("::").filter(|s| !s.is_empty() && *s != "*").map(str::to_string));
            out.push(p);
        }
        Some(open) => {
            let head = &tree[..open];
            let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
            let mut p = prefix.to_vec();
            p.extend(head.split("::").filter(|s| !s.is_empty()).map(str::to_string));
            let (mut depth, mut start) = (0, 0);
            let chars: Vec<char> = inner.chars().collect();
            for (k, c) in chars.iter().enumerate() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        let part: String = chars[start..k].iter().collect();
                        expand(&part, &p, out);
                        start = k + 1;
                    }
                    _ => {}
                }
            }
            let part: String = chars[start..].iter().collect();
            if !part.is_empty() {
                expand(&part, &p, out);
            }
        }
    }
}

/// The deepest existing module a path enters, seen from module `from`.
fn resolve(path: &[String], from: &[String], modules: &BTreeSet<Vec<String>>) -> Option<Vec<String>> {
    let mut base: Vec<String> = Vec::new();
    let mut k = 0;
    match path.first().map(String::as_str) {
        Some("crate") => k = 1,
        Some("super") | Some("self") => {
            base = from.to_vec();
            while k < path.len() && (path[k] == "super" || path[k] == "self") {
                if path[k] == "super" {
                    base.pop()?;
                }
                k += 1;
            }
        }
        _ => return None,
    }
    let mut best = base.clone();
    for seg in &path[k..] {
        base.push(seg.clone());
        if !modules.contains(&base) {
            break;
        }
        best = base.clone();
    }
    Some(best)
}

/// Cycles of the module import graph of one crate source tree, as readable strings.
fn import_cycles(src: &Path) -> Vec<String> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut by_crate: BTreeMap<String, Vec<(Vec<String>, PathBuf)>> = BTreeMap::new();
    for f in files.iter().filter(|f| !is_test_file(f)) {
        if let Some((krate, m)) = module_of(src, f) {
            by_crate.entry(krate).or_default().push((m, f.clone()));
        }
    }
    let mut cycles = Vec::new();
    for (krate, mods) in by_crate {
        let modules: BTreeSet<Vec<String>> = mods.iter().map(|(m, _)| m.clone()).collect();
        let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
        for (m, f) in &mods {
            let text = std::fs::read_to_string(f).unwrap_or_default();
            let children: BTreeSet<String> = modules
                .iter()
                .filter(|c| c.len() == m.len() + 1 && c.starts_with(m))
                .filter_map(|c| c.last().cloned())
                .collect();
            for p in paths_named(&code_of(&text), &children) {
                // The crate root is the facade (re-exports, macros): not an import edge.
                if let Some(target) = resolve(&p, m, &modules).filter(|t| t != m && !t.is_empty()) {
                    edges.entry(m.clone()).or_default().insert(target);
                }
            }
        }
        for (a, targets) in &edges {
            for b in targets {
                if a < b && reachable(b, &edges).contains(a) {
                    cycles.push(format!("{krate}: {} <-> {}", a.join("::"), b.join("::")));
                }
            }
        }
    }
    cycles
}

fn reachable(from: &[String], edges: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> BTreeSet<Vec<String>> {
    let mut seen = BTreeSet::new();
    let mut stack = vec![from.to_vec()];
    while let Some(m) = stack.pop() {
        for n in edges.get(&m).into_iter().flatten() {
            if seen.insert(n.clone()) {
                stack.push(n.clone());
            }
        }
    }
    seen
}

#[test]
fn no_module_imports_a_module_that_imports_it_back() {
    let mut all = Vec::new();
    for src in CRATE_SOURCES {
        let dir = root().join(src);
        assert!(dir.is_dir(), "{src}: missing (the layout test lists every crate's sources)");
        all.extend(import_cycles(&dir).into_iter().map(|c| format!("{src}: {c}")));
    }
    assert!(all.is_empty(), "module import cycles:\n{}", all.join("\n"));
}

#[test]
fn the_cycle_check_sees_a_cycle() {
    let dir = std::env::temp_dir().join(format!("layout-cycle-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("b")).unwrap();
    std::fs::write(dir.join("lib.rs"), "mod a; mod b;\n").unwrap();
    std::fs::write(dir.join("a.rs"), "use crate::{b::{c::X, d}, e};\n").unwrap();
    std::fs::write(dir.join("b/mod.rs"), "pub mod c;\n").unwrap();
    std::fs::write(dir.join("b/c.rs"), "fn f() { super::super::a::g() }\n").unwrap();
    std::fs::write(dir.join("e.rs"), "// crate::a::x in a comment is not a use\n").unwrap();
    let cycles = import_cycles(&dir);
    assert_eq!(cycles, vec!["lib: a <-> b::c".to_string()]);
    std::fs::write(dir.join("b/c.rs"), "fn f() {}\n#[cfg(test)]\nmod tests { use crate::a; }\n").unwrap();
    assert!(import_cycles(&dir).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_source_file_is_a_god_file() {
    let mut long = Vec::new();
    for top in ["fw-core", "host-sim", "boards", "xtask", "tests"] {
        let mut files = Vec::new();
        rust_files(&root().join(top), &mut files);
        for f in files.iter().filter(|f| !is_test_file(f) && !f.components().any(|c| c.as_os_str() == "target")) {
            let text = std::fs::read_to_string(f).unwrap_or_default();
            let lines = text[..test_module_start(&text)].lines().count();
            if lines > MAX_SOURCE_LINES {
                long.push(format!("{}: {lines} lines", f.strip_prefix(root()).unwrap_or(f).display()));
            }
        }
    }
    assert!(long.is_empty(), "files over {MAX_SOURCE_LINES} lines (tests excluded):\n{}", long.join("\n"));
}

fn tree_of(package: &str) -> String {
    let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .current_dir(root())
        .args(["tree", "--offline", "-e", "normal,build", "--prefix", "none", "-p", package])
        .output()
        .expect("cargo tree runs");
    assert!(out.status.success(), "cargo tree -p {package}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).to_string()
}

#[test]
fn plant_and_application_crates_link_no_board_crate_and_the_plant_no_blas() {
    let names = |tree: &str| -> BTreeSet<String> {
        tree.lines().filter_map(|l| l.split_whitespace().next().map(str::to_string)).collect()
    };
    let plant = names(&tree_of("plant"));
    assert!(plant.contains("fw-core"), "cargo tree -p plant lists fw-core: {plant:?}");
    for bad in ["board-common", "clarabel", "blas-src", "lapack-src", "openblas-src", "blas-sys"] {
        assert!(!plant.contains(bad), "the plant crate depends on {bad}");
    }
    let app = names(&tree_of("host-sim"));
    assert!(app.contains("certificate") && app.contains("plant"), "host-sim uses plant and certificate");
    assert!(!app.contains("board-common"), "host-sim depends on a board crate");
}
