//! Cleaning up a test's own iceoryx2 domain (test-only: iceoryx2 requires that no other
//! process uses a domain while it is removed, which only a test that owns it can promise).

use iceoryx2::prelude::*;

use armhil::transport::{domain_config, futex_domain_config, Futex};

/// Removes the persistent node counters of the domain and of its futex twin (they outlive
/// every process by design) once no node of either is left. Returns whether something was
/// removed.
///
/// Only for domains that this program owns (tests): iceoryx2 requires that no other process
/// uses the domain while it is removed.
pub fn remove_domain(domain: &str) -> bool {
    let (Ok(stock), Ok(futex)) = (domain_config(domain), futex_domain_config(domain)) else {
        return false;
    };
    let mut nodes = 0;
    let _ = Node::<ipc::Service>::list(&stock, |_| {
        nodes += 1;
        CallbackProgression::Continue
    });
    let _ = Node::<Futex>::list(&futex, |_| {
        nodes += 1;
        CallbackProgression::Continue
    });
    if nodes > 0 {
        return false;
    }
    // SAFETY: no node of either domain exists, and the caller owns the domain.
    unsafe {
        let stock = iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(&stock);
        let futex = iceoryx2::testing::remove_global_mgmt_segment::<Futex>(&futex);
        stock.unwrap_or(false) | futex.unwrap_or(false)
    }
}
