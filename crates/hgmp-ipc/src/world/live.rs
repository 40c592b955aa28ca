//! The world's side of the live feed for watchers (`hgmp_shm::LiveFeed`): each tick's summary
//! and recording frame, published only while somebody watches.

use hgmp_shm::{LiveFeed, LiveSummary, MissionEnv};

/// The world's side of the feed, made at the first tick (the mission's directory exists by
/// then) and dropped after the last, before the world cleans the mission up. A feed that
/// cannot be made is a warning: watching is never worth failing a mission for.
#[derive(Default)]
pub(crate) struct LiveWorld {
    feed: Option<LiveFeed>,
    failed: bool,
}

impl LiveWorld {
    /// After a tick: publish the summary and the frame, if anybody watches them.
    pub(crate) fn tick(&mut self, env: &MissionEnv, w: &hgmp_model::world::World) {
        if self.feed.is_none() && !self.failed && !w.finished() {
            match LiveFeed::create(env) {
                Ok(f) => self.feed = Some(f),
                Err(e) => {
                    tracing::warn!("no live feed for watchers: {e}");
                    self.failed = true;
                }
            }
        }
        let Some(feed) = &mut self.feed else { return };
        if feed.summary_watched() {
            let _ = feed.publish_summary(LiveSummary::of(w));
        }
        if feed.watched() {
            let bytes = hgmp_record::encode_frame(&hgmp_record::capture::frame(w));
            let _ = feed.publish(&bytes);
            if w.finished() {
                // An empty frame: the mission is over, watchers let go of it.
                let _ = feed.publish(&[]);
            }
        }
        if w.finished() {
            self.feed = None;
        }
    }
}
