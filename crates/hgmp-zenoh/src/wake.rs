//! Waking a bridge thread from Zenoh's callbacks: a socket pair whose reading end the bridge's
//! iceoryx2 `WaitSet` watches beside its listeners, so that the bridge blocks on both shared
//! memory and the network at once and never polls.

use crate::BridgeError;
use iceoryx2_bb_posix::socket_pair::StreamingSocket;
use std::sync::{Arc, Mutex};

/// The bridge's end.
pub(crate) struct Wake {
    pub(crate) rx: StreamingSocket,
    tx: Arc<Mutex<StreamingSocket>>,
}

/// What a callback holds to wake the bridge.
#[derive(Clone)]
pub(crate) struct Poke(Arc<Mutex<StreamingSocket>>);

impl Poke {
    pub(crate) fn poke(&self) {
        // A full socket means a wake-up is pending already.
        if let Ok(s) = self.0.lock() {
            let _ = s.try_send(&[1]);
        }
    }
}

impl Wake {
    pub(crate) fn new() -> Result<Self, BridgeError> {
        let (rx, tx) =
            StreamingSocket::create_pair().map_err(|e| BridgeError::Wake(format!("{e:?}")))?;
        Ok(Wake {
            rx,
            tx: Arc::new(Mutex::new(tx)),
        })
    }

    pub(crate) fn poke(&self) -> Poke {
        Poke(self.tx.clone())
    }

    /// Read every pending wake-up byte.
    pub(crate) fn drain(&self) {
        let mut buf = [0u8; 256];
        // Bounded: at most 64 reads of what callbacks wrote meanwhile.
        for _ in 0..64 {
            match self.rx.try_receive(&mut buf) {
                Ok(n) if n == buf.len() => continue,
                _ => return,
            }
        }
    }
}
