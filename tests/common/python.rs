//! The Python that the Python tests run: a virtual environment under the cargo target
//! directory with the packages of tests/requirements.txt, made by whichever test needs it
//! first (under a file lock, so parallel test binaries make it once) and remade when the
//! requirements change. Nothing is installed into the machine's own Python.

use std::ffi::OsStr;
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The venv's interpreter, with tests/requirements.txt installed.
pub fn interpreter() -> PathBuf {
    static READY: OnceLock<PathBuf> = OnceLock::new();
    READY.get_or_init(make_venv).clone()
}

/// The venv's `bin/` (put it first on PATH to make `python3` and `pip` the venv's).
pub fn bin_dir() -> PathBuf {
    interpreter().parent().unwrap().to_path_buf()
}

fn run(cmd: &mut Command, what: &str) {
    let out = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        out.status.success(),
        "{what} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A new virtual environment at `root` (cleared if it exists) with `pip install ARGS...`;
/// returns its interpreter.
pub fn create_venv(root: &Path, install: &[&OsStr]) -> PathBuf {
    run(
        Command::new("python3")
            .args(["-m", "venv", "--clear"])
            .arg(root),
        "python3 -m venv",
    );
    let python = root.join("bin/python3");
    run(
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
            ])
            .args(install),
        &format!("pip install {install:?}"),
    );
    python
}

fn make_venv() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("pyenv");
    let requirements = repo().join("tests/requirements.txt");
    let wanted = fs::read_to_string(&requirements).expect("tests/requirements.txt");
    fs::create_dir_all(root.parent().unwrap()).unwrap();
    let lock = File::create(root.with_extension("lock")).unwrap();
    lock.lock().expect("lock the venv");
    let python = root.join("bin/python3");
    let stamp = root.join("armhil-requirements.txt");
    if fs::read_to_string(&stamp).ok().as_deref() == Some(wanted.as_str()) && python.exists() {
        return python;
    }
    create_venv(&root, &[OsStr::new("-r"), requirements.as_os_str()]);
    fs::write(&stamp, wanted).unwrap();
    python
}
