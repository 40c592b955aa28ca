//! The first field in which two frames differ, named by its path (`agents[2].tile`) with both
//! values: what `replay::verify` reports when a recorded frame is not the re-simulated one.
//! Every field of every frame type is compared: the destructuring below does not compile if a
//! field is added and left out.

use crate::format::{
    AgentFrame, AgreementRec, BoardEntry, DropRec, EventRec, Frame, KindRec, TaskFrame,
    TaskStateRec,
};

/// Values that can say where they differ from another.
pub(crate) trait Compare {
    /// `None` if equal; else the path (below `path`) of the first difference and both values.
    fn first_difference(&self, replayed: &Self, path: &str) -> Option<String>;
}

macro_rules! leaf {
    ($($t:ty),*) => {$(
        impl Compare for $t {
            fn first_difference(&self, replayed: &Self, path: &str) -> Option<String> {
                (self != replayed)
                    .then(|| format!("{path}: recorded {self:?}, re-simulated {replayed:?}"))
            }
        }
    )*};
}

leaf!(
    u8,
    u32,
    u64,
    bool,
    f64,
    Option<u32>,
    (u32, u32),
    TaskStateRec,
    KindRec,
    EventRec
);

impl<T: Compare + PartialEq> Compare for Vec<T> {
    fn first_difference(&self, replayed: &Self, path: &str) -> Option<String> {
        if self == replayed {
            return None;
        }
        let by_entry = self
            .iter()
            .zip(replayed)
            .enumerate()
            .find_map(|(i, (a, b))| a.first_difference(b, &format!("{path}[{i}]")));
        by_entry.or_else(|| {
            Some(format!(
                "{path}: recorded {} entries, re-simulated {}",
                self.len(),
                replayed.len()
            ))
        })
    }
}

macro_rules! fields {
    ($t:ident { $($f:ident),* $(,)? }) => {
        impl Compare for $t {
            fn first_difference(&self, replayed: &Self, path: &str) -> Option<String> {
                if self == replayed {
                    return None;
                }
                let $t { $($f),* } = self;
                $(
                    let name = if path.is_empty() {
                        stringify!($f).to_string()
                    } else {
                        format!("{path}.{}", stringify!($f))
                    };
                    if let Some(d) = $f.first_difference(&replayed.$f, &name) {
                        return Some(d);
                    }
                )*
                None
            }
        }
    };
}

fields!(Frame {
    tick,
    digest,
    agents,
    tasks,
    board,
    agreements,
    drops,
    gathered,
    spawned,
    lost,
    events,
    gathered_total,
    agreements_total,
    eta_t,
});
fields!(AgentFrame {
    tile,
    alive,
    holding,
    tasks,
    cost,
    distance
});
fields!(TaskFrame { id, tile, state });
fields!(BoardEntry {
    hunter,
    task,
    tile,
    cost,
    first_posted
});
fields!(AgreementRec {
    hunter,
    gatherer,
    task,
    share_hunter,
    share_gatherer,
    kind
});
fields!(DropRec {
    hunter,
    task,
    reason
});

/// Where the recorded frame differs from the re-simulated one, if it does.
pub(crate) fn frames(recorded: &Frame, replayed: &Frame) -> Option<String> {
    recorded.first_difference(replayed, "")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> Frame {
        Frame {
            tick: 3,
            digest: 7,
            agents: vec![
                AgentFrame {
                    tile: 1,
                    alive: true,
                    holding: None,
                    tasks: 0,
                    cost: 0.0,
                    distance: 2.0,
                };
                3
            ],
            tasks: vec![TaskFrame {
                id: 0,
                tile: 9,
                state: TaskStateRec::Held(1),
            }],
            board: Vec::new(),
            agreements: Vec::new(),
            drops: Vec::new(),
            gathered: vec![(4, 0)],
            spawned: Vec::new(),
            lost: Vec::new(),
            events: Vec::new(),
            gathered_total: 1,
            agreements_total: 0,
            eta_t: 0.5,
        }
    }

    #[test]
    fn the_first_differing_field_is_named_with_both_values() {
        let a = frame();
        assert_eq!(frames(&a, &a.clone()), None);
        let mut b = a.clone();
        b.agents[2].tile = 5;
        b.eta_t = 0.25;
        assert_eq!(
            frames(&a, &b).as_deref(),
            Some("agents[2].tile: recorded 1, re-simulated 5")
        );
        let mut b = a.clone();
        b.tasks[0].state = TaskStateRec::Hidden;
        assert_eq!(
            frames(&a, &b).as_deref(),
            Some("tasks[0].state: recorded Held(1), re-simulated Hidden")
        );
        let mut b = a.clone();
        b.gathered.push((5, 1));
        assert_eq!(
            frames(&a, &b).as_deref(),
            Some("gathered: recorded 1 entries, re-simulated 2")
        );
        let mut b = a.clone();
        b.eta_t = 0.25;
        assert_eq!(
            frames(&a, &b).as_deref(),
            Some("eta_t: recorded 0.5, re-simulated 0.25")
        );
    }
}
