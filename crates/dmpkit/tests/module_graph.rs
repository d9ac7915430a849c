//! The core's module graph has no cycles (docs/MODEL.md §1): a module depends on another
//! when its non-test code names `crate::other` or an item the crate root re-exports from
//! it (`crate::Motion` → `motion`). A cycle makes a failure here name its modules.
use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::Path;

/// The non-test source of module `m` (its file and its folder), comments removed.
fn source(src: &Path, m: &str) -> String {
    let mut text = fs::read_to_string(src.join(format!("{m}.rs"))).unwrap();
    if let Ok(dir) = fs::read_dir(src.join(m)) {
        for e in dir.flatten() {
            text += &fs::read_to_string(e.path()).unwrap_or_default();
        }
    }
    if let Some(i) = text.find("#[cfg(test)]\nmod tests") {
        text.truncate(i);
    }
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The identifiers that follow each `crate::` in `text`.
fn crate_paths(text: &str) -> Vec<&str> {
    text.split("crate::")
        .skip(1)
        .map(|rest| {
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(rest.len());
            &rest[..end]
        })
        .collect()
}

/// Module → the modules it depends on.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mods: BTreeSet<String> = fs::read_dir(&src)
        .unwrap()
        .flatten()
        .filter_map(|e| {
            e.file_name()
                .to_str()?
                .strip_suffix(".rs")
                .map(String::from)
        })
        .filter(|m| m != "lib")
        .collect();
    // `pub use module::{A, B};` in lib.rs: re-exported names
    let lib = fs::read_to_string(src.join("lib.rs")).unwrap();
    let mut reexport = BTreeMap::new();
    for stmt in lib.split("pub use ").skip(1) {
        let stmt = stmt.split(';').next().unwrap_or("");
        if let Some((m, names)) = stmt.split_once("::") {
            for n in names.split(|c: char| !(c.is_alphanumeric() || c == '_')) {
                if !n.is_empty() {
                    reexport.insert(n.to_string(), m.trim().to_string());
                }
            }
        }
    }
    mods.iter()
        .map(|m| {
            let text = source(&src, m);
            let deps = crate_paths(&text)
                .into_iter()
                .filter_map(|p| {
                    if mods.contains(p) {
                        Some(p.to_string())
                    } else {
                        reexport.get(p).cloned()
                    }
                })
                .filter(|d| d != m)
                .collect();
            (m.clone(), deps)
        })
        .collect()
}

/// A cycle through `m`, if any (depth-first search).
fn cycle_from(
    g: &BTreeMap<String, BTreeSet<String>>,
    path: &mut Vec<String>,
    done: &mut BTreeSet<String>,
) -> Option<Vec<String>> {
    let m = path.last().unwrap().clone();
    for d in g.get(&m).into_iter().flatten() {
        if let Some(i) = path.iter().position(|p| p == d) {
            let mut c = path[i..].to_vec();
            c.push(d.clone());
            return Some(c);
        }
        if done.contains(d) {
            continue;
        }
        path.push(d.clone());
        if let Some(c) = cycle_from(g, path, done) {
            return Some(c);
        }
        path.pop();
    }
    done.insert(m);
    None
}

#[test]
fn the_module_graph_has_no_cycles() {
    let g = graph();
    let mut done = BTreeSet::new();
    for m in g.keys() {
        if let Some(c) = cycle_from(&g, &mut vec![m.clone()], &mut done) {
            panic!("module cycle: {}", c.join(" → "));
        }
    }
    // the parser finds what it must: the trait sits below the kinds that implement it
    assert!(
        g["dmp"].contains("motion") && g["pose"].contains("motion"),
        "{g:?}"
    );
    assert!(g["motion"].contains("trajectory"), "{g:?}");
}
