//! The runner's layers, read off its sources: commands (`src/cli.rs`, `src/commands/*.rs`) sit
//! on the library (every other module), which never reaches up into a front end; no command
//! uses another (they may share the options of `commands/mod.rs`); command-line parsing (clap)
//! stays in the front end. Prints the module graph.

use std::collections::BTreeMap;
use std::path::Path;

/// The `crate::NAME` modules a source file mentions (in `use` lines and paths alike).
fn crate_modules(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + "crate::".len()..];
            if let Some(group) = rest.strip_prefix('{') {
                // `use crate::{a, b::c}`
                let inner = group.split('}').next().unwrap_or("");
                out.extend(
                    inner
                        .split(',')
                        .map(|p| p.trim().split("::").next().unwrap_or("").to_string())
                        .filter(|m| !m.is_empty()),
                );
            } else {
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() {
                    out.push(name);
                }
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

fn sources(dir: &Path) -> BTreeMap<String, String> {
    let mut files = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "rs") {
            let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
            files.insert(stem, std::fs::read_to_string(&p).unwrap());
        }
    }
    files
}

#[test]
fn commands_sit_on_the_library_and_not_on_each_other() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let library: BTreeMap<String, String> = sources(&src)
        .into_iter()
        .filter(|(name, _)| !["cli", "main", "lib"].contains(&name.as_str()))
        .collect();
    let commands: BTreeMap<String, String> = sources(&src.join("commands"))
        .into_iter()
        .filter(|(name, _)| name != "mod")
        .collect();
    assert!(
        library.len() >= 20 && commands.len() >= 9,
        "sources not found"
    );
    let mut problems = Vec::new();
    println!("library module -> library modules it uses");
    for (name, text) in &library {
        let uses = crate_modules(text);
        for m in &uses {
            if m == "commands" || m == "cli" {
                problems.push(format!(
                    "library module {name} uses the front end crate::{m}"
                ));
            } else if !library.contains_key(m) {
                problems.push(format!("{name}: crate::{m} is not a library module"));
            }
        }
        if text.contains("clap::") {
            problems.push(format!("library module {name} parses command lines (clap)"));
        }
        println!("  {name} -> {}", uses.join(", "));
    }
    println!("command -> library modules it uses");
    for (name, text) in &commands {
        let uses = crate_modules(text);
        for m in &uses {
            // `crate::commands::X`: the options shared by commands (in commands/mod.rs).
            if !library.contains_key(m) && m != "commands" {
                problems.push(format!(
                    "command {name} uses crate::{m}, not a library module"
                ));
            }
        }
        for other in commands.keys() {
            if text.contains(&format!("commands::{other}")) {
                problems.push(format!("command {name} uses the command {other}"));
            }
        }
        if text.contains("super::") {
            problems.push(format!("command {name} reaches a sibling through super::"));
        }
        println!("  {name} -> {}", uses.join(", "));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_reader_sees_every_form_of_a_crate_path() {
    let text = "use crate::render::{Budget, run_passes};\nuse crate::{a, b::c};\n\
                let x = crate::paper::run(); // crate::ignored\n";
    assert_eq!(crate_modules(text), ["a", "b", "paper", "render"]);
}
