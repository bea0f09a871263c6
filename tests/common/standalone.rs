//! Test helpers tied to no binary of a package, so that the bridge's tests (another package
//! of the workspace) share them: waiting for a child, its stderr, building the C example.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

/// Waits for `child` to exit and returns its output; kills it and fails after `limit`.
pub fn finish(child: Child, limit: Duration) -> Output {
    let started = Instant::now();
    let mut child = child;
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "process did not finish in {limit:?}; stderr:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Builds examples/c/ctc_controller.c of the repository at `repo` into `out`, against the
/// libarmhil.so in `lib_dir` (found again at run time through the rpath).
pub fn compile_c_example(repo: &Path, lib_dir: &Path, out: &Path) -> PathBuf {
    let exe = out.join("ctc_controller_c");
    let status = Command::new("gcc")
        .args(["-O2", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(&exe)
        .arg(repo.join("examples/c/ctc_controller.c"))
        .arg(format!("-I{}", repo.join("include").display()))
        .arg(format!("-L{}", lib_dir.display()))
        .arg("-larmhil")
        .arg(format!("-Wl,-rpath,{}", lib_dir.display()))
        .arg("-lm")
        .status()
        .expect("gcc runs");
    assert!(status.success(), "gcc failed");
    exe
}
