//! Messages refused in a mission, by whom they came from, for the report's `degraded` line
//! that names them: the world's refusals by sender (the process a slot joined from, with a
//! late or malformed message, or a process that is not the one of the slot it names: a second
//! process for a bound slot, a forger), what each agent's processes said they refused, and
//! what the bridge to other hosts refused. Sans-IO: the world says where each came from.

use hgmp_model::messages::AgentId;

/// Slots named by one stranger that are kept for the line (the rest are counted).
const NAMES_KEPT: usize = 4;

/// Sources named in the line; the rest are summed up.
const SOURCES_SHOWN: usize = 5;

/// Where refused messages came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum From {
    /// The process the slot of `agent` joined from.
    Joined(AgentId),
    /// A process that speaks for no slot (its iceoryx2 node): the slots its messages named (the
    /// first few), how many others, and its pid if it said one in a JOIN or iceoryx2 knows it.
    Stranger {
        node: u128,
        named: Vec<AgentId>,
        more: u32,
        pid: Option<u32>,
    },
}

/// How many messages came from one source.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Source {
    pub from: From,
    pub count: u32,
}

/// The world's refusals, by source, in the order the sources first sent one.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Refusals {
    sources: Vec<Source>,
}

impl Refusals {
    /// A message refused from the process `agent`'s slot joined from.
    pub fn joined(&mut self, agent: AgentId) {
        match self
            .sources
            .iter_mut()
            .find(|s| s.from == From::Joined(agent))
        {
            Some(s) => s.count = s.count.saturating_add(1),
            None => self.sources.push(Source {
                from: From::Joined(agent),
                count: 1,
            }),
        }
    }

    /// A message refused from `node`, which speaks for no slot: it named `slot`'s agent (none:
    /// no slot of the mission) and, in a JOIN, said its pid was `pid`.
    pub fn stranger(&mut self, node: u128, named: Option<AgentId>, pid: Option<u32>) {
        let i = match self
            .sources
            .iter()
            .position(|s| matches!(s.from, From::Stranger { node: n, .. } if n == node))
        {
            Some(i) => i,
            None => {
                self.sources.push(Source {
                    from: From::Stranger {
                        node,
                        named: Vec::new(),
                        more: 0,
                        pid: None,
                    },
                    count: 0,
                });
                self.sources.len() - 1
            }
        };
        let s = &mut self.sources[i];
        s.count = s.count.saturating_add(1);
        if let From::Stranger {
            named: names,
            more,
            pid: known,
            ..
        } = &mut s.from
        {
            if let Some(a) = named
                && !names.contains(&a)
            {
                if names.len() < NAMES_KEPT {
                    names.push(a);
                } else {
                    *more = more.saturating_add(1);
                }
            }
            *known = known.or(pid);
        }
    }

    /// Every message refused.
    pub fn total(&self) -> u32 {
        self.sources
            .iter()
            .fold(0, |n, s| n.saturating_add(s.count))
    }

    /// Whether a message from `node`, which speaks for no slot, was refused already.
    pub fn knows(&self, node: u128) -> bool {
        self.sources
            .iter()
            .any(|s| matches!(s.from, From::Stranger { node: n, .. } if n == node))
    }

    /// The strangers, by node: for the world to ask iceoryx2 their pids (a JOIN may lie).
    pub fn strangers(&self) -> Vec<u128> {
        let node = |s: &Source| match s.from {
            From::Stranger { node, .. } => Some(node),
            _ => None,
        };
        self.sources.iter().filter_map(node).collect()
    }

    /// `node`'s pid is `pid`, as iceoryx2 says (whatever its JOIN said).
    pub fn set_pid(&mut self, node: u128, pid: u32) {
        for s in &mut self.sources {
            if let From::Stranger {
                node: n,
                pid: known,
                ..
            } = &mut s.from
                && *n == node
            {
                *known = Some(pid);
            }
        }
    }
}

/// Everything refused in a mission outside the model: by the world (by source), by the agents'
/// processes, by the bridge to other hosts.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Refused {
    pub world: Refusals,
    /// What each agent's processes said they refused, in slot order (none: nothing).
    pub agents: Vec<(AgentId, u32)>,
    pub bridge: u32,
}

impl Refused {
    /// Every message refused (what the transport adds to the report's `invalid_messages`).
    pub fn total(&self) -> u32 {
        let agents = self
            .agents
            .iter()
            .fold(0u32, |n, (_, c)| n.saturating_add(*c));
        self.world
            .total()
            .saturating_add(agents)
            .saturating_add(self.bridge)
    }

    /// The `degraded` line: how many messages were refused, and from whom (none if none was).
    pub fn line(&self) -> Option<String> {
        let total = self.total();
        if total == 0 {
            return None;
        }
        let mut parts: Vec<(u32, String)> = self
            .world
            .sources
            .iter()
            .map(|s| (s.count, format!("{} {}", s.count, from_words(&s.from))))
            .collect();
        parts.extend(
            self.agents
                .iter()
                .filter(|(_, n)| *n > 0)
                .map(|(a, n)| (*n, format!("{n} refused by {a}'s process"))),
        );
        if self.bridge > 0 {
            let n = self.bridge;
            parts.push((n, format!("{n} refused by the bridge to other hosts")));
        }
        // The largest first; ties in the order above.
        parts.sort_by_key(|p| std::cmp::Reverse(p.0));
        let shown: Vec<String> = parts
            .iter()
            .take(SOURCES_SHOWN)
            .map(|(_, p)| p.clone())
            .collect();
        let rest: u32 = parts
            .iter()
            .skip(SOURCES_SHOWN)
            .fold(0, |n, (c, _)| n.saturating_add(*c));
        let mut line = format!(
            "{total} invalid message{} refused: {}",
            if total == 1 { " was" } else { "s were" },
            shown.join("; ")
        );
        if parts.len() > SOURCES_SHOWN {
            let others = parts.len() - SOURCES_SHOWN;
            line.push_str(&format!(
                "; {rest} from {others} other source{}",
                if others == 1 { "" } else { "s" }
            ));
        }
        Some(line)
    }
}

fn from_words(from: &From) -> String {
    match from {
        From::Joined(a) => format!("from {a}'s process (late, out of turn or malformed)"),
        From::Stranger {
            named, more, pid, ..
        } => {
            let pid = pid.map(|p| format!(" (pid {p})")).unwrap_or_default();
            match (&named[..], more) {
                ([a], 0) => format!("from a second process for {a}{pid}"),
                ([], _) => format!("from a process that is no agent of the mission{pid}"),
                (names, more) => {
                    let names: Vec<String> = names.iter().map(|a| a.to_string()).collect();
                    let more = if *more > 0 {
                        format!(" and {more} more")
                    } else {
                        String::new()
                    };
                    format!(
                        "from a process that is none of the agents it named{pid} ({}{more})",
                        names.join(", ")
                    )
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_refused_says_nothing() {
        assert_eq!(Refused::default().line(), None);
    }

    #[test]
    fn each_source_is_counted_and_named_the_largest_first() {
        let mut world = Refusals::default();
        world.stranger(7, Some(AgentId::hunter(1)), Some(4242));
        for _ in 0..40 {
            world.stranger(7, Some(AgentId::hunter(1)), None);
        }
        world.joined(AgentId::gatherer(0));
        world.stranger(9, None, None);
        for i in 0..6 {
            world.stranger(11, Some(AgentId::hunter(i)), None);
        }
        assert!(world.knows(7) && world.knows(11) && !world.knows(8));
        world.set_pid(11, 77);
        assert_eq!(world.total(), 49);
        assert_eq!(world.strangers(), vec![7, 9, 11]);
        let r = Refused {
            world,
            agents: vec![(AgentId::hunter(0), 0), (AgentId::hunter(2), 3)],
            bridge: 2,
        };
        assert_eq!(r.total(), 54);
        assert_eq!(
            r.line().unwrap(),
            "54 invalid messages were refused: 41 from a second process for hunter:1 (pid \
             4242); 6 from a process that is none of the agents it named \
             (pid 77) (hunter:0, hunter:1, hunter:2, hunter:3 and 2 more); 3 refused by \
             hunter:2's process; 2 refused by the bridge to other hosts; 1 from gatherer:0's \
             process (late, out of turn or malformed); 1 from 1 other source"
        );
    }

    #[test]
    fn one_refusal_is_one_message() {
        let mut world = Refusals::default();
        world.stranger(3, Some(AgentId::gatherer(1)), Some(5));
        let r = Refused {
            world,
            ..Refused::default()
        };
        assert_eq!(
            r.line().unwrap(),
            "1 invalid message was refused: 1 from a second process for gatherer:1 (pid 5)"
        );
    }
}
