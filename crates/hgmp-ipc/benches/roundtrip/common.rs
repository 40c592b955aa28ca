//! What every case shares: the waiting modes, the offers and the gatherer's decision.

use hgmp_model::messages::{GathererResponse, HunterRequest};
use std::fmt::Debug;
use std::time::{Duration, Instant};

/// How long a spinning side polls before it blocks.
pub const SPIN: Duration = Duration::from_micros(20);
/// A reply that takes longer than this is an error.
pub const REPLY_TIMEOUT: Duration = Duration::from_secs(5);
/// How long a blocked child waits before it checks that its parent is still there.
pub const IDLE_BLOCK: Duration = Duration::from_millis(100);
/// A request that tells a child to exit (never a valid request number).
pub const STOP: u32 = 0xdead;
/// Hunter slot 0 and gatherer slot 1, as in a mission of one hunter and one gatherer.
pub const HUNTER_SLOT: u32 = 0;
pub const GATHERER_SLOT: u32 = 1;

pub type R<T> = Result<T, String>;

pub fn err<E: Debug>(what: &str) -> impl FnOnce(E) -> String + '_ {
    move |e| format!("{what}: {e:?}")
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Block,
    Spin,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Block => "block",
            Mode::Spin => "spin",
        }
    }

    pub fn parse(s: &str) -> Mode {
        if s == "spin" { Mode::Spin } else { Mode::Block }
    }

    /// How long this mode polls before it blocks.
    pub fn spin(self) -> Duration {
        match self {
            Mode::Block => Duration::ZERO,
            Mode::Spin => SPIN,
        }
    }
}

/// Poll until `poll` gives a value: in spin mode for up to `SPIN` without a system call, then
/// (and in blocking mode at once) alternating with `block`.
pub fn wait_for<T>(
    mode: Mode,
    what: &str,
    mut poll: impl FnMut() -> R<Option<T>>,
    mut block: impl FnMut(),
) -> R<T> {
    let start = Instant::now();
    let spin_end = start + mode.spin();
    loop {
        if let Some(v) = poll()? {
            return Ok(v);
        }
        let now = Instant::now();
        if now < spin_end {
            std::hint::spin_loop();
            continue;
        }
        if now - start > REPLY_TIMEOUT {
            return Err(format!("{what}: no reply within {REPLY_TIMEOUT:?}"));
        }
        block();
    }
}

/// The offer of iteration `i` and the answer the gatherer must give to it.
pub fn offer(i: u32) -> (HunterRequest, GathererResponse) {
    let share = (i % 101) as f64 / 100.0;
    let req = HunterRequest::Offer {
        task: i % 50,
        share_gatherer: share,
        index: (i % 3) as u8,
    };
    (req, decide(&req))
}

/// The gatherer's answer (independent of `hgmp_model::gatherer`): accept a share >= 0.5.
pub fn decide(req: &HunterRequest) -> GathererResponse {
    match *req {
        HunterRequest::Offer { share_gatherer, .. } if share_gatherer >= 0.5 => {
            GathererResponse::Accept
        }
        HunterRequest::Offer { .. } => GathererResponse::Reject,
        HunterRequest::BidRequest { .. } => GathererResponse::Bid(0.5),
        HunterRequest::Award { .. } | HunterRequest::Regret { .. } => GathererResponse::Ack,
    }
}

/// What the hunter got for iteration `i`, against what it had to get.
pub fn expect(i: u32, got: hgmp_ipc::agent::Answer, want: GathererResponse) -> R<()> {
    match got {
        hgmp_ipc::agent::Answer::Response(Some(r)) if r == want => Ok(()),
        got => Err(format!("iteration {i}: reply {got:?}, expected {want:?}")),
    }
}
