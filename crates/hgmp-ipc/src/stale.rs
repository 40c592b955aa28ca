//! A port that does not fit in its service because a dead process still holds one there (the
//! mission's config turns off iceoryx2's scans for dead nodes at every open: see `env.rs`):
//! clean that service's dead nodes and try once more.

use iceoryx2::service::port_factory::PortFactory;

/// Create a port with `create`; if that fails, remove the stale resources of the service's
/// dead nodes and try again.
pub fn port<F: PortFactory, T, E>(
    factory: &F,
    mut create: impl FnMut(&F) -> Result<T, E>,
) -> Result<T, E> {
    match create(factory) {
        Ok(p) => Ok(p),
        Err(_) => {
            let _ = factory.try_cleanup_dead_nodes();
            create(factory)
        }
    }
}
