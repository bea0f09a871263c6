//! docs/security.md, tested as another local user (`nobody`; the tests run as root, as CI
//! does): another user can neither block a run's domain nor attach to it, and is told why.

mod common;

use std::os::unix::fs::PermissionsExt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

use common::hil_process::{finish, stderr, Isolation, SERIAL};

const LIMIT: Duration = Duration::from_secs(60);

/// nobody's uid and gid, from /etc/passwd.
fn nobody() -> (u32, u32) {
    let passwd = std::fs::read_to_string("/etc/passwd").unwrap();
    let line = passwd
        .lines()
        .find(|l| l.starts_with("nobody:"))
        .expect("a user `nobody`");
    let f: Vec<&str> = line.split(':').collect();
    (f[2].parse().unwrap(), f[3].parse().unwrap())
}

/// `cmd` run as `nobody`.
fn as_nobody(mut cmd: Command) -> Output {
    assert_eq!(
        unsafe { libc::geteuid() }, // SAFETY: no arguments.
        0,
        "these tests switch to another user: run them as root (CI does)"
    );
    let (uid, gid) = nobody();
    cmd.uid(uid).gid(gid);
    // SAFETY: setgroups is async-signal-safe; drops root's supplementary groups.
    unsafe {
        cmd.pre_exec(|| {
            libc::setgroups(0, std::ptr::null());
            Ok(())
        });
    }
    cmd.output().unwrap()
}

/// The domain's node-counter files in /dev/shm.
fn global_mgmt(domain: &str) -> Vec<PathBuf> {
    std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with(domain) && n.ends_with(".global_mgmt")
        })
        .collect()
}

#[test]
fn another_user_can_neither_block_nor_join_a_domain() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("security");
    let plant = iso.plant(&["--require", "0"]);
    std::thread::sleep(Duration::from_millis(700));
    // The node counter iceoryx2 makes world-writable is the owner's alone.
    let files = global_mgmt(&iso.domain);
    assert!(!files.is_empty(), "no node counter for {}", iso.domain);
    for f in &files {
        let mode = std::fs::metadata(f).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600, "{}: {mode:o}", f.display());
    }
    // Writing 16 bytes into it as another user (what made every later run fail) is refused.
    let mut write = Command::new("sh");
    write.args([
        "-c",
        "printf 0123456789abcdef > \"$0\"",
        files[0].to_str().unwrap(),
    ]);
    let w = as_nobody(write);
    assert!(
        !w.status.success(),
        "nobody wrote into {}",
        files[0].display()
    );
    // Attaching as a controller is refused with a message that says why.
    let mut attach = Command::new(env!("CARGO_BIN_EXE_armhil-controller"));
    attach.args(iso.common_args(&["--no-rt"]));
    let c = as_nobody(attach);
    let text = stderr(&c);
    assert_eq!(c.status.code(), Some(2), "{text}");
    assert!(
        text.contains("permission denied")
            && text.contains("belongs to user root")
            && text.contains("domain of your own"),
        "{text}"
    );
    // The Python client says the same: it is libarmhil's code.
    let mut python = Command::new("python3"); // no wheel needed
    python
        .args([
            "-c",
            "import sys\nfrom armhil import Client\nClient(sys.argv[1], sys.argv[2])",
            &iso.prefix,
            &iso.domain,
        ])
        .env(
            "PYTHONPATH",
            Path::new(env!("CARGO_MANIFEST_DIR")).join("python"),
        )
        .env(
            "ARMHIL_LIB",
            Path::new(env!("CARGO_BIN_EXE_armhil-controller")).with_file_name("libarmhil.so"),
        );
    let py = as_nobody(python);
    let text = stderr(&py);
    assert!(
        !py.status.success()
            && text.contains("ArmhilError")
            && text.contains("belongs to user root")
            && text.contains("domain of your own"),
        "{text}"
    );
    // The owner's own controller still connects, and the run completes.
    let own = finish(iso.controller(&[]), LIMIT);
    let p = finish(plant, LIMIT);
    assert!(
        own.status.success(),
        "the owner was blocked: {}",
        stderr(&own)
    );
    let report = iso.report();
    assert_eq!(report["ticks"], 2001, "{}", stderr(&p));
    iso.assert_clean();
}
