//! Helpers for the end-to-end tests: run the real `cranetwin` binary.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

pub struct Run {
    pub status: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `cranetwin ARGS` with `stdin` and waits for it.
pub fn cranetwin(args: &[&str], stdin: &str) -> Run {
    cranetwin_in(Path::new("."), args, stdin)
}

/// The workspace root, where the commands' default paths (`scenarios/`,
/// `docs/`) resolve.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `cranetwin ARGS` in `dir` with `stdin` and waits for it.
pub fn cranetwin_in(dir: &Path, args: &[&str], stdin: &str) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cranetwin"))
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start cranetwin");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .expect("write stdin");
    let out = child.wait_with_output().expect("wait for cranetwin");
    Run {
        status: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8(out.stdout).unwrap(),
        stderr: String::from_utf8(out.stderr).unwrap(),
    }
}

/// The heredoc body of the README code block after `marker`.
pub fn readme_example(marker: &str) -> String {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("read README.md");
    let after = &readme[readme.find(marker).expect("marker in README")..];
    let body = &after[after.find("<<'EOF'\n").expect("heredoc") + 8..];
    body[..body.find("\nEOF\n").expect("heredoc end")].to_string()
}
pub mod service;
