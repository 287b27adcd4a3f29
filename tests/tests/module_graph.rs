//! Keeps the libraries' module structure honest (`docs/architecture.md`): no two files of a crate
//! import each other, directly or around a circle, and no file grows past its size limit.
//!
//! The import graph is built from the source text, not the compiler: comments and literals are
//! stripped, `mod` declarations map modules to files (`foo.rs` or `foo/mod.rs`, inline
//! `mod x { .. }` stays in its file), and every `crate::`/`super::`/`self::` path in `use`
//! trees and in code is resolved to the file that defines the item.
//!
//! Re-exports: a `pub use` (any visibility) of a module's own descendant is a facade, not an
//! import, so a `mod.rs` or `lib.rs` may re-export its children. The facade is transparent: a
//! file that names the re-exported item through the parent imports the file that defines it,
//! not the parent. Everything else counts: a child using an item its parent defines imports
//! the parent, and a parent's private `use` of a child or a child path in its code imports the
//! child. An inline `#[cfg(test)] mod` is a node of its own (`file.rs (tests)`): nothing
//! imports it, so its imports are checked but cannot close a circle through its file.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The most lines any library or xtask source file may have.
const MAX_LINES: usize = 800;
/// The stricter limit under `crates/jkr-contact/src/engine/`, the physics hot path.
const MAX_LINES_ENGINE: usize = 500;
const ENGINE_DIR: &str = "crates/jkr-contact/src/engine/";

type Graph = BTreeMap<String, BTreeSet<String>>;

// ---------------------------------------------------------------- the cycle finder

/// The strongly connected components with more than one node (Tarjan), each sorted: every such
/// component is a set of files that import each other around at least one circle.
fn cyclic_components(graph: &Graph) -> Vec<Vec<String>> {
    struct State<'g> {
        graph: &'g Graph,
        index: BTreeMap<&'g str, usize>,
        low: BTreeMap<&'g str, usize>,
        stack: Vec<&'g str>,
        on_stack: BTreeSet<&'g str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'g>(s: &mut State<'g>, v: &'g str) {
        let i = s.index.len();
        s.index.insert(v, i);
        s.low.insert(v, i);
        s.stack.push(v);
        s.on_stack.insert(v);
        for w in s.graph.get(v).into_iter().flatten() {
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
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = s.stack.pop().unwrap();
                s.on_stack.remove(w);
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.out.push(comp);
            }
        }
    }
    let mut s = State {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.out.sort();
    s.out
}

/// One concrete circle through `start` inside `component` (breadth-first, so a shortest one),
/// as the list of files, `start` first and last.
fn circle_through(graph: &Graph, component: &[String], start: &str) -> Vec<String> {
    let inside: BTreeSet<&str> = component.iter().map(String::as_str).collect();
    let mut came_from: BTreeMap<&str, &str> = BTreeMap::new();
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(v) = queue.pop_front() {
        for w in graph.get(v).into_iter().flatten() {
            let w = w.as_str();
            if w == start {
                let mut path = vec![start.to_string()];
                let mut at = v;
                while at != start {
                    path.push(at.to_string());
                    at = came_from[at];
                }
                path.push(start.to_string());
                path.reverse();
                return path;
            }
            if inside.contains(w) && !came_from.contains_key(w) {
                came_from.insert(w, v);
                queue.push_back(w);
            }
        }
    }
    unreachable!("a strongly connected component has a circle through each of its nodes")
}

/// Every circle of the graph, one per cyclic component, as "a -> b -> a" lines.
fn describe_cycles(graph: &Graph) -> Vec<String> {
    cyclic_components(graph)
        .iter()
        .map(|comp| circle_through(graph, comp, &comp[0]).join(" -> "))
        .collect()
}

// ---------------------------------------------------------------- the lexer

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    /// `::`
    Path,
    /// Any other punctuation character.
    Punct(char),
}

/// The tokens of a Rust source file without comments, string/char literals and lifetimes.
fn lex(src: &str) -> Vec<Tok> {
    let c: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    let n = c.len();
    while i < n {
        let ch = c[i];
        let next = c.get(i + 1).copied();
        if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && next == Some('/') {
            while i < n && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && next == Some('*') {
            let mut depth = 0;
            while i < n {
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
                    i += 1;
                }
            }
        } else if ch == '"' {
            i = skip_string(&c, i + 1);
        } else if (ch == 'r' || ch == 'b')
            && matches!(next, Some('"') | Some('#') | Some('r') | Some('\''))
            && raw_or_byte_literal_end(&c, i).is_some()
        {
            i = raw_or_byte_literal_end(&c, i).unwrap();
        } else if ch == '\'' {
            // A char literal ('x', '\n', '\u{..}') or a lifetime ('a): skip either.
            if next == Some('\\') {
                i += 3;
                while i < n && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                i += 1;
                while i < n && (c[i].is_alphanumeric() || c[i] == '_') {
                    i += 1;
                }
            }
        } else if ch.is_alphabetic() || ch == '_' {
            let start = i;
            while i < n && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            out.push(Tok::Ident(c[start..i].iter().collect()));
        } else if ch.is_ascii_digit() {
            while i < n && (c[i].is_alphanumeric() || c[i] == '_' || c[i] == '.') {
                // Stop before a method call or a range on a literal (`1.max(..)`, `0..n`).
                if c[i] == '.' && !c.get(i + 1).is_some_and(|d| d.is_ascii_digit()) {
                    break;
                }
                i += 1;
            }
        } else if ch == ':' && next == Some(':') {
            out.push(Tok::Path);
            i += 2;
        } else {
            out.push(Tok::Punct(ch));
            i += 1;
        }
    }
    out
}

/// Index after the closing quote of a normal string whose body starts at `i`.
fn skip_string(c: &[char], mut i: usize) -> usize {
    while i < c.len() {
        match c[i] {
            '\\' => i += 2,
            '"' => return i + 1,
            _ => i += 1,
        }
    }
    i
}

/// End of a literal starting at `i` with `r"`, `r#"`, `b"`, `br"`, `b'x'`; `None` when the
/// `r`/`b` there starts an identifier instead.
fn raw_or_byte_literal_end(c: &[char], i: usize) -> Option<usize> {
    let mut j = i;
    if c[j] == 'b' {
        j += 1;
        match c.get(j) {
            Some('"') => return Some(skip_string(c, j + 1)),
            Some('\'') => {
                let mut k = j + 1;
                if c.get(k) == Some(&'\\') {
                    k += 2;
                } else {
                    k += 1;
                }
                while k < c.len() && c[k] != '\'' {
                    k += 1;
                }
                return Some(k + 1);
            }
            Some('r') => {}
            _ => return None,
        }
    }
    if c.get(j) != Some(&'r') {
        return None;
    }
    j += 1;
    let mut hashes = 0;
    while c.get(j) == Some(&'#') {
        hashes += 1;
        j += 1;
    }
    if c.get(j) != Some(&'"') {
        return None;
    }
    j += 1;
    while j < c.len() {
        if c[j] == '"' && (1..=hashes).all(|h| c.get(j + h) == Some(&'#')) {
            return Some(j + 1 + hashes);
        }
        j += 1;
    }
    Some(j)
}

// ---------------------------------------------------------------- modules and paths

/// A module path from the crate root, e.g. `["sweep", "store"]`.
type ModPath = Vec<String>;

/// What one file contributes: its inline and file modules, `use` bindings and path uses.
#[derive(Debug, Default)]
struct Crate {
    /// Every module, with the file that holds it.
    module_file: BTreeMap<ModPath, PathBuf>,
    /// Per module: name -> (absolute target path, is a re-export of a descendant).
    bindings: BTreeMap<ModPath, BTreeMap<String, (ModPath, bool)>>,
    /// Raw references: (module the reference is in, absolute path it names).
    references: Vec<(ModPath, ModPath)>,
}

/// Reads the module tree from `root_file` (lib.rs, main.rs or a bin/ file) and everything in it.
fn read_crate(root_file: &Path) -> Crate {
    let mut krate = Crate::default();
    let mut pending = vec![(Vec::new(), root_file.to_path_buf(), true)];
    while let Some((module, file, is_mod_rs)) = pending.pop() {
        let src = std::fs::read_to_string(&file)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", file.display()));
        krate.module_file.insert(module.clone(), file.clone());
        let dir = if is_mod_rs {
            file.parent().unwrap().to_path_buf()
        } else {
            file.with_extension("")
        };
        for child in scan_file(&lex(&src), &module, &file, &mut krate) {
            let name = child.last().unwrap().clone();
            let flat = dir.join(format!("{name}.rs"));
            let nested = dir.join(&name).join("mod.rs");
            let (path, mod_rs) = if flat.is_file() {
                (flat, false)
            } else if nested.is_file() {
                (nested, true)
            } else {
                panic!("{}: mod {name}; has no file", file.display());
            };
            pending.push((child, path, mod_rs));
        }
    }
    krate
}

/// Records the modules, bindings and references of one file's tokens; returns the modules it
/// declares with `mod name;` (to be read from their own files).
fn scan_file(toks: &[Tok], file_module: &ModPath, file: &Path, krate: &mut Crate) -> Vec<ModPath> {
    let mut file_children = Vec::new();
    // Inline modules open at a brace depth: (module path, depth inside its braces).
    let mut stack: Vec<(ModPath, usize)> = vec![(file_module.clone(), 0)];
    let mut depth = 0usize;
    let mut i = 0;
    while i < toks.len() {
        let module = stack.last().unwrap().0.clone();
        match &toks[i] {
            Tok::Punct('{') => {
                depth += 1;
                i += 1;
            }
            Tok::Punct('}') => {
                if stack.len() > 1 && stack.last().unwrap().1 == depth {
                    stack.pop();
                }
                depth = depth.saturating_sub(1);
                i += 1;
            }
            Tok::Ident(w) if w == "mod" => {
                let (Some(Tok::Ident(name)), Some(next)) = (toks.get(i + 1), toks.get(i + 2))
                else {
                    i += 1;
                    continue;
                };
                let mut child = module.clone();
                child.push(name.clone());
                match next {
                    Tok::Punct(';') => file_children.push(child),
                    Tok::Punct('{') => {
                        depth += 1;
                        let node = if is_cfg_test_before(toks, i) {
                            PathBuf::from(format!("{} (tests)", file.display()))
                        } else {
                            file.to_path_buf()
                        };
                        krate.module_file.insert(child.clone(), node);
                        stack.push((child, depth));
                    }
                    _ => {}
                }
                i += 3;
            }
            Tok::Ident(w) if w == "use" => {
                let public = is_pub_before(toks, i);
                let end = (i..toks.len())
                    .find(|&j| toks[j] == Tok::Punct(';'))
                    .unwrap_or(toks.len());
                let mut leaves = Vec::new();
                use_tree(&toks[i + 1..end], Vec::new(), &mut leaves);
                for (path, alias) in leaves {
                    let Some(abs) = absolute(&module, &path) else {
                        continue;
                    };
                    let descendant = abs.len() > module.len() && abs.starts_with(&module);
                    if let Some(alias) = alias {
                        krate
                            .bindings
                            .entry(module.clone())
                            .or_default()
                            .insert(alias, (abs.clone(), public && descendant));
                    }
                    if !(public && descendant) {
                        krate.references.push((module.clone(), abs));
                    }
                }
                i = end;
            }
            Tok::Ident(w) if w == "crate" || w == "super" || w == "self" => {
                // A path in code (`crate::a::f()`, `super::X`); `self` alone is the receiver.
                let mut path = vec![w.clone()];
                let mut j = i + 1;
                while toks.get(j) == Some(&Tok::Path) {
                    match toks.get(j + 1) {
                        Some(Tok::Ident(seg)) => {
                            path.push(seg.clone());
                            j += 2;
                        }
                        _ => break,
                    }
                }
                if path.len() > 1 {
                    if let Some(abs) = absolute(&module, &path) {
                        krate.references.push((module.clone(), abs));
                    }
                }
                i = j.max(i + 1);
            }
            Tok::Ident(_) if i > 0 && toks[i - 1] == Tok::Path => {
                i += 1;
            }
            Tok::Ident(w) if toks.get(i + 1) == Some(&Tok::Path) => {
                // A relative path in code whose first segment is a module name (`store::f()`):
                // resolved later, only if that name is a child module of this one.
                let mut path = vec![w.clone()];
                let mut j = i + 1;
                while toks.get(j) == Some(&Tok::Path) {
                    match toks.get(j + 1) {
                        Some(Tok::Ident(seg)) => {
                            path.push(seg.clone());
                            j += 2;
                        }
                        _ => break,
                    }
                }
                let mut abs = module.clone();
                abs.extend(path);
                krate.references.push((module.clone(), abs));
                i = j;
            }
            _ => i += 1,
        }
    }
    file_children
}

/// Whether the item at `i` is preceded by `#[cfg(test)]` (possibly with `pub` or `pub(..)`).
fn is_cfg_test_before(toks: &[Tok], mut i: usize) -> bool {
    if is_pub_before(toks, i) {
        i -= 1;
        while toks[i] != Tok::Ident("pub".into()) {
            i -= 1;
        }
    }
    let attr = [
        Tok::Punct('#'),
        Tok::Punct('['),
        Tok::Ident("cfg".into()),
        Tok::Punct('('),
        Tok::Ident("test".into()),
        Tok::Punct(')'),
        Tok::Punct(']'),
    ];
    i >= attr.len() && toks[i - attr.len()..i] == attr
}

/// Whether the `use` at `i` is preceded by a visibility (`pub`, `pub(crate)`, `pub(super)`).
fn is_pub_before(toks: &[Tok], i: usize) -> bool {
    match i.checked_sub(1).map(|j| &toks[j]) {
        Some(Tok::Ident(w)) => w == "pub",
        Some(Tok::Punct(')')) => {
            // pub(crate) / pub(super) / pub(in path)
            let open = (0..i).rev().find(|&j| toks[j] == Tok::Punct('('));
            open.is_some_and(|j| j > 0 && toks[j - 1] == Tok::Ident("pub".into()))
        }
        _ => false,
    }
}

/// Expands a use tree (`a::{b, c::d as e, *}`) into (path, bound name) leaves; a glob binds no
/// name, `self` in braces names the prefix itself.
fn use_tree(toks: &[Tok], prefix: ModPath, out: &mut Vec<(ModPath, Option<String>)>) {
    let mut path = prefix;
    let mut i = 0;
    while i < toks.len() {
        match &toks[i] {
            Tok::Ident(w) if w == "as" => {
                let alias = match toks.get(i + 1) {
                    Some(Tok::Ident(a)) if a != "_" => Some(a.clone()),
                    _ => None,
                };
                out.push((path, alias));
                return;
            }
            Tok::Ident(w) if w == "self" && !path.is_empty() => {
                i += 1;
            }
            Tok::Ident(w) => {
                path.push(w.clone());
                i += 1;
            }
            Tok::Path => i += 1,
            Tok::Punct('*') => {
                out.push((path, None));
                return;
            }
            Tok::Punct('{') => {
                // Split the braces' content at top-level commas.
                let mut depth = 0;
                let mut start = i + 1;
                for j in i..toks.len() {
                    match toks[j] {
                        Tok::Punct('{') => depth += 1,
                        Tok::Punct('}') => {
                            depth -= 1;
                            if depth == 0 {
                                if start < j {
                                    use_tree(&toks[start..j], path.clone(), out);
                                }
                                return;
                            }
                        }
                        Tok::Punct(',') if depth == 1 => {
                            if start < j {
                                use_tree(&toks[start..j], path.clone(), out);
                            }
                            start = j + 1;
                        }
                        _ => {}
                    }
                }
                return;
            }
            _ => i += 1,
        }
    }
    if let Some(last) = path.last().cloned() {
        out.push((path, Some(last)));
    }
}

/// The absolute module path of `path` as written in `module`, or `None` when it leaves the crate
/// (std, dependencies) or climbs above the root.
fn absolute(module: &ModPath, path: &ModPath) -> Option<ModPath> {
    let mut abs = module.clone();
    let mut rest = path.as_slice();
    match rest.first().map(String::as_str) {
        Some("crate") => {
            abs.clear();
            rest = &rest[1..];
        }
        Some("self") => rest = &rest[1..],
        Some("super") => {
            while rest.first().map(String::as_str) == Some("super") {
                abs.pop()?;
                rest = &rest[1..];
            }
        }
        // Rust 2018: a relative path starts at a name of this module (a child module or a
        // `use` binding); anything else (std, a dependency) is outside the crate. Kept relative
        // here; `resolve` drops what names nothing of this crate.
        Some(_) => {}
        None => return None,
    }
    abs.extend(rest.iter().cloned());
    Some(abs)
}

/// The file that defines what `path` names: the deepest module on it, followed through the
/// re-export bindings of that module; `None` when the path does not start at a module.
fn resolve(krate: &Crate, path: &ModPath, from: &ModPath) -> Option<PathBuf> {
    let mut path = path.clone();
    for _ in 0..32 {
        // The longest prefix that is a module.
        let k = (0..=path.len())
            .rev()
            .find(|&k| krate.module_file.contains_key(&path[..k]))?;
        // A relative path that only matched the module it was written in: not a module path.
        if k == from.len() && path.len() > k && path.starts_with(from) {
            let next = &path[from.len()];
            let bound = krate
                .bindings
                .get(from)
                .is_some_and(|b| b.contains_key(next));
            if !bound {
                return None;
            }
        }
        let module = &path[..k];
        if let Some(name) = path.get(k) {
            if let Some((target, _)) = krate.bindings.get(module).and_then(|b| b.get(name)) {
                let mut next = target.clone();
                next.extend(path[k + 1..].iter().cloned());
                if next != path {
                    path = next;
                    continue;
                }
            }
        }
        return Some(krate.module_file[module].clone());
    }
    panic!("re-export chain too long at {}", path.join("::"))
}

/// The file-to-file import graph of one crate (self-imports dropped), keyed by the paths
/// relative to `root`.
fn import_graph(krate: &Crate, root: &Path) -> Graph {
    let rel = |p: &Path| p.strip_prefix(root).unwrap().display().to_string();
    let mut graph = Graph::new();
    for file in krate.module_file.values() {
        graph.entry(rel(file)).or_default();
    }
    for (from_module, path) in &krate.references {
        let from = &krate.module_file[from_module];
        let Some(to) = resolve(krate, path, from_module) else {
            continue;
        };
        if &to != from {
            graph.entry(rel(from)).or_default().insert(rel(&to));
        }
    }
    graph
}

/// The crate roots under `root`: every `crates/*/src` and `xtask/src` with its lib.rs,
/// main.rs and bin/*.rs.
fn crate_roots(root: &Path) -> Vec<PathBuf> {
    let mut src_dirs: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    src_dirs.push(root.join("xtask/src"));
    src_dirs.sort();
    let mut roots = Vec::new();
    for src in src_dirs {
        for name in ["lib.rs", "main.rs"] {
            if src.join(name).is_file() {
                roots.push(src.join(name));
            }
        }
        if let Ok(bins) = std::fs::read_dir(src.join("bin")) {
            let mut bins: Vec<PathBuf> = bins.map(|e| e.unwrap().path()).collect();
            bins.sort();
            roots.extend(
                bins.into_iter()
                    .filter(|p| p.extension() == Some("rs".as_ref())),
            );
        }
    }
    roots
}

/// Every `.rs` file under `dir`, recursively.
fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension() == Some("rs".as_ref()) {
            out.push(p);
        }
    }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

// ---------------------------------------------------------------- the tests

#[test]
fn no_import_circles_between_files() {
    let root = workspace_root();
    let mut graph = Graph::new();
    for crate_root in crate_roots(&root) {
        for (from, tos) in import_graph(&read_crate(&crate_root), &root) {
            graph.entry(from).or_default().extend(tos);
        }
    }
    // Every file must belong to some module tree, or the graph misses its imports.
    let mut all = Vec::new();
    rs_files(&root.join("xtask/src"), &mut all);
    for e in std::fs::read_dir(root.join("crates")).unwrap() {
        rs_files(&e.unwrap().path().join("src"), &mut all);
    }
    let unreached: Vec<String> = all
        .iter()
        .map(|p| p.strip_prefix(&root).unwrap().display().to_string())
        .filter(|p| !graph.contains_key(p))
        .collect();
    assert!(
        unreached.is_empty(),
        "files in no module tree: {unreached:?}"
    );

    let cycles = describe_cycles(&graph);
    assert!(
        cycles.is_empty(),
        "files that import each other (move the shared item to a file of its own or to the \
         lower of them):\n  {}",
        cycles.join("\n  ")
    );
}

#[test]
fn no_file_exceeds_its_line_limit() {
    let root = workspace_root();
    let mut files = Vec::new();
    rs_files(&root.join("xtask/src"), &mut files);
    for e in std::fs::read_dir(root.join("crates")).unwrap() {
        rs_files(&e.unwrap().path().join("src"), &mut files);
    }
    let mut too_long = Vec::new();
    for file in &files {
        let rel = file.strip_prefix(&root).unwrap().display().to_string();
        let lines = std::fs::read_to_string(file).unwrap().lines().count();
        let limit = if rel.starts_with(ENGINE_DIR) {
            MAX_LINES_ENGINE
        } else {
            MAX_LINES
        };
        if lines > limit {
            too_long.push(format!("{rel}: {lines} lines > {limit}"));
        }
    }
    too_long.sort();
    assert!(
        too_long.is_empty(),
        "files over their line limit (split them): {too_long:?}"
    );
}

fn graph_of(edges: &[(&str, &str)]) -> Graph {
    let mut g = Graph::new();
    for (a, b) in edges {
        g.entry(a.to_string()).or_default().insert(b.to_string());
        g.entry(b.to_string()).or_default();
    }
    g
}

#[test]
fn cycle_finder_finds_a_circle_and_names_its_files() {
    let g = graph_of(&[
        ("lib.rs", "run.rs"),
        ("run.rs", "engine.rs"),
        ("engine.rs", "scene.rs"),
        ("engine.rs", "run.rs"),
        ("scene.rs", "error.rs"),
    ]);
    assert_eq!(
        cyclic_components(&g),
        vec![vec!["engine.rs".to_string(), "run.rs".to_string()]]
    );
    assert_eq!(
        describe_cycles(&g),
        vec!["engine.rs -> run.rs -> engine.rs"]
    );
    // A longer circle is reported whole.
    let g = graph_of(&[("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]);
    assert_eq!(describe_cycles(&g), vec!["a -> b -> c -> a"]);
}

#[test]
fn cycle_finder_accepts_a_graph_without_circles() {
    let g = graph_of(&[
        ("lib.rs", "run.rs"),
        ("lib.rs", "engine.rs"),
        ("run.rs", "engine.rs"),
        ("run.rs", "dynamics.rs"),
        ("engine.rs", "dynamics.rs"),
    ]);
    assert!(cyclic_components(&g).is_empty());
    assert!(describe_cycles(&g).is_empty());
}

/// The source reader on a small crate in a temporary folder: a child using its parent's item
/// imports the parent, a facade re-export does not, and a use through the facade imports the
/// defining file.
#[test]
fn reader_maps_imports_to_files_and_sees_through_reexports() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir_all(src.join("sweep")).unwrap();
    let write = |p: &str, s: &str| std::fs::write(src.join(p), s).unwrap();
    write(
        "lib.rs",
        "//! use crate::b::X; in a comment is not an import\n\
         mod a;\npub mod sweep;\npub use a::Thing;\npub const GIT: &str = \"crate::a::x\";\n",
    );
    write(
        "a.rs",
        "use crate::sweep::{runner::{self, Run}, store};\n\
         pub struct Thing;\n#[cfg(test)]\nmod tests { use super::*; }\n",
    );
    write(
        "sweep/mod.rs",
        "pub mod runner;\npub mod store;\npub use runner::Run;\n",
    );
    write(
        "sweep/runner.rs",
        "pub struct Run;\nfn f() -> &'static str { super::store::NAME; crate::GIT }\n",
    );
    write(
        "sweep/store.rs",
        "pub const NAME: char = '}';\nfn g() { let _ = crate::Thing; }\n\
         #[cfg(test)]\nmod tests { use crate::sweep::runner::Run; }\n",
    );
    let g = import_graph(&read_crate(&src.join("lib.rs")), src);
    let edges = |f: &str| -> Vec<&str> { g[f].iter().map(String::as_str).collect() };
    assert_eq!(
        edges("lib.rs"),
        Vec::<&str>::new(),
        "re-exports are no imports"
    );
    assert_eq!(edges("a.rs"), vec!["sweep/runner.rs", "sweep/store.rs"]);
    assert_eq!(edges("sweep/mod.rs"), Vec::<&str>::new());
    assert_eq!(edges("sweep/runner.rs"), vec!["lib.rs", "sweep/store.rs"]);
    // crate::Thing is a.rs's, through lib.rs's facade.
    assert_eq!(edges("sweep/store.rs"), vec!["a.rs"]);
    assert_eq!(edges("sweep/store.rs (tests)"), vec!["sweep/runner.rs"]);
    assert_eq!(describe_cycles(&g), vec!["a.rs -> sweep/store.rs -> a.rs"]);
}
