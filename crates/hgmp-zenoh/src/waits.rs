//! What a bridge thread blocks on, set up once for either end: an iceoryx2 `WaitSet` on the
//! listeners of its stand-ins (and, on another host, of its proxy world) and on the wake-up
//! socket that Zenoh's callbacks write to, so that it waits for shared memory and the network
//! at once and never polls.

use crate::BridgeError;
use crate::wake::Wake;
use hgmp_shm::{S, ShmError};
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use std::time::Duration;

/// The bridge's waits, attached.
pub(crate) struct Waits<'a> {
    ws: &'a WaitSet<S>,
    listeners: &'a [Listener<S>],
    wake: &'a Wake,
}

/// Attach `wake` and `listeners` to a `WaitSet` and run `body` with it (the attachments hold
/// for as long as `body` runs).
pub(crate) fn with_waits<R>(
    wake: &Wake,
    listeners: &[Listener<S>],
    body: impl FnOnce(&Waits<'_>) -> Result<R, BridgeError>,
) -> Result<R, BridgeError> {
    let bad = |e: &dyn std::fmt::Debug| ShmError::iox("bridge waitset", e);
    let ws = WaitSetBuilder::new()
        .signal_handling_mode(iceoryx2::signal_handling_mode::SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|e| bad(&e))?;
    let mut guards = vec![ws.attach_notification(&wake.rx).map_err(|e| bad(&e))?];
    for l in listeners {
        guards.push(ws.attach_notification(l).map_err(|e| bad(&e))?);
    }
    let r = body(&Waits {
        ws: &ws,
        listeners,
        wake,
    });
    drop(guards);
    r
}

impl Waits<'_> {
    /// Block until something may have come: a listener, or the wake-up socket, or `timeout`.
    pub(crate) fn wait(&self, timeout: Duration) {
        let _ = self
            .ws
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Stop, timeout);
        for l in self.listeners {
            // Level-triggered: drain every listener, or the next wait returns at once.
            let _ = l.try_wait(|_| {});
        }
        self.wake.drain();
    }
}
