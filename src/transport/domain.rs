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
    Ok(config)
}

/// Removes the domain's persistent node counter once no node of the domain is left (it
/// outlives every process by design). Returns whether something was removed.
///
/// Only for domains that this program owns (tests): iceoryx2 requires that no other process
/// uses the domain while it is removed.
pub fn remove_domain(domain: &str) -> bool {
    let Ok(config) = domain_config(domain) else {
        return false;
    };
    let mut nodes = 0;
    let _ = Node::<ipc::Service>::list(&config, |_| {
        nodes += 1;
        CallbackProgression::Continue
    });
    if nodes > 0 {
        return false;
    }
    // SAFETY: no node of this domain exists, and the caller owns the domain.
    unsafe {
        iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(&config).unwrap_or(false)
    }
}
