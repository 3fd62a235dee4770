//! The import graph of a crate's files, read from its sources (see the test file's doc).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Source text with comments, string and char literals blanked, and test modules removed.
fn code_of(text: &str) -> String {
    let bytes: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let next = bytes.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < bytes.len() && bytes[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            i += 2;
            while i + 1 < bytes.len() && !(bytes[i] == '*' && bytes[i + 1] == '/') {
                i += 1;
            }
            i += 2;
        } else if c == '"' || (c == 'r' && next == Some('"')) || (c == 'r' && next == Some('#')) {
            // raw strings r"…", r#"…"#, and plain strings with escapes
            if c == 'r' && !(i > 0 && (bytes[i - 1].is_alphanumeric() || bytes[i - 1] == '_')) {
                let mut hashes = 0;
                let mut j = i + 1;
                while bytes.get(j) == Some(&'#') {
                    hashes += 1;
                    j += 1;
                }
                if bytes.get(j) == Some(&'"') {
                    j += 1;
                    loop {
                        if j >= bytes.len() {
                            break;
                        }
                        if bytes[j] == '"'
                            && (0..hashes).all(|h| bytes.get(j + 1 + h) == Some(&'#'))
                        {
                            j += 1 + hashes;
                            break;
                        }
                        j += 1;
                    }
                    out.push_str("\"\"");
                    i = j;
                    continue;
                }
                out.push(c);
                i += 1;
                continue;
            }
            if c == 'r' {
                out.push(c);
                i += 1;
                continue;
            }
            i += 1;
            while i < bytes.len() && bytes[i] != '"' {
                if bytes[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == '\'' && bytes.get(i + 2) == Some(&'\'') {
            out.push_str("' '");
            i += 3;
        } else if c == '\'' && next == Some('\\') {
            let mut j = i + 2;
            while j < bytes.len() && bytes[j] != '\'' {
                j += 1;
            }
            out.push_str("' '");
            i = j + 1;
        } else {
            out.push(c);
            i += 1;
        }
    }
    strip_test_modules(&out)
}

/// Removes `#[cfg(test)]` items (an inline `mod tests { … }` block or a `mod tests;` line).
fn strip_test_modules(code: &str) -> String {
    let mut out = String::new();
    let mut rest = code;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let after = &rest[at..];
        // the item ends at its `;` or at the brace that closes its first `{`
        let semi = after.find(';');
        let brace = after.find('{');
        let end = match (semi, brace) {
            (Some(s), Some(b)) if s < b => s + 1,
            (_, Some(b)) => {
                let mut depth = 0;
                let mut end = after.len();
                for (k, ch) in after[b..].char_indices() {
                    match ch {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = b + k + 1;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                end
            }
            (Some(s), None) => s + 1,
            (None, None) => after.len(),
        };
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// One source file: its module path, the items it defines at its top level, its child
/// modules, its re-exports (name → path) and the paths it uses.
#[derive(Debug, Default)]
pub struct File {
    pub(crate) path: String,
    pub(crate) module: Vec<String>,
    pub(crate) items: BTreeSet<String>,
    pub(crate) children: BTreeSet<String>,
    pub(crate) reexports: BTreeMap<String, Vec<String>>,
    pub(crate) glob_reexports: Vec<Vec<String>>,
    pub(crate) uses: Vec<Vec<String>>,
}

/// `a::{b, c::{d, e as f}}` → [a::b, a::c::d, a::c::e] (with the name each binds).
fn expand_use(tree: &str, prefix: &[String], out: &mut Vec<(Vec<String>, String)>) {
    let tree = tree.trim();
    if tree.is_empty() {
        return;
    }
    if let Some(open) = tree.find('{') {
        let head: Vec<String> = tree[..open]
            .split("::")
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect();
        let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
        let mut base = prefix.to_vec();
        base.extend(head);
        let mut depth = 0;
        let mut start = 0;
        for (k, ch) in inner.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand_use(&inner[start..k], &base, out);
                    start = k + 1;
                }
                _ => {}
            }
        }
        expand_use(&inner[start..], &base, out);
        return;
    }
    let (path, alias) = match tree.split_once(" as ") {
        Some((p, a)) => (p.trim(), Some(a.trim().to_string())),
        None => (tree, None),
    };
    let mut segments = prefix.to_vec();
    segments.extend(path.split("::").map(|s| s.trim().to_string()));
    let name = alias.unwrap_or_else(|| segments.last().cloned().unwrap_or_default());
    if segments.last().map(String::as_str) == Some("self") {
        segments.pop();
    }
    out.push((segments, name));
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

pub fn parse_file(crate_src: &Path, path: &Path) -> File {
    let rel = path.strip_prefix(crate_src).unwrap();
    let mut module: Vec<String> = rel
        .iter()
        .map(|c| c.to_str().unwrap().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(
        module.last().map(String::as_str),
        Some("lib" | "main" | "mod")
    ) {
        module.pop();
    }
    let code = code_of(&std::fs::read_to_string(path).unwrap());
    let mut file = File {
        path: rel.display().to_string(),
        module,
        ..File::default()
    };
    // statements that start a line: items, `mod`, `use`
    let mut statements: Vec<String> = Vec::new();
    // the code without its `use` statements, for the scan of qualified paths
    let mut scanned = String::new();
    let mut current = String::new();
    for line in code.lines() {
        if !current.is_empty() {
            current.push(' ');
            current.push_str(line.trim());
            if line.contains(';') {
                statements.push(std::mem::take(&mut current));
            }
            continue;
        }
        let t = line.trim_start();
        let stripped = t
            .strip_prefix("pub(crate) ")
            .or_else(|| t.strip_prefix("pub(super) "))
            .or_else(|| t.strip_prefix("pub "))
            .unwrap_or(t);
        if stripped.starts_with("use ") {
            if line.contains(';') {
                statements.push(line.trim().to_string());
            } else {
                current = line.trim().to_string();
            }
            continue;
        }
        scanned.push_str(line);
        scanned.push('\n');
        if !line.starts_with(' ') && !line.starts_with('\t') {
            let words: Vec<&str> = stripped.split_whitespace().collect();
            let (kind, name) = match words.as_slice() {
                ["unsafe" | "const" | "async", "fn", name, ..] => ("fn", *name),
                [kind, name, ..] => (*kind, *name),
                _ => ("", ""),
            };
            let name: String = name.chars().take_while(|c| is_ident(*c)).collect();
            match kind {
                "mod" => {
                    file.children.insert(name);
                }
                "struct" | "enum" | "fn" | "trait" | "type" | "const" | "static" | "union" => {
                    file.items.insert(name);
                }
                _ => {}
            }
            if let Some(m) = stripped.strip_prefix("macro_rules!") {
                file.items
                    .insert(m.trim().trim_end_matches('{').trim().to_string());
            }
        }
    }
    for s in &statements {
        let public = s.starts_with("pub");
        let body = s[s.find("use ").unwrap() + 4..].trim_end_matches(';');
        let mut expanded = Vec::new();
        expand_use(body, &[], &mut expanded);
        for (segments, name) in expanded {
            if public {
                if name == "*" {
                    let mut p = segments.clone();
                    p.pop();
                    file.glob_reexports.push(p);
                } else {
                    file.reexports.insert(name, segments);
                }
            } else {
                file.uses.push(segments);
            }
        }
    }
    // qualified paths in code: crate::…, super::…, and child modules' paths
    let chars: Vec<char> = scanned.chars().collect();
    let mut k = 0;
    while k < chars.len() {
        if is_ident(chars[k]) && (k == 0 || !(is_ident(chars[k - 1]) || chars[k - 1] == ':')) {
            let start = k;
            let mut segments = Vec::new();
            let mut j = k;
            loop {
                let s = j;
                while j < chars.len() && is_ident(chars[j]) {
                    j += 1;
                }
                segments.push(chars[s..j].iter().collect::<String>());
                if j + 2 < chars.len()
                    && chars[j] == ':'
                    && chars[j + 1] == ':'
                    && is_ident(chars[j + 2])
                {
                    j += 2;
                } else {
                    break;
                }
            }
            let first = segments[0].as_str();
            if segments.len() > 1
                && (first == "crate" || first == "super" || file.children.contains(first))
            {
                file.uses.push(segments);
            }
            k = j.max(start + 1);
        } else {
            k += 1;
        }
    }
    file
}

/// Absolute module path of `segments` used in `file` (crate::, super::, self::, a child module).
fn absolute(file: &File, segments: &[String]) -> Option<Vec<String>> {
    let mut base = file.module.clone();
    let mut rest = segments;
    match rest.first().map(String::as_str) {
        Some("crate") => {
            base.clear();
            rest = &rest[1..];
        }
        Some("self") => rest = &rest[1..],
        Some("super") => {
            while rest.first().map(String::as_str) == Some("super") {
                base.pop()?;
                rest = &rest[1..];
            }
        }
        Some(first) if file.children.contains(first) => {}
        _ => return None,
    }
    base.extend(rest.iter().cloned());
    Some(base)
}

/// The file that defines the item at module path `path`, following re-exports.
fn defining_file<'a>(
    files: &'a BTreeMap<Vec<String>, File>,
    path: &[String],
    depth: usize,
) -> Option<&'a File> {
    if depth > 16 {
        return None;
    }
    // the longest prefix of `path` that is a module file
    let mut module = Vec::new();
    let mut i = 0;
    while i < path.len() {
        let mut next = module.clone();
        next.push(path[i].clone());
        if files.contains_key(&next) {
            module = next;
            i += 1;
        } else {
            break;
        }
    }
    let file = files.get(&module)?;
    let Some(name) = path.get(i) else {
        return Some(file); // the module itself (a glob import)
    };
    if file.items.contains(name) {
        return Some(file);
    }
    if let Some(target) = file.reexports.get(name) {
        let target = absolute(file, target)?;
        let mut full = target;
        full.extend(path[i + 1..].iter().cloned());
        return defining_file(files, &full, depth + 1);
    }
    for glob in &file.glob_reexports {
        if let Some(mut target) = absolute(file, glob) {
            target.extend(path[i..].iter().cloned());
            if let Some(f) = defining_file(files, &target, depth + 1) {
                return Some(f);
            }
        }
    }
    None
}

/// The circles of a directed graph (its strongly connected components of more than one node).
pub fn circles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    // Tarjan's algorithm
    struct State<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: BTreeSet<&'a str>,
        next: usize,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a str) {
        s.index.insert(v, s.next);
        s.low.insert(v, s.next);
        s.next += 1;
        s.stack.push(v);
        s.on_stack.insert(v);
        if let Some(targets) = s.edges.get(v) {
            for w in targets {
                let w = w.as_str();
                if !s.index.contains_key(w) {
                    visit(s, w);
                    let lw = s.low[w];
                    let lv = s.low.get_mut(v).unwrap();
                    *lv = (*lv).min(lw);
                } else if s.on_stack.contains(w) {
                    let iw = s.index[w];
                    let lv = s.low.get_mut(v).unwrap();
                    *lv = (*lv).min(iw);
                }
            }
        }
        if s.low[v] == s.index[v] {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack.remove(w);
                component.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                component.sort();
                s.out.push(component);
            }
        }
    }
    let mut s = State {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in edges.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.out
}

/// The import graph of one crate's files: file → the files it uses.
pub fn import_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut paths = Vec::new();
    super::rust_files(src, &mut paths);
    let mut files = BTreeMap::new();
    for p in paths {
        if p.file_name().is_some_and(|n| n == "tests.rs") || p.ends_with("main.rs") {
            continue;
        }
        let f = parse_file(src, &p);
        files.insert(f.module.clone(), f);
    }
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files.values() {
        let targets = edges.entry(f.path.clone()).or_default();
        for u in &f.uses {
            let Some(abs) = absolute(f, u) else { continue };
            if let Some(d) = defining_file(&files, &abs, 0) {
                if d.path != f.path {
                    targets.insert(d.path.clone());
                }
            }
        }
    }
    edges
}
