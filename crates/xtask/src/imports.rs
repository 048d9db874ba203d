//! The import graph between the files of each crate's `src/` and its cycles (`cargo xtask
//! imports`, part of `cargo xtask test`): a file imports another when it names an item through a
//! path that resolves into that file's module (`crate::..`, `super::..`, `self::..` or a child
//! module's name, in a `use` or inline). Comments are left out; `mod x;` alone is no import.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The crates whose sources must have no import cycle.
const CRATES: [&str; 3] = ["stewart-model", "stewart-cli", "stewart-app"];

/// Checks every crate; an error lists each cycle with the names that tie it.
pub fn check(root: &Path) -> Result<(), String> {
    println!(
        "xtask: no import cycle between the files of {}",
        CRATES.join(", ")
    );
    let mut report = String::new();
    for krate in CRATES {
        let src = root.join("crates").join(krate).join("src");
        let graph = Graph::read(&src)?;
        for cycle in graph.cycles() {
            report.push_str(&format!("{krate}: a cycle of {} files:\n", cycle.len()));
            for (from, to, names) in graph.edges_within(&cycle) {
                report.push_str(&format!("  {from} -> {to}: {}\n", names.join(", ")));
            }
        }
    }
    if report.is_empty() {
        Ok(())
    } else {
        Err(format!("imports run in a circle:\n{report}"))
    }
}

/// Files by module path, and the imports between them (with the names imported).
struct Graph {
    /// Module path ("views::docking") -> file (relative to src).
    modules: BTreeMap<String, String>,
    /// (from file, to file) -> the paths named.
    edges: BTreeMap<(String, String), BTreeSet<String>>,
}

impl Graph {
    fn read(src: &Path) -> Result<Self, String> {
        let mut files = Vec::new();
        collect(src, &mut files)?;
        let mut modules = BTreeMap::new();
        let lib = src.join("lib.rs").exists();
        for f in &files {
            let rel = f
                .strip_prefix(src)
                .map_err(|e| e.to_string())?
                .to_string_lossy()
                .replace('\\', "/");
            let module = match rel.as_str() {
                "lib.rs" => String::new(),
                "main.rs" if !lib => String::new(),
                "main.rs" => continue,
                r => r
                    .trim_end_matches(".rs")
                    .trim_end_matches("/mod")
                    .replace('/', "::"),
            };
            modules.insert(module, rel);
        }
        let mut edges: BTreeMap<(String, String), BTreeSet<String>> = BTreeMap::new();
        for (module, file) in &modules {
            let text = std::fs::read_to_string(src.join(file)).map_err(|e| e.to_string())?;
            // A file's unit tests (`#[cfg(test)] mod tests`, at its end) import the file itself.
            let code = text.split("#[cfg(test)]").next().unwrap_or("");
            for path in paths_in(&strip_comments(code)) {
                if let Some((target, named)) = resolve(&modules, module, &path)
                    && target != *file
                {
                    edges
                        .entry((file.clone(), target))
                        .or_default()
                        .insert(named);
                }
            }
        }
        Ok(Self { modules, edges })
    }

    /// The strongly connected components of more than one file (Tarjan).
    fn cycles(&self) -> Vec<Vec<String>> {
        let files: Vec<&String> = self.modules.values().collect();
        let index_of: BTreeMap<&String, usize> =
            files.iter().enumerate().map(|(i, f)| (*f, i)).collect();
        let mut next: Vec<Vec<usize>> = vec![Vec::new(); files.len()];
        for (from, to) in self.edges.keys() {
            if let (Some(a), Some(b)) = (index_of.get(from), index_of.get(to)) {
                next[*a].push(*b);
            }
        }
        let mut t = Tarjan {
            next: &next,
            index: vec![None; files.len()],
            low: vec![0; files.len()],
            on_stack: vec![false; files.len()],
            stack: Vec::new(),
            counter: 0,
            components: Vec::new(),
        };
        for v in 0..files.len() {
            if t.index[v].is_none() {
                t.visit(v);
            }
        }
        t.components
            .into_iter()
            .filter(|c| c.len() > 1)
            .map(|c| {
                let mut names: Vec<String> = c.into_iter().map(|i| files[i].clone()).collect();
                names.sort();
                names
            })
            .collect()
    }

    fn edges_within(&self, cycle: &[String]) -> Vec<(String, String, Vec<String>)> {
        self.edges
            .iter()
            .filter(|((a, b), _)| cycle.contains(a) && cycle.contains(b))
            .map(|((a, b), n)| (a.clone(), b.clone(), n.iter().cloned().collect()))
            .collect()
    }
}

struct Tarjan<'a> {
    next: &'a [Vec<usize>],
    index: Vec<Option<usize>>,
    low: Vec<usize>,
    on_stack: Vec<bool>,
    stack: Vec<usize>,
    counter: usize,
    components: Vec<Vec<usize>>,
}

impl Tarjan<'_> {
    fn visit(&mut self, v: usize) {
        self.index[v] = Some(self.counter);
        self.low[v] = self.counter;
        self.counter += 1;
        self.stack.push(v);
        self.on_stack[v] = true;
        for &w in &self.next[v] {
            match self.index[w] {
                None => {
                    self.visit(w);
                    self.low[v] = self.low[v].min(self.low[w]);
                }
                Some(i) if self.on_stack[w] => self.low[v] = self.low[v].min(i),
                Some(_) => {}
            }
        }
        if Some(self.low[v]) == self.index[v] {
            let mut component = Vec::new();
            while let Some(w) = self.stack.pop() {
                self.on_stack[w] = false;
                component.push(w);
                if w == v {
                    break;
                }
            }
            self.components.push(component);
        }
    }
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for entry in entries {
        let path = entry.map_err(|e| e.to_string())?.path();
        if path.is_dir() {
            collect(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    Ok(())
}

/// The text without `//` comments (to the end of the line) and without string literals.
fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let mut in_str = false;
        let mut prev = ' ';
        let mut kept = String::new();
        let chars: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            if in_str {
                if c == '"' && prev != '\\' {
                    in_str = false;
                }
            } else if c == '"' {
                in_str = true;
            } else if c == '/' && chars.get(i + 1) == Some(&'/') {
                break;
            } else {
                kept.push(c);
            }
            prev = if prev == '\\' && c == '\\' { ' ' } else { c };
            i += 1;
        }
        out.push_str(&kept);
        out.push('\n');
    }
    out
}

/// Every path of two or more segments (`a::b::C`), with `use` groups expanded
/// (`use a::{b, c::D}` gives `a::b` and `a::c::D`).
fn paths_in(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    // `use` statements, groups expanded.
    let mut rest = text;
    while let Some(i) = find_word(rest, "use") {
        let after = &rest[i + 3..];
        let Some(end) = after.find(';') else { break };
        expand(&after[..end], &mut Vec::new(), &mut out);
        rest = &after[end..];
    }
    // Inline paths.
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let ident_start = |c: char| c.is_alphabetic() || c == '_';
        if ident_start(chars[i])
            && (i == 0
                || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '_' || chars[i - 1] == ':'))
        {
            let mut segments = Vec::new();
            let mut j = i;
            loop {
                let s = j;
                while j < chars.len() && (chars[j].is_alphanumeric() || chars[j] == '_') {
                    j += 1;
                }
                segments.push(chars[s..j].iter().collect::<String>());
                if j + 2 < chars.len()
                    && chars[j] == ':'
                    && chars[j + 1] == ':'
                    && ident_start(chars[j + 2])
                {
                    j += 2;
                } else {
                    break;
                }
            }
            if segments.len() >= 2 {
                out.push(segments);
            }
            i = j.max(i + 1);
        } else {
            i += 1;
        }
    }
    out
}

fn find_word(text: &str, word: &str) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut from = 0;
    while let Some(k) = text[from..].find(word) {
        let i = from + k;
        let before = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        let after = bytes
            .get(i + word.len())
            .is_some_and(|b| b.is_ascii_whitespace());
        if before && after {
            return Some(i);
        }
        from = i + word.len();
    }
    None
}

/// Expands one `use` tree into its paths (prefix + each leaf).
fn expand(tree: &str, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let head: Vec<String> = tree[..open]
            .split("::")
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(str::to_owned)
            .collect();
        let close = tree.rfind('}').unwrap_or(tree.len());
        let inner = &tree[open + 1..close];
        let n = prefix.len();
        prefix.extend(head);
        for part in split_top(inner) {
            expand(part, prefix, out);
        }
        prefix.truncate(n);
    } else {
        let leaf = tree.split(" as ").next().unwrap_or("").trim();
        let mut path = prefix.clone();
        path.extend(
            leaf.split("::")
                .map(str::trim)
                .filter(|s| !s.is_empty() && *s != "*")
                .map(str::to_owned),
        );
        if path.len() >= 2 || path.first().is_some_and(|s| s == "self" || s == "super") {
            out.push(path);
        }
    }
}

/// Splits a group's inside at its top-level commas.
fn split_top(s: &str) -> Vec<&str> {
    let (mut depth, mut start, mut parts) = (0i32, 0, Vec::new());
    for (i, c) in s.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&s[start..]);
    parts
}

/// The file a path from `module` names an item in, and the path as written; `None` for a path
/// outside the crate.
fn resolve(
    modules: &BTreeMap<String, String>,
    module: &str,
    path: &[String],
) -> Option<(String, String)> {
    let mut base: Vec<&str> = if module.is_empty() {
        Vec::new()
    } else {
        module.split("::").collect()
    };
    let mut segments = path.iter().map(String::as_str).peekable();
    match segments.peek().copied() {
        Some("crate") => {
            base.clear();
            segments.next();
        }
        Some("super") => {
            while segments.peek() == Some(&"super") {
                base.pop();
                segments.next();
            }
        }
        Some("self") => {
            segments.next();
        }
        Some(first) => {
            // A child module of this one, named relatively.
            let mut child = base.clone();
            child.push(first);
            if !modules.contains_key(&child.join("::")) {
                return None;
            }
        }
        None => return None,
    }
    let mut full: Vec<&str> = base;
    full.extend(segments);
    // The longest prefix that is a module.
    for n in (0..=full.len()).rev() {
        if let Some(file) = modules.get(&full[..n].join("::")) {
            return Some((file.clone(), path.join("::")));
        }
    }
    None
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A crate written to a temporary folder: (file, text) pairs under `src/`.
    fn graph_of(name: &str, files: &[(&str, &str)]) -> Graph {
        let dir = std::env::temp_dir().join(format!("xtask-imports-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for (file, text) in files {
            let path = dir.join(file);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, text).unwrap();
        }
        let g = Graph::read(&dir).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        g
    }

    #[test]
    fn a_child_naming_its_parent_that_imports_it_is_a_cycle() {
        let g = graph_of(
            "cycle",
            &[
                ("lib.rs", "pub mod views;\n"),
                (
                    "views/mod.rs",
                    "pub mod time;\nuse time::TimeView;\npub const RED: u8 = 1;\n",
                ),
                (
                    "views/time.rs",
                    "// crate::lib is a comment\nuse super::RED;\npub struct TimeView;\n",
                ),
            ],
        );
        assert_eq!(
            g.cycles(),
            vec![vec!["views/mod.rs".to_owned(), "views/time.rs".to_owned()]]
        );
    }

    #[test]
    fn groups_inline_paths_and_tests_resolve_one_way() {
        let g = graph_of(
            "tree",
            &[
                ("lib.rs", "pub mod a;\npub mod b;\npub mod theme;\n"),
                (
                    "a.rs",
                    "use crate::{b::{B, self}, theme::RED as R};\nfn f() { crate::theme::BLUE; }\n",
                ),
                (
                    "b.rs",
                    "pub struct B;\nfn g() { let s = \"crate::a::X\"; }\n#[cfg(test)]\nmod tests { use super::*; use crate::a; }\n",
                ),
                (
                    "theme.rs",
                    "pub const RED: u8 = 1;\npub const BLUE: u8 = 2;\n",
                ),
            ],
        );
        assert!(g.cycles().is_empty());
        let edges: Vec<(String, String)> = g.edges.keys().cloned().collect();
        assert_eq!(
            edges,
            vec![
                ("a.rs".to_owned(), "b.rs".to_owned()),
                ("a.rs".to_owned(), "theme.rs".to_owned())
            ]
        );
    }
}
