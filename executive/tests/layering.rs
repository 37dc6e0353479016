//! The layout tells the architecture only if dependencies between files
//! run one way: no two files of a crate may import each other, directly or
//! around a circle. This reads every `crate::`, `super::` and `self::`
//! path of every crate in the workspace (in `use` trees and in code alike,
//! comments and strings left out), resolves each to the file of the
//! deepest module it names, and fails on any cycle of files.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// One crate: its root file and every module file under its `src`.
struct Crate {
    /// Module path (`["run", "role"]`) to file.
    files: BTreeMap<Vec<String>, PathBuf>,
}

/// Comments and string literals blanked out, so that a path in a doc
/// comment or a message is not read as an import. Line structure kept.
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == b'\'' && b.get(i + 2) == Some(&b'\'') {
            // A char literal such as '{' must not count as a brace.
            i += 3;
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Every path the code names from `crate`, `super` or `self`, with the
/// inline module (`mod tests { .. }`) it was written in, as segments.
fn paths(code: &str) -> Vec<(Vec<String>, Vec<String>)> {
    let chars: Vec<char> = code.chars().collect();
    let mut found = Vec::new();
    // Inline modules open at this brace depth.
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c == '{' {
            depth += 1;
        } else if c == '}' {
            depth = depth.saturating_sub(1);
            while inline.last().is_some_and(|(_, d)| *d > depth) {
                inline.pop();
            }
        }
        let starts_word = i == 0 || !is_ident(chars[i - 1]) && chars[i - 1] != ':';
        if starts_word && is_ident(c) {
            let start = i;
            while i < chars.len() && is_ident(chars[i]) {
                i += 1;
            }
            let word: String = chars[start..i].iter().collect();
            if word == "mod" {
                if let Some((name, open)) = inline_mod(&chars, i) {
                    inline.push((name, depth + 1));
                    depth += 1;
                    i = open + 1;
                }
                continue;
            }
            if matches!(word.as_str(), "crate" | "super" | "self") {
                let scope: Vec<String> = inline.iter().map(|(n, _)| n.clone()).collect();
                // A bare keyword is no path: `pub(super)`, `self.field`.
                for p in expand(&chars, start).into_iter().filter(|p| p.len() > 1) {
                    found.push((scope.clone(), p));
                }
            }
            continue;
        }
        i += 1;
    }
    found
}

/// `mod name {` at `at`: the name and the brace's index.
fn inline_mod(chars: &[char], mut at: usize) -> Option<(String, usize)> {
    while chars.get(at).is_some_and(|c| c.is_whitespace()) {
        at += 1;
    }
    let start = at;
    while chars.get(at).is_some_and(|&c| is_ident(c)) {
        at += 1;
    }
    let name: String = chars[start..at].iter().collect();
    while chars.get(at).is_some_and(|c| c.is_whitespace()) {
        at += 1;
    }
    (chars.get(at) == Some(&'{') && !name.is_empty()).then_some((name, at))
}

/// The paths of the path or `use` tree starting at `at`:
/// `super::a::{b, c::d}` gives `super::a::b` and `super::a::c::d`.
fn expand(chars: &[char], at: usize) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    tree(chars, &mut { at }, &mut Vec::new(), &mut out);
    out
}

fn skip_space(chars: &[char], at: &mut usize) {
    while chars.get(*at).is_some_and(|c| c.is_whitespace()) {
        *at += 1;
    }
}

fn tree(chars: &[char], at: &mut usize, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    let depth = prefix.len();
    loop {
        skip_space(chars, at);
        if chars.get(*at) == Some(&'{') {
            *at += 1;
            loop {
                tree(chars, at, prefix, out);
                skip_space(chars, at);
                match chars.get(*at) {
                    Some(',') => *at += 1,
                    Some('}') => {
                        *at += 1;
                        break;
                    }
                    _ => break,
                }
                skip_space(chars, at);
                if chars.get(*at) == Some(&'}') {
                    *at += 1;
                    break;
                }
            }
            prefix.truncate(depth);
            return;
        }
        let start = *at;
        while chars.get(*at).is_some_and(|&c| is_ident(c) || c == '*') {
            *at += 1;
        }
        if *at == start {
            break;
        }
        prefix.push(chars[start..*at].iter().collect());
        if chars.get(*at) == Some(&':') && chars.get(*at + 1) == Some(&':') {
            *at += 2;
            continue;
        }
        break;
    }
    if prefix.len() > depth || depth > 0 {
        out.push(prefix.clone());
    }
    prefix.truncate(depth);
}

/// The module files of the crate rooted at `root` (lib.rs or main.rs),
/// following its `mod name;` declarations.
fn crate_files(root: &Path) -> Crate {
    let mut files = BTreeMap::new();
    let mut todo = vec![(Vec::<String>::new(), root.to_path_buf())];
    while let Some((module, file)) = todo.pop() {
        let text = std::fs::read_to_string(&file).expect("readable source");
        let code = code_only(&text);
        let dir = if module.is_empty() || file.ends_with("mod.rs") {
            file.parent().expect("a folder").to_path_buf()
        } else {
            file.with_extension("")
        };
        for line in code.lines() {
            let words: Vec<&str> = line
                .split(|c: char| c.is_whitespace() || c == ';')
                .filter(|w| !w.is_empty())
                .collect();
            let Some(at) = words.iter().position(|w| *w == "mod") else {
                continue;
            };
            if !line.trim_end().ends_with(';') {
                continue;
            }
            let Some(name) = words.get(at + 1) else {
                continue;
            };
            let flat = dir.join(format!("{name}.rs"));
            let nested = dir.join(name).join("mod.rs");
            let child = if flat.exists() { flat } else { nested };
            let mut m = module.clone();
            m.push((*name).to_string());
            todo.push((m, child));
        }
        files.insert(module, file);
    }
    Crate { files }
}

/// The file each file of `krate` imports from, by the paths it names.
fn edges(krate: &Crate) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let mut graph = BTreeMap::new();
    for (module, file) in &krate.files {
        let code = code_only(&std::fs::read_to_string(file).expect("readable source"));
        let mut to = BTreeSet::new();
        for (scope, path) in paths(&code) {
            let mut here: Vec<String> = module.iter().chain(&scope).cloned().collect();
            let mut segments = path.iter().peekable();
            match segments.peek().map(|s| s.as_str()) {
                Some("crate") => {
                    here.clear();
                    segments.next();
                }
                Some("self") => {
                    segments.next();
                }
                _ => {}
            }
            while segments.peek().map(|s| s.as_str()) == Some("super") {
                here.pop();
                segments.next();
            }
            // The deepest module with a file of its own.
            let mut target = here.clone();
            for s in segments {
                let mut deeper = target.clone();
                deeper.push(s.clone());
                if !krate.files.contains_key(&deeper) {
                    break;
                }
                target = deeper;
            }
            while !krate.files.contains_key(&target) {
                target.pop();
            }
            let target_file = &krate.files[&target];
            if target_file != file {
                to.insert(target_file.clone());
            }
        }
        graph.insert(file.clone(), to);
    }
    graph
}

/// Every cycle of files, each as its files in order.
fn cycles(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<Vec<PathBuf>> {
    fn visit(
        node: &PathBuf,
        graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        stack: &mut Vec<PathBuf>,
        done: &mut BTreeSet<PathBuf>,
        found: &mut Vec<Vec<PathBuf>>,
    ) {
        if let Some(at) = stack.iter().position(|n| n == node) {
            found.push(stack[at..].to_vec());
            return;
        }
        if done.contains(node) {
            return;
        }
        stack.push(node.clone());
        for next in graph.get(node).into_iter().flatten() {
            visit(next, graph, stack, done, found);
        }
        stack.pop();
        done.insert(node.clone());
    }
    let (mut done, mut found) = (BTreeSet::new(), Vec::new());
    for node in graph.keys() {
        visit(node, graph, &mut Vec::new(), &mut done, &mut found);
    }
    found
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the workspace")
        .to_path_buf()
}

#[test]
fn no_two_files_of_a_crate_import_each_other_directly_or_around_a_circle() {
    let mut roots = Vec::new();
    for member in ["executive", "plant", "controller", "io", "logs"] {
        for root in ["src/lib.rs", "src/main.rs"] {
            let p = workspace().join(member).join(root);
            if p.exists() {
                roots.push(p);
            }
        }
    }
    let mut all = Vec::new();
    let mut files = 0;
    for root in &roots {
        let krate = crate_files(root);
        files += krate.files.len();
        all.extend(cycles(&edges(&krate)));
    }
    assert!(files > 60, "only {files} files found: the walk is blind");
    let shown: Vec<String> = all
        .iter()
        .map(|c| {
            c.iter()
                .map(|p| {
                    p.strip_prefix(workspace())
                        .unwrap_or(p)
                        .display()
                        .to_string()
                })
                .collect::<Vec<_>>()
                .join(" -> ")
        })
        .collect();
    assert!(shown.is_empty(), "import cycles:\n{}", shown.join("\n"));
}

#[test]
fn the_check_sees_a_cycle_through_a_super_path_in_code_and_a_use_tree() {
    let dir = std::env::temp_dir().join(format!("octohil-layering-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("a")).expect("dir");
    std::fs::write(src.join("lib.rs"), "pub mod a;\n").expect("file");
    std::fs::write(
        src.join("a/mod.rs"),
        "pub mod b;\npub mod c;\npub struct Top;\n",
    )
    .expect("file");
    // b names c in code, not in a `use`; c reaches b through a use tree.
    std::fs::write(
        src.join("a/b.rs"),
        "pub fn f() { let _ = super::c::g(); }\n",
    )
    .expect("file");
    std::fs::write(
        src.join("a/c.rs"),
        "// crate::a::b in a comment is no import\nuse crate::a::{b::f, Top};\npub fn g() {}\n",
    )
    .expect("file");
    let krate = crate_files(&src.join("lib.rs"));
    assert_eq!(krate.files.len(), 4);
    let found = cycles(&edges(&krate));
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].len(), 2, "b and c: {found:?}");
    // c also imports `Top` from a/mod.rs, which imports nobody: no cycle.
    let graph = edges(&krate);
    assert!(graph[&src.join("a/c.rs")].contains(&src.join("a/mod.rs")));
    // A path in a string or a comment is no import.
    assert!(code_only("let s = \"crate::x\"; // super::y\n")
        .find("crate")
        .is_none());
    let _ = std::fs::remove_dir_all(&dir);
}
