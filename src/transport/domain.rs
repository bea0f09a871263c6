//! iceoryx2 domains: the file-name prefix of everything iceoryx2 creates (/dev/shm,
//! /tmp/iceoryx2). Peers meet only inside one domain; a test run in its own domain can prove
//! it left nothing behind and remove the domain's persistent node counter.

use iceoryx2::prelude::*;

/// iceoryx2's own default: what external peers (Python, C) use unless told otherwise.
pub const DEFAULT_DOMAIN: &str = "iox2_";

/// The environment variable that names the domain when no `--domain` (or, in the C and
/// Python clients, no domain argument) is given.
pub const DOMAIN_ENV: &str = "ARMHIL_DOMAIN";

/// `$ARMHIL_DOMAIN` if set and not empty, else [`DEFAULT_DOMAIN`].
pub fn domain_from_env() -> String {
    std::env::var(DOMAIN_ENV)
        .ok()
        .filter(|d| !d.is_empty())
        .unwrap_or_else(|| DEFAULT_DOMAIN.to_string())
}

/// How many connections of publishers that left, with samples not yet taken, a subscriber
/// keeps (iceoryx2's default: 128). Every `receive` walks the subscriber's whole connection
/// table, these slots included: about 1000 instructions per call with 128, in each wait of
/// both sides. A connection never holds a sample borrowed by armhil (each is copied out and
/// released at once), so when more publishers leave with samples unread than this, the
/// oldest connection's samples are dropped: those of a long-dead peer, stale anyway. A local
/// setting of each subscriber: peers with other values meet.
pub const EXPIRED_CONNECTIONS: usize = 4;

/// The iceoryx2 configuration of `domain` (letters, digits and '_', at most 32 characters).
pub fn domain_config(domain: &str) -> Result<Config, String> {
    if domain.is_empty()
        || domain.len() > 32
        || !domain
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_')
    {
        return Err(format!(
            "iceoryx2 domain {domain:?} must be 1 to 32 letters, digits or '_'"
        ));
    }
    let mut config = Config::default();
    config.global.prefix = FileName::new(domain.as_bytes())
        .map_err(|e| format!("iceoryx2 domain {domain:?}: {e:?}"))?;
    config
        .defaults
        .publish_subscribe
        .subscriber_expired_connection_buffer = EXPIRED_CONNECTIONS;
    Ok(config)
}

/// Where iceoryx2 keeps its shared memory.
const SHM_DIR: &str = "/dev/shm";

/// The domain's node counter (`<domain>..._node...global_mgmt`), which iceoryx2 creates
/// world-writable (0666: another local user who writes 16 bytes into it makes every later
/// node creation in the domain fail): made 0600 when this user owns it. Everything else
/// iceoryx2 creates is 0600 already. Returns the files restricted.
pub fn restrict_domain_files(domain: &str) -> usize {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let uid = unsafe { libc::geteuid() }; // SAFETY: no arguments, cannot fail.
    let Ok(entries) = std::fs::read_dir(SHM_DIR) else {
        return 0;
    };
    let mut restricted = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if !(name.starts_with(domain) && name.ends_with(".global_mgmt")) {
            continue;
        }
        let Ok(meta) = entry.metadata() else { continue };
        if meta.uid() == uid && meta.mode() & 0o077 != 0 {
            let ok = std::fs::set_permissions(entry.path(), std::fs::Permissions::from_mode(0o600));
            restricted += usize::from(ok.is_ok());
        }
    }
    restricted
}

/// If another user owns the domain's files: that user's name and uid (iceoryx2 then fails
/// with an `InternalError` that says nothing of it).
pub fn domain_owner_if_not_us(domain: &str) -> Option<(String, u32)> {
    use std::os::unix::fs::MetadataExt;
    let uid = unsafe { libc::geteuid() }; // SAFETY: no arguments, cannot fail.
    let owner = std::fs::read_dir(SHM_DIR)
        .ok()?
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(domain))
        .filter_map(|e| e.metadata().ok())
        .map(|m| m.uid())
        .chain(std::fs::metadata("/tmp/iceoryx2").ok().map(|m| m.uid()))
        .find(|owner| *owner != uid)?;
    Some((user_name(owner), owner))
}

/// The login name of `uid` (from /etc/passwd), or the number.
fn user_name(uid: u32) -> String {
    std::fs::read_to_string("/etc/passwd")
        .ok()
        .and_then(|text| {
            text.lines().find_map(|line| {
                let fields: Vec<&str> = line.split(':').collect();
                (fields.get(2) == Some(&uid.to_string().as_str())).then(|| fields[0].to_string())
            })
        })
        .unwrap_or_else(|| uid.to_string())
}
