//! The module graph of `src/` has no cycle (issue 29): the layers of
//! docs/design.md ("Module layers") hold only while no file reaches, through
//! the files it names, back to itself.
//!
//! The graph is the one `../shared/tools/modcycles.py` builds, file level:
//! an edge from a file to the module file of every `crate::a::b…` and
//! `super::…` path in its code (comments stripped; a `::{…}` group adds one
//! path per item), resolved to the longest prefix that is a module file;
//! the unit tests after a file's first `#[cfg(test)]` may reach anywhere.
//! Its strongly connected groups of more than one file are the cycles.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// A module path: `["chain", "gpu"]` for `src/chain/gpu.rs`, `[]` for the
/// crate roots.
type Mod = Vec<String>;

fn is_word(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The module path of a file relative to `src/`.
fn modpath(rel: &str) -> Mod {
    let stem = rel.strip_suffix(".rs").unwrap_or(rel);
    let mut parts: Mod = stem.split('/').map(str::to_string).collect();
    if parts.last().map(String::as_str) == Some("mod") {
        parts.pop();
    }
    if parts == ["lib"] || parts == ["main"] {
        parts.clear();
    }
    parts
}

/// The text with `/* … */` and then `// …` comments removed (as plain text:
/// a `//` inside a string literal ends the line's code too).
fn strip_comments(src: &str) -> String {
    let mut out = String::with_capacity(src.len());
    let mut rest = src;
    while let Some(k) = rest.find("/*") {
        out.push_str(&rest[..k]);
        match rest[k + 2..].find("*/") {
            Some(e) => rest = &rest[k + 2 + e + 2..],
            None => {
                // an unclosed `/*` is left as it is
                out.push_str(&rest[k..]);
                rest = "";
            }
        }
    }
    out.push_str(rest);
    out.split_inclusive('\n')
        .map(|line| match line.find("//") {
            Some(k) => {
                if line.ends_with('\n') {
                    format!("{}\n", &line[..k])
                } else {
                    line[..k].to_string()
                }
            }
            None => line.to_string(),
        })
        .collect()
}

/// Length of the `\w+` run at the start of `s` (bytes).
fn word_len(s: &str) -> usize {
    s.char_indices()
        .find(|&(_, c)| !is_word(c))
        .map_or(s.len(), |(k, _)| k)
}

/// The paths of `code`: for each `crate::a::b…` or `super::a…` (at a word
/// boundary), `(keyword, [a, b, …], items of a following ::{…} group)`.
fn paths(code: &str) -> Vec<(&'static str, Vec<String>, Vec<Vec<String>>)> {
    let mut found = Vec::new();
    let mut at = 0;
    'scan: while at < code.len() {
        let s = &code[at..];
        let Some(k) = ["crate", "super"].iter().filter_map(|kw| s.find(kw)).min() else {
            break;
        };
        let start = at + k;
        let boundary = code[..start]
            .chars()
            .next_back()
            .is_none_or(|c| !is_word(c));
        let kw = if code[start..].starts_with("crate") {
            "crate"
        } else {
            "super"
        };
        let mut p = start + kw.len();
        if !boundary {
            at = start + 1;
            continue;
        }
        // (::\w+)+
        let mut segs = Vec::new();
        while code[p..].starts_with("::") {
            let w = word_len(&code[p + 2..]);
            if w == 0 {
                break;
            }
            segs.push(code[p + 2..p + 2 + w].to_string());
            p += 2 + w;
        }
        if segs.is_empty() {
            at = start + 1;
            continue 'scan;
        }
        // (::\{([^;]*?)\})?
        let mut items = Vec::new();
        if code[p..].starts_with("::{") {
            let body = &code[p + 3..];
            let close = body.find('}');
            let semi = body.find(';');
            if let Some(c) = close.filter(|&c| semi.is_none_or(|s| s > c)) {
                let group = &body[..c];
                let mut q = 0;
                while q < group.len() {
                    let ch = group[q..].chars().next().unwrap();
                    if !is_word(ch) {
                        q += ch.len_utf8();
                        continue;
                    }
                    // \w+(::\w+)*
                    let mut item = Vec::new();
                    let w = word_len(&group[q..]);
                    item.push(group[q..q + w].to_string());
                    q += w;
                    while group[q..].starts_with("::") {
                        let w = word_len(&group[q + 2..]);
                        if w == 0 {
                            break;
                        }
                        item.push(group[q + 2..q + 2 + w].to_string());
                        q += 2 + w;
                    }
                    items.push(item);
                }
                p += 3 + c + 1;
            }
        }
        found.push((kw, segs, items));
        at = p;
    }
    found
}

/// The module graph of `files` (path relative to `src/` → text): each
/// module's file and the modules it names.
fn graph(
    files: &BTreeMap<String, String>,
) -> (BTreeMap<Mod, String>, BTreeMap<Mod, BTreeSet<Mod>>) {
    let mods: BTreeMap<Mod, String> = files.keys().map(|r| (modpath(r), r.clone())).collect();
    let resolve = |segs: &[String]| -> Option<Mod> {
        (1..=segs.len())
            .rev()
            .map(|i| segs[..i].to_vec())
            .find(|m| mods.contains_key(m))
    };
    let mut edges: BTreeMap<Mod, BTreeSet<Mod>> =
        mods.keys().map(|m| (m.clone(), BTreeSet::new())).collect();
    for (rel, src) in files {
        let me = modpath(rel);
        let mut code = strip_comments(src);
        if let Some(k) = code.find("#[cfg(test)]") {
            code.truncate(k); // unit tests may reach anywhere
        }
        for (kw, segs, items) in paths(&code) {
            let segs: Mod = if kw == "super" {
                let mut s = me[..me.len().saturating_sub(1)].to_vec();
                s.extend(segs);
                s
            } else {
                segs
            };
            let mut groups = vec![segs.clone()];
            for it in items {
                let mut g = segs.clone();
                g.extend(it);
                groups.push(g);
            }
            for g in groups {
                if let Some(t) = resolve(&g) {
                    if t != me && !t.is_empty() {
                        edges.get_mut(&me).unwrap().insert(t);
                    }
                }
            }
        }
    }
    (mods, edges)
}

/// The strongly connected groups of more than one module (Tarjan).
fn cycles(edges: &BTreeMap<Mod, BTreeSet<Mod>>) -> Vec<Vec<Mod>> {
    struct T<'a> {
        edges: &'a BTreeMap<Mod, BTreeSet<Mod>>,
        index: BTreeMap<&'a Mod, usize>,
        low: BTreeMap<&'a Mod, usize>,
        on: BTreeSet<&'a Mod>,
        stack: Vec<&'a Mod>,
        out: Vec<Vec<Mod>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a Mod) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        t.on.insert(v);
        let edges = t.edges;
        for w in &edges[v] {
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if t.on.contains(w) {
                let iw = t.index[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = t.stack.pop().unwrap();
                t.on.remove(w);
                comp.push(w.clone());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                t.out.push(comp);
            }
        }
    }
    let mut t = T {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        on: BTreeSet::new(),
        stack: Vec::new(),
        out: Vec::new(),
    };
    for v in edges.keys() {
        if !t.index.contains_key(v) {
            visit(&mut t, v);
        }
    }
    t.out
}

/// The cycles of `files`, each as its sorted files and the edges within it.
fn cycle_report(files: &BTreeMap<String, String>) -> Vec<(Vec<String>, Vec<String>)> {
    let (mods, edges) = graph(files);
    cycles(&edges)
        .into_iter()
        .map(|comp| {
            let inside: BTreeSet<&Mod> = comp.iter().collect();
            let mut names: Vec<String> = comp.iter().map(|m| mods[m].clone()).collect();
            names.sort();
            let mut within: Vec<String> = comp
                .iter()
                .flat_map(|a| {
                    edges[a]
                        .iter()
                        .filter(|b| inside.contains(b))
                        .map(|b| format!("{} -> {}", mods[a], mods[b]))
                })
                .collect();
            within.sort();
            (names, within)
        })
        .collect()
}

fn read_tree(root: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
    for e in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let p = e.unwrap().path();
        if p.is_dir() {
            read_tree(root, &p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let rel = p
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{rel}: {e}"));
            out.insert(rel, text);
        }
    }
}

fn files(list: &[(&str, &str)]) -> BTreeMap<String, String> {
    list.iter()
        .map(|(p, s)| (p.to_string(), s.to_string()))
        .collect()
}

/// No file of `src/` reaches itself through the modules it names.
#[test]
fn module_graph_is_acyclic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut src = BTreeMap::new();
    read_tree(&root, &root, &mut src);
    assert!(src.len() > 50, "read only {} files of src/", src.len());
    let found = cycle_report(&src);
    let text: Vec<String> = found
        .iter()
        .map(|(names, within)| {
            format!(
                "cycle: {}\n  edges within it:\n    {}",
                names.join(" "),
                within.join("\n    ")
            )
        })
        .collect();
    assert!(
        found.is_empty(),
        "the module graph of src/ has {} cycle(s) ({} files); move the item that closes \
         each to the layer where it belongs (docs/design.md, \"Module layers\"):\n{}",
        found.len(),
        found.iter().map(|c| c.0.len()).sum::<usize>(),
        text.join("\n")
    );
}

/// A module path from `a::b` (`""`: the crate root).
fn m(path: &str) -> Mod {
    path.split("::")
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect()
}

/// The scan finds the cycles it should, and only those: `crate::` and
/// `super::` paths, `::{…}` groups, comments and unit tests.
#[test]
fn cycle_check_finds_cycles() {
    // a → b → a::inner → a through group items and super:: paths, c ↔ a;
    // d only names others; a comment and the unit tests name without an edge
    let src = files(&[
        ("lib.rs", "pub mod a; pub mod b; pub mod c; pub mod d;"),
        (
            "a/mod.rs",
            "use crate::c::{x, b_ref};\nuse crate::b::{Thing, other::Y};\n",
        ),
        (
            "a/inner.rs",
            "use super::super::d::Z; fn f() { super::helper() }",
        ),
        (
            "b.rs",
            "use crate::a::inner::W; // crate::d::Q\n/* crate::c::R */",
        ),
        (
            "c.rs",
            "use crate::a::A;\n#[cfg(test)]\nmod tests { use crate::d::B; }",
        ),
        (
            "d.rs",
            "fn g() { let _ = crate::a; let _ = $crate::b::m!(); use crate::{c, d}; }",
        ),
    ]);
    let (_, edges) = graph(&src);
    let set = |l: &[&str]| -> BTreeSet<Mod> { l.iter().map(|p| m(p)).collect() };
    assert_eq!(edges[&m("a")], set(&["c", "b"]));
    // `super::super::d` resolves no further than `a`, as `super::helper`
    assert_eq!(edges[&m("a::inner")], set(&["a"]));
    assert_eq!(edges[&m("b")], set(&["a::inner"]));
    assert_eq!(edges[&m("c")], set(&["a"]));
    // `crate::{…}` names no module (as modcycles.py reads it)
    assert_eq!(edges[&m("d")], set(&["a", "b"]));
    assert!(edges[&m("")].is_empty());
    let found = cycle_report(&src);
    assert_eq!(found.len(), 1, "{found:?}");
    let (names, within) = &found[0];
    assert_eq!(
        names,
        &["a/inner.rs", "a/mod.rs", "b.rs", "c.rs"].map(String::from),
        "{within:?}"
    );
    assert!(
        within.contains(&"b.rs -> a/inner.rs".to_string()),
        "{within:?}"
    );
    // without the edges back from b and c there is none
    let mut acyclic = src.clone();
    acyclic.insert("b.rs".into(), "// crate::a".into());
    acyclic.insert("c.rs".into(), "use crate::b::B;".into());
    assert!(
        cycle_report(&acyclic).is_empty(),
        "{:?}",
        cycle_report(&acyclic)
    );
}

/// Issue 29, item 2: a model's data is declared in its own Rust file. No
/// build script turns data files into Rust, and no `.toml` lives under
/// `src/` (a `.toml` there would be data read as code).
#[test]
fn models_declare_their_data_in_their_own_rust_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    assert!(
        !root.join("build.rs").exists(),
        "build.rs is back: declare a model's data in its .rs file instead"
    );
    let mut src = BTreeMap::new();
    read_tree(&root.join("src"), &root.join("src"), &mut src);
    fn tomls(dir: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).expect("read src/").flatten() {
            let p = e.path();
            if p.is_dir() {
                tomls(&p, out);
            } else if p.extension().is_some_and(|x| x == "toml") {
                out.push(p.display().to_string());
            }
        }
    }
    let mut found = Vec::new();
    tomls(&root.join("src"), &mut found);
    assert!(found.is_empty(), "data files under src/: {found:?}");
    // every model file declares its parameters and its description itself
    let models: Vec<_> = src
        .iter()
        .filter(|(k, _)| k.starts_with("models/") && !k.ends_with("mod.rs"))
        .collect();
    assert!(models.len() >= 11, "{:?}", src.keys().collect::<Vec<_>>());
    for (name, text) in models {
        let params = text.contains("crate::params! {") || text.contains("lifemod_hill_params! {");
        assert!(params, "{name} declares no parameters");
        if name != "models/lifemod_common.rs" {
            assert!(
                text.contains("static INFO: ModelInfo = ModelInfo {"),
                "{name} declares no INFO"
            );
        }
    }
}
