//! A port that does not fit in its service because a dead process still holds one there (the
//! mission's config turns off iceoryx2's scans for dead nodes at every open: see `env.rs`):
//! clean that service's dead nodes and try again.

use iceoryx2::service::port_factory::PortFactory;
use std::time::Duration;

/// Attempts after the first, each after a cleanup: another process (the world's periodic
/// look, another agent) may be cleaning the same dead node, and iceoryx2 skips a node that is
/// being cleaned, so the port fits only once that cleanup is over.
const RETRIES: u32 = 8;

/// Create a port with `create`; while that fails, remove the stale resources of the service's
/// dead nodes and try again (bounded: about 150 ms in all, and a file a dead process left half
/// made does not hold the cleanup: `stillborn.rs`). `node`: this process's, for the mission's
/// config.
pub fn port_or_clean<F: PortFactory, T, E>(
    node: &iceoryx2::node::Node<crate::S>,
    factory: &F,
    mut create: impl FnMut(&F) -> Result<T, E>,
) -> Result<T, E> {
    let mut last = create(factory);
    for attempt in 0..RETRIES {
        if last.is_ok() {
            break;
        }
        crate::stillborn::watch(node.config(), || {
            let _ = factory.try_cleanup_dead_nodes();
        });
        if attempt > 0 {
            std::thread::sleep(Duration::from_millis(u64::from(attempt) * 5));
        }
        last = create(factory);
    }
    last
}
