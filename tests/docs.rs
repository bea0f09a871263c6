//! The controller docs work as written: every fenced block of docs/external-controllers.md
//! and docs/wire.md is either a program that is one of the repository's example files
//! verbatim (named by a `<!-- file: PATH -->` line before it; the examples are compiled and
//! run by tests/external_controllers.rs and below), or a shell block that this test runs as
//! written, from a scratch folder that mirrors the repository, with `ARMHIL_DOMAIN` set to a
//! domain of its own and the test venv's `python3` and `pip` first on PATH. After each shell
//! block every plant it ran has reported a complete lockstep run.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use common::hil_process::{finish, Isolation, SERIAL};

const DOCS: [&str; 2] = ["docs/external-controllers.md", "docs/wire.md"];

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fenced block: its language, text and the example file it claims to be.
struct Block {
    doc: &'static str,
    line: usize,
    lang: String,
    text: String,
    file: Option<String>,
}

fn blocks(doc: &'static str) -> Vec<Block> {
    let text = std::fs::read_to_string(repo().join(doc)).unwrap();
    let mut out = Vec::new();
    let mut lines = text.lines().enumerate().peekable();
    let mut file = None;
    while let Some((n, line)) = lines.next() {
        if let Some(rest) = line.trim().strip_prefix("<!-- file:") {
            file = Some(rest.trim_end_matches("-->").trim().to_string());
            continue;
        }
        if let Some(lang) = line.strip_prefix("```") {
            let mut body = String::new();
            for (_, l) in lines.by_ref() {
                if l.starts_with("```") {
                    break;
                }
                body.push_str(l);
                body.push('\n');
            }
            out.push(Block {
                doc,
                line: n + 1,
                lang: lang.trim().to_string(),
                text: body,
                file: file.take(),
            });
        } else if !line.trim().is_empty() {
            file = None;
        }
    }
    out
}

#[test]
fn every_program_shown_is_an_example_file_verbatim() {
    let mut programs = 0;
    for doc in DOCS {
        for b in blocks(doc) {
            if b.lang == "sh" {
                continue;
            }
            let file = b.file.as_deref().unwrap_or_else(|| {
                panic!(
                    "{}:{}: a {} block that no test runs: name its example file with <!-- file: PATH -->",
                    b.doc, b.line, b.lang
                )
            });
            let on_disk = std::fs::read_to_string(repo().join(file))
                .unwrap_or_else(|e| panic!("{}:{}: {file}: {e}", b.doc, b.line));
            assert!(
                on_disk == b.text,
                "{}:{}: the block differs from {file}",
                b.doc,
                b.line
            );
            programs += 1;
        }
    }
    assert!(programs >= 3, "only {programs} programs found in the docs");
}

/// A folder whose entries are links to the repository's, so that what a doc's commands write
/// (out/, target/ binaries aside) stays in the scratch folder.
fn scratch_repo(root: &Path) -> PathBuf {
    let dir = root.join("repo");
    std::fs::create_dir_all(&dir).unwrap();
    for entry in ["target", "examples", "include", "python", "configs"] {
        std::os::unix::fs::symlink(repo().join(entry), dir.join(entry)).unwrap();
    }
    dir
}

#[test]
fn every_shell_block_runs_as_written() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let path = format!(
        "{}:{}",
        common::python::bin_dir().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut ran = 0;
    for doc in DOCS {
        for b in blocks(doc).into_iter().filter(|b| b.lang == "sh") {
            let iso = Isolation::new(&format!("doc{ran}"));
            let cwd = scratch_repo(&iso.out);
            let script = format!("set -euo pipefail\n{}", b.text);
            let child = Command::new("bash")
                .arg("-c")
                .arg(&script)
                .current_dir(&cwd)
                .env("ARMHIL_DOMAIN", &iso.domain)
                .env("PATH", &path)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            let out = finish(child, Duration::from_secs(120));
            let say = |what: &str| {
                format!(
                    "{}:{}: {what}\n--- block\n{}--- stdout\n{}--- stderr\n{}",
                    b.doc,
                    b.line,
                    b.text,
                    String::from_utf8_lossy(&out.stdout),
                    String::from_utf8_lossy(&out.stderr)
                )
            };
            assert!(out.status.success(), "{}", say("the block failed"));
            let report: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(cwd.join("out/ctc_friction-hil/latest/report.json"))
                    .unwrap_or_else(|e| panic!("{}", say(&format!("no report: {e}")))),
            )
            .unwrap();
            assert_eq!(report["ticks"], 2001, "{}", say("incomplete run"));
            assert_eq!(report["missed"], 0, "{}", say("lockstep missed"));
            iso.assert_clean();
            ran += 1;
        }
    }
    assert!(ran >= 4, "only {ran} shell blocks found in the docs");
}
