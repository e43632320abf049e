//! The documentation's relative links resolve: every link in `README.md` and `docs/*.md` that is
//! not a web address (`http(s)://`, `mailto:`) or a pure `#anchor` must name a file or directory
//! of the repository (its `#anchor`, if any, stripped). And the README stays short: at most
//! 8192 bytes, the rest lives in `docs/`.
//!
//! Only std: a small Markdown link scanner that skips fenced code blocks and inline code spans,
//! and reads inline links `[text](target "title")`, images `![alt](target)` and reference
//! definitions `[label]: target`.

use std::fs;
use std::path::{Path, PathBuf};

/// Largest README, bytes.
const README_MAX_BYTES: u64 = 8192;

fn repo_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    root.canonicalize().unwrap_or(root)
}

/// `README.md` and every `docs/*.md`, sorted.
fn documents(root: &Path) -> Vec<PathBuf> {
    let mut files = vec![root.join("README.md")];
    let docs = root.join("docs");
    let mut in_docs: Vec<PathBuf> = fs::read_dir(&docs)
        .unwrap_or_else(|e| panic!("{}: {e}", docs.display()))
        .map(|entry| entry.expect("docs/ entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    in_docs.sort();
    files.extend(in_docs);
    files
}

/// The text with fenced code blocks blanked and inline code spans replaced by `x`, line
/// structure kept (so reference definitions are still recognized line by line).
fn without_code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut fence: Option<String> = None;
    for line in text.lines() {
        let trimmed = line.trim_start();
        let marker: String = trimmed.chars().take_while(|&c| c == '`' || c == '~').collect();
        let is_fence = marker.len() >= 3 && marker.chars().all(|c| c == marker.chars().next().unwrap_or('`'));
        match &fence {
            Some(open) => {
                if is_fence && marker.starts_with(open.as_str()) && trimmed[marker.len()..].trim().is_empty() {
                    fence = None;
                }
                out.push('\n');
                continue;
            }
            None if is_fence => {
                fence = Some(marker);
                out.push('\n');
                continue;
            }
            None => {}
        }
        out.push_str(&strip_code_spans(line));
        out.push('\n');
    }
    out
}

/// Replace each inline code span (a run of N backticks up to the next run of exactly N) by `x`.
fn strip_code_spans(line: &str) -> String {
    let chars: Vec<char> = line.chars().collect();
    let mut out = String::with_capacity(line.len());
    let mut i = 0;
    while i < chars.len() {
        if chars[i] != '`' {
            out.push(chars[i]);
            i += 1;
            continue;
        }
        let run = chars[i..].iter().take_while(|&&c| c == '`').count();
        let mut j = i + run;
        let mut closed = None;
        while j < chars.len() {
            if chars[j] == '`' {
                let r = chars[j..].iter().take_while(|&&c| c == '`').count();
                if r == run {
                    closed = Some(j + r);
                    break;
                }
                j += r;
            } else {
                j += 1;
            }
        }
        match closed {
            Some(end) => {
                out.push('x');
                i = end;
            }
            None => {
                // An unmatched run is literal text.
                out.extend(&chars[i..i + run]);
                i += run;
            }
        }
    }
    out
}

/// Link targets in `text` (code already removed), in order.
fn link_targets(text: &str) -> Vec<String> {
    let mut targets = Vec::new();
    // Reference definitions: `[label]: target`, at most three spaces of indentation.
    for line in text.lines() {
        let indent = line.len() - line.trim_start_matches(' ').len();
        let rest = line.trim_start_matches(' ');
        if indent <= 3
            && rest.starts_with('[')
            && !rest.starts_with("[^")
            && let Some(close) = rest.find("]:")
            && let Some(target) = rest[close + 2..].split_whitespace().next()
        {
            targets.push(target.trim_start_matches('<').trim_end_matches('>').to_string());
        }
    }
    // Inline links and images: `](target)` closing a bracketed text.
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i + 1 < chars.len() {
        if chars[i] == ']' && chars[i + 1] == '(' && opens_bracket(&chars[..i]) {
            let start = i + 2;
            let mut depth = 1;
            let mut j = start;
            while j < chars.len() && chars[j] != '\n' {
                match chars[j] {
                    '(' => depth += 1,
                    ')' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
            if j < chars.len() && chars[j] == ')' {
                let inside: String = chars[start..j].iter().collect();
                let inside = inside.trim();
                let target = if let Some(stripped) = inside.strip_prefix('<') {
                    stripped.split('>').next().unwrap_or("").to_string()
                } else {
                    inside.split_whitespace().next().unwrap_or("").to_string()
                };
                targets.push(target);
                i = j;
            }
        }
        i += 1;
    }
    targets
}

/// Whether an unmatched `[` precedes position `before.len()` on the same line.
fn opens_bracket(before: &[char]) -> bool {
    let mut depth = 0i32;
    for &c in before.iter().rev() {
        match c {
            '\n' => return false,
            ']' => depth += 1,
            '[' if depth == 0 => return true,
            '[' => depth -= 1,
            _ => {}
        }
    }
    false
}

/// `%XX` escapes decoded (as a browser would before asking for the file).
fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(b) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The file or directory a relative link names, or `None` for web links and pure anchors.
fn local_path(document: &Path, root: &Path, target: &str) -> Option<PathBuf> {
    let lower = target.to_ascii_lowercase();
    if target.is_empty()
        || target.starts_with('#')
        || lower.starts_with("http://")
        || lower.starts_with("https://")
        || lower.starts_with("mailto:")
    {
        return None;
    }
    let path = target.split('#').next().unwrap_or("");
    let path = path.split('?').next().unwrap_or("");
    let path = percent_decode(path);
    if path.is_empty() {
        return None;
    }
    Some(match path.strip_prefix('/') {
        Some(from_root) => root.join(from_root),
        None => document.parent().unwrap_or(root).join(path),
    })
}

#[test]
fn every_relative_link_in_the_docs_resolves() {
    let root = repo_root();
    let mut broken = Vec::new();
    let mut checked = 0;
    for document in documents(&root) {
        let text = fs::read_to_string(&document).unwrap_or_else(|e| panic!("{}: {e}", document.display()));
        let name = document.strip_prefix(&root).unwrap_or(&document).display().to_string();
        for target in link_targets(&without_code(&text)) {
            if let Some(path) = local_path(&document, &root, &target) {
                checked += 1;
                if !path.exists() {
                    broken.push(format!("{name}: broken link `{target}` (no file or directory {})", path.display()));
                }
            }
        }
    }
    assert!(broken.is_empty(), "{} broken relative link(s):\n{}", broken.len(), broken.join("\n"));
    assert!(checked > 0, "no relative links found: the scanner is broken");
}

#[test]
fn readme_is_at_most_8_kib() {
    let readme = repo_root().join("README.md");
    let bytes = fs::metadata(&readme).unwrap_or_else(|e| panic!("{}: {e}", readme.display())).len();
    assert!(
        bytes <= README_MAX_BYTES,
        "README.md is {bytes} bytes, more than {README_MAX_BYTES}: move the detail into docs/"
    );
}

#[test]
fn the_scanner_finds_links_and_skips_code_and_web_addresses() {
    let text = "See [the design](docs/DESIGN.md#conventions) and ![plot](img/a.svg \"title\").\n\
                `[not](a-link.md)` and ``[nor](this.md)`` are code.\n\
                ```\n[inside](fence.md)\n```\n\
                [web](https://example.com/x.md), [anchor](#here), [nested [brackets]](dir/)\n\
                [ref]: ../other.md \"t\"\n\
                [paren](file_(1).md) <https://auto.link>\n";
    let targets = link_targets(&without_code(text));
    assert_eq!(
        targets,
        [
            "../other.md",
            "docs/DESIGN.md#conventions",
            "img/a.svg",
            "https://example.com/x.md",
            "#here",
            "dir/",
            "file_(1).md"
        ]
    );
    let root = Path::new("/repo");
    let doc = Path::new("/repo/docs/a.md");
    assert_eq!(local_path(doc, root, "#here"), None);
    assert_eq!(local_path(doc, root, "https://example.com/x.md"), None);
    assert_eq!(local_path(doc, root, "DESIGN.md#x"), Some(PathBuf::from("/repo/docs/DESIGN.md")));
    assert_eq!(local_path(doc, root, "/fw-core/"), Some(PathBuf::from("/repo/fw-core/")));
    assert_eq!(local_path(doc, root, "my%20file.md"), Some(PathBuf::from("/repo/docs/my file.md")));
}
