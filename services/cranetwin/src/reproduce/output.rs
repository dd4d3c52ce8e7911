//! Writing the generated files, or comparing them with those on disk
//! (`--check`), and the relative links between them.

use std::collections::BTreeSet;
use std::fmt;
use std::path::{Component, Path, PathBuf};

use anyhow::Context;

/// A generated file and its full contents.
pub struct File {
    pub path: PathBuf,
    pub text: String,
}

/// Why `--check` fails.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Problem {
    /// On disk, with other contents.
    Stale(PathBuf),
    /// Not on disk.
    Missing(PathBuf),
    /// An SVG in the figures' folder that no figure produces.
    Extra(PathBuf),
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::Stale(p) => write!(f, "stale: {}", p.display()),
            Problem::Missing(p) => write!(f, "missing: {}", p.display()),
            Problem::Extra(p) => write!(f, "extra: {} (no figure produces it)", p.display()),
        }
    }
}

/// SVG files in `figures_dir` that are not among `files`, sorted.
fn extra_svgs(files: &[File], figures_dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let produced: BTreeSet<&Path> = files.iter().map(|f| f.path.as_path()).collect();
    let mut extra = Vec::new();
    let entries = match std::fs::read_dir(figures_dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(extra),
        Err(e) => return Err(e).with_context(|| format!("reading {}", figures_dir.display())),
    };
    for entry in entries {
        let entry = entry.with_context(|| format!("reading {}", figures_dir.display()))?;
        let path = figures_dir.join(entry.file_name());
        if path.extension().is_some_and(|e| e == "svg") && !produced.contains(path.as_path()) {
            extra.push(path);
        }
    }
    extra.sort();
    Ok(extra)
}

/// Compares `files` with the disk, changing nothing.
pub fn check(files: &[File], figures_dir: &Path) -> anyhow::Result<Vec<Problem>> {
    let mut problems = Vec::new();
    for f in files {
        match std::fs::read(&f.path) {
            Ok(bytes) if bytes == f.text.as_bytes() => {}
            Ok(_) => problems.push(Problem::Stale(f.path.clone())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                problems.push(Problem::Missing(f.path.clone()))
            }
            Err(e) => return Err(e).with_context(|| format!("reading {}", f.path.display())),
        }
    }
    problems.extend(
        extra_svgs(files, figures_dir)?
            .into_iter()
            .map(Problem::Extra),
    );
    Ok(problems)
}

/// What [`write`] did.
pub struct Written {
    /// Files whose contents changed (or that are new).
    pub changed: Vec<PathBuf>,
    pub unchanged: usize,
    /// SVGs removed from the figures' folder because no figure produces
    /// them any more (a figure renamed or dropped from the manifest).
    pub removed: Vec<PathBuf>,
}

/// Writes the files whose contents differ, and removes stale SVGs.
pub fn write(files: &[File], figures_dir: &Path) -> anyhow::Result<Written> {
    let mut done = Written {
        changed: Vec::new(),
        unchanged: 0,
        removed: Vec::new(),
    };
    for f in files {
        if std::fs::read(&f.path).is_ok_and(|b| b == f.text.as_bytes()) {
            done.unchanged += 1;
            continue;
        }
        if let Some(dir) = f.path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        std::fs::write(&f.path, &f.text)
            .with_context(|| format!("writing {}", f.path.display()))?;
        done.changed.push(f.path.clone());
    }
    for p in extra_svgs(files, figures_dir)? {
        std::fs::remove_file(&p).with_context(|| format!("removing {}", p.display()))?;
        done.removed.push(p);
    }
    Ok(done)
}

/// `.` and `..` resolved without touching the disk.
fn normalise(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            other => out.push(other),
        }
    }
    out
}

/// The link from a file in `from_dir` to `to`, with '/' separators, both
/// taken relative to `cwd` if they are relative. Lexical: the report
/// must not carry an absolute path, and the disk (symlinks) does not
/// change what a reader of the checked-in files follows.
pub fn relative_link(cwd: &Path, from_dir: &Path, to: &Path) -> String {
    let a = normalise(&cwd.join(from_dir));
    let b = normalise(&cwd.join(to));
    let common = a
        .components()
        .zip(b.components())
        .take_while(|(x, y)| x == y)
        .count();
    let ups = a.components().count() - common;
    let parts: Vec<String> = std::iter::repeat_n("..".to_string(), ups)
        .chain(
            b.components()
                .skip(common)
                .map(|c| c.as_os_str().to_string_lossy().into_owned()),
        )
        .collect();
    if parts.is_empty() {
        ".".to_string()
    } else {
        parts.join("/")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_are_relative_and_lexical() {
        let cwd = Path::new("/repo");
        assert_eq!(
            relative_link(cwd, Path::new("docs"), Path::new("scenarios/a.json")),
            "../scenarios/a.json"
        );
        assert_eq!(
            relative_link(
                cwd,
                Path::new("./docs/"),
                Path::new("./scenarios/../scenarios/a.json")
            ),
            "../scenarios/a.json"
        );
        assert_eq!(
            relative_link(cwd, Path::new(""), Path::new("scenarios/a.json")),
            "scenarios/a.json"
        );
        assert_eq!(
            relative_link(
                cwd,
                Path::new("/repo/docs"),
                Path::new("/repo/docs/reproduction")
            ),
            "reproduction"
        );
        assert_eq!(
            relative_link(cwd, Path::new("out/deep"), Path::new("/elsewhere/x.json")),
            "../../../elsewhere/x.json"
        );
    }

    #[test]
    fn check_reports_stale_missing_and_extra_and_write_fixes_them() {
        let dir = std::env::temp_dir().join(format!("cranetwin-output-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let figs = dir.join("report");
        std::fs::create_dir_all(&figs).unwrap();
        std::fs::write(dir.join("report.md"), "old").unwrap();
        std::fs::write(figs.join("gone.svg"), "<svg/>").unwrap();
        std::fs::write(figs.join("notes.txt"), "kept").unwrap();
        let files = vec![
            File {
                path: dir.join("report.md"),
                text: "new".into(),
            },
            File {
                path: figs.join("fig-1.svg"),
                text: "<svg>1</svg>".into(),
            },
        ];
        let problems = check(&files, &figs).unwrap();
        assert_eq!(
            problems,
            vec![
                Problem::Stale(dir.join("report.md")),
                Problem::Missing(figs.join("fig-1.svg")),
                Problem::Extra(figs.join("gone.svg")),
            ]
        );
        // --check changed nothing.
        assert_eq!(
            std::fs::read_to_string(dir.join("report.md")).unwrap(),
            "old"
        );
        let done = write(&files, &figs).unwrap();
        assert_eq!(done.changed.len(), 2);
        assert_eq!(done.removed, vec![figs.join("gone.svg")]);
        assert!(check(&files, &figs).unwrap().is_empty());
        assert!(figs.join("notes.txt").exists(), "only SVGs are removed");
        let again = write(&files, &figs).unwrap();
        assert_eq!((again.changed.len(), again.unchanged), (0, 2));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
