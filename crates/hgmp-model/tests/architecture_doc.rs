//! Every repository path that docs/architecture.md names in backticks exists: a file or folder
//! of the repository whose path is it or ends with it (`crates/hgmp-engine/src/host.rs`,
//! `world/mod.rs`, `launch/`). A file moved or renamed without the doc fails here.

use std::fs;
use std::path::Path;

/// Names the doc gives to a mission's runtime files, not to files of the repository.
const RUNTIME_NAMES: &[&str] = &["iox/", "config/iceoryx2.toml"];

/// Every file (`a/b.rs`) and folder (`a/`) of the repository, relative to its root, without
/// build output and version control.
fn entries(root: &Path, rel: &str, out: &mut Vec<String>) {
    let dir = root.join(rel);
    let Ok(read) = fs::read_dir(&dir) else {
        return;
    };
    for e in read.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if rel.is_empty() && (name == "target" || name.starts_with('.')) {
            continue;
        }
        let path = if rel.is_empty() {
            name
        } else {
            format!("{rel}/{name}")
        };
        if e.file_type().is_ok_and(|t| t.is_dir()) {
            out.push(format!("{path}/"));
            entries(root, &path, out);
        } else {
            out.push(path);
        }
    }
}

/// The backticked words of `doc` (outside fenced blocks) that look like paths of the repository:
/// a Rust or Markdown file, a folder (`name/`), or anything under a top-level folder.
fn named_paths(doc: &str, top: &[String]) -> Vec<String> {
    let mut text = String::new();
    let mut fenced = false;
    for line in doc.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            text.push_str(line);
            text.push('\n');
        }
    }
    let pathlike = |w: &str| {
        !w.is_empty()
            && !w.starts_with(['/', '.'])
            && w.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-./".contains(c))
    };
    let mut out: Vec<String> = text
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|w| pathlike(w))
        .filter(|w| {
            w.ends_with(".rs")
                || w.ends_with(".md")
                || w.ends_with('/')
                || top.iter().any(|t| w.starts_with(t.as_str()))
        })
        .filter(|w| !RUNTIME_NAMES.contains(w))
        .map(str::to_owned)
        .collect();
    out.sort();
    out.dedup();
    out
}

#[test]
fn every_path_the_architecture_doc_names_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let doc = fs::read_to_string(root.join("docs/architecture.md")).expect("docs/architecture.md");
    let mut all = Vec::new();
    entries(&root, "", &mut all);
    let top: Vec<String> = all
        .iter()
        .filter(|e| e.ends_with('/') && e.matches('/').count() == 1)
        .cloned()
        .collect();
    let named = named_paths(&doc, &top);
    assert!(named.len() > 20, "too few paths found: {named:?}");
    let exists = |p: &str| {
        let dir = format!("{}/", p.trim_end_matches('/'));
        all.iter().any(|e| {
            e == p || *e == dir || e.ends_with(&format!("/{p}")) || e.ends_with(&format!("/{dir}"))
        })
    };
    let missing: Vec<&String> = named.iter().filter(|p| !exists(p)).collect();
    assert!(
        missing.is_empty(),
        "docs/architecture.md names paths the repository does not have: {missing:?}"
    );
}

#[test]
fn paths_are_told_from_other_words() {
    let top = vec!["crates/".to_owned(), "bin/".to_owned()];
    let doc = "`a/b.rs` `launch/` `bin/hgmp` `hgmp_model::x` `ev/<slot>` `/dev/shm` `iox/`\n\
               ```\n`fenced.rs`\n```\n`x y.rs` `../shared/DESIGN.md` `docs/model.md`";
    assert_eq!(
        named_paths(doc, &top),
        ["a/b.rs", "bin/hgmp", "docs/model.md", "launch/"]
    );
}
