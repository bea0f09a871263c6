//! Cleaning up a test's own iceoryx2 domain (test-only: iceoryx2 requires that no other
//! process uses a domain while it is removed, which only a test that owns it can promise).

use iceoryx2::prelude::*;

use armhil::transport::domain_config;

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
