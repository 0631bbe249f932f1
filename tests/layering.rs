//! The crates' modules are layered: within each crate of the workspace, the module imports
//! (`use crate::…`, `crate::…::` paths, `super::…`) form no circle. A parent module's use of its
//! own children (and theirs of the plain types it declares) is not counted: that is how a module
//! tree is built, not a circle between concerns. Comments and `#[cfg(test)]` modules are left out.
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The module path of a source file below `src` (`lib.rs` and `main.rs` are the root, "").
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts.join("::")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The source without comments and without what follows a `#[cfg(test)]` line (the test module,
/// which the project keeps at the end of a file).
fn code_of(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]") {
            break;
        }
        let code = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        out.push_str(code);
        out.push('\n');
    }
    out
}

/// Module paths named after `prefix` in `code` (`crate::a::b::{c, d}` gives `a::b`, `a::b::c`, …;
/// the caller keeps the longest prefix that is a module).
fn named_paths(code: &str, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let before = rest[..i].chars().last();
        rest = &rest[i + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let path: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
            .collect();
        let path = path.trim_end_matches(':').to_string();
        if !path.is_empty() {
            out.push(path);
        }
    }
    out
}

/// The longest prefix of `path` (a `::` path) that is one of `modules`.
fn resolve(path: &str, modules: &BTreeSet<String>) -> Option<String> {
    let parts: Vec<&str> = path.split("::").collect();
    (1..=parts.len())
        .rev()
        .map(|n| parts[..n].join("::"))
        .find(|m| modules.contains(m))
}

/// Whether `a` is `b` or one of its ancestors (or descendants).
fn related(a: &str, b: &str) -> bool {
    let under = |x: &str, y: &str| x.is_empty() || y == x || y.starts_with(&format!("{x}::"));
    under(a, b) || under(b, a)
}

/// The import edges between the modules of the crate whose sources are in `src`.
fn edges(src: &Path) -> (BTreeSet<String>, BTreeMap<String, BTreeSet<String>>) {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let modules: BTreeSet<String> = files.iter().map(|f| module_of(src, f)).collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let m = module_of(src, f);
        let code = code_of(&std::fs::read_to_string(f).unwrap());
        let mut targets = Vec::new();
        for p in named_paths(&code, "crate::") {
            targets.extend(resolve(&p, &modules));
        }
        for p in named_paths(&code, "super::") {
            // `super::super::a` climbs two levels from the module's parent's parent.
            let mut base: Vec<&str> = m.split("::").filter(|x| !x.is_empty()).collect();
            base.pop();
            let mut rest = p.as_str();
            while let Some(r) = rest.strip_prefix("super::") {
                base.pop();
                rest = r;
            }
            let full = base
                .into_iter()
                .chain(rest.split("::"))
                .collect::<Vec<_>>()
                .join("::");
            targets.extend(resolve(&full, &modules));
        }
        for t in targets {
            if !related(&m, &t) {
                graph.entry(m.clone()).or_default().insert(t);
            }
        }
    }
    (modules, graph)
}

/// The strongly connected components of more than one module (Tarjan's algorithm).
fn circles(
    modules: &BTreeSet<String>,
    graph: &BTreeMap<String, BTreeSet<String>>,
) -> Vec<Vec<String>> {
    struct State<'a> {
        graph: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        next: usize,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a str) {
        s.index.insert(v, s.next);
        s.low.insert(v, s.next);
        s.next += 1;
        s.stack.push(v);
        s.on.insert(v);
        if let Some(ws) = s.graph.get(v) {
            for w in ws {
                let w = w.as_str();
                if !s.index.contains_key(w) {
                    visit(s, w);
                    let lw = s.low[w];
                    let lv = s.low.get_mut(v).unwrap();
                    *lv = (*lv).min(lw);
                } else if s.on.contains(w) {
                    let iw = s.index[w];
                    let lv = s.low.get_mut(v).unwrap();
                    *lv = (*lv).min(iw);
                }
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on.remove(w);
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
        on: BTreeSet::new(),
        next: 0,
        out: Vec::new(),
    };
    for m in modules {
        if !s.index.contains_key(m.as_str()) {
            visit(&mut s, m.as_str());
        }
    }
    s.out
}

#[test]
fn no_crate_has_an_import_circle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut crates: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    crates.push(root.join("src"));
    crates.push(root.join("python/src"));
    crates.sort();
    let mut found = Vec::new();
    let mut total_edges = 0;
    for src in &crates {
        let (modules, graph) = edges(src);
        total_edges += graph.values().map(BTreeSet::len).sum::<usize>();
        for c in circles(&modules, &graph) {
            found.push(format!("{}: {}", src.display(), c.join(" ↔ ")));
        }
    }
    // The scan must see the imports for its verdict to mean anything.
    assert!(total_edges > 100, "only {total_edges} import edges found");
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
}

#[test]
fn the_scan_finds_a_circle_where_there_is_one() {
    let dir = std::env::temp_dir().join(format!("lsms-layering-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("inner")).unwrap();
    std::fs::write(src.join("lib.rs"), "mod a;\nmod b;\nmod inner;\n").unwrap();
    std::fs::write(
        src.join("a.rs"),
        "use crate::b::Thing;\n// crate::c is a comment\n",
    )
    .unwrap();
    std::fs::write(
        src.join("b.rs"),
        "pub struct Thing;\nfn f() { crate::inner::x::g(); }\n",
    )
    .unwrap();
    std::fs::write(src.join("inner/mod.rs"), "pub mod x;\n").unwrap();
    std::fs::write(
        src.join("inner/x.rs"),
        "pub fn g() { super::super::a::h(); }\n#[cfg(test)]\nmod tests { use crate::b; }\n",
    )
    .unwrap();
    let (modules, graph) = edges(&src);
    let found = circles(&modules, &graph);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(
        found,
        vec![vec!["a".to_string(), "b".into(), "inner::x".into()]]
    );
}
