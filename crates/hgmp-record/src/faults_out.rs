//! What happened to a recorded mission's agents, written as a config file (`hgmp replay FILE
//! --faults-out FAULTS.toml`): the mission's parameters, and one `[[faults]]` entry with an
//! `at` tick for every fault played, loss and rejoin, planned or not, with `[restart] policy =
//! "never"` (every rejoin is an entry of its own). Run in-process or as processes, it is the
//! recorded mission again, as a planned case, but for a gatherer lost mid-negotiation after it
//! answered some of a hunter's requests (a fault of the plan cannot say which): a comment with
//! [`NOT_EXACT`] says so.

use crate::format::{CauseRec, EventRec, OutcomeRec, RoleRec};
use crate::reader::Recording;
use hgmp_model::fault_plan::Skip;
use hgmp_model::faults::{Cut, FaultKind};

/// In the comment on a loss that the schedule cannot play exactly.
pub const NOT_EXACT: &str = "not played again exactly";

/// The config text, naming `map_file` (relative to the config file) for a mission on a map
/// (whose text is `hgmp_config::write::map_text`); and how many `[[faults]]` it has.
pub fn config(rec: &Recording, map_file: &str) -> (String, usize) {
    let mut out = format!(
        "# What happened to the agents of a recorded mission ({} transport, seed {}, {} ticks), \
         as a fault schedule:\n# hgmp run --transport inproc --config THIS_FILE gives that \
         mission again.\n\n",
        rec.header.transport,
        rec.header.seed,
        rec.frames.len()
    );
    out.push_str(&hgmp_config::write::mission_text(&rec.params, map_file));
    out.push_str("\n[restart]\npolicy = \"never\"\n");
    let mut n = 0;
    for f in &rec.frames {
        for e in &f.events {
            let agent = |slot: u32| {
                rec.header
                    .agents
                    .get(slot as usize)
                    .map_or_else(String::new, |a| {
                        let role = match a.role {
                            RoleRec::Hunter => "hunter",
                            RoleRec::Gatherer => "gatherer",
                            RoleRec::Generalist => "generalist",
                        };
                        format!("{role}:{}", a.index)
                    })
            };
            let entry = match *e {
                EventRec::Played {
                    slot,
                    cause:
                        CauseRec::Fault {
                            kind,
                            duration,
                            phase,
                        },
                    ..
                } => fault_entry(kind, &agent(slot), f.tick, duration, phase),
                EventRec::Played {
                    slot,
                    cause: CauseRec::Restart,
                    outcome,
                } if outcome != OutcomeRec::Skipped(skip_index(Skip::Late)) => {
                    Some(rejoin_entry(&agent(slot), f.tick))
                }
                EventRec::Played { .. } => None,
                EventRec::Lost { slot, phase, .. } => fault_entry(
                    kind_index(FaultKind::Kill),
                    &agent(slot),
                    f.tick,
                    None,
                    phase,
                ),
                EventRec::Rejoined { slot, .. } => Some(rejoin_entry(&agent(slot), f.tick)),
                EventRec::Missed { slot, phase } => {
                    out.push_str(&format!(
                        "\n# tick {}: {} missed the deadline of phase {phase} (not a fault: not \
                         played again)\n",
                        f.tick,
                        agent(slot)
                    ));
                    None
                }
                EventRec::Answered {
                    slot,
                    hunter,
                    requests,
                } => {
                    out.push_str(&format!(
                        "\n# tick {}: {} answered {requests} of {}'s requests, then none, before \
                         its loss (a planned kill answers all or none: {NOT_EXACT})\n",
                        f.tick,
                        agent(slot),
                        agent(hunter)
                    ));
                    None
                }
            };
            if let Some(entry) = entry {
                out.push_str(&entry);
                n += 1;
            }
        }
    }
    (out, n)
}

fn kind_index(k: FaultKind) -> u8 {
    FaultKind::ALL.iter().position(|x| *x == k).unwrap_or(0) as u8
}

fn skip_index(s: Skip) -> u8 {
    Skip::ALL.iter().position(|x| *x == s).unwrap_or(0) as u8
}

fn fault_entry(
    kind: u8,
    agent: &str,
    tick: u32,
    duration: Option<u32>,
    phase: u8,
) -> Option<String> {
    let kind = FaultKind::ALL.get(usize::from(kind))?;
    let mut s = format!(
        "\n[[faults]]\nkind = \"{}\"\ntarget = \"{agent}\"\nat = {tick}\n",
        kind.name()
    );
    // A stop's end is its `continue`, an entry of its own; a silence says how long.
    if let (FaultKind::Silence, Some(d)) = (kind, duration) {
        s.push_str(&format!("duration = {d}\n"));
    }
    match Cut::from_phase(phase) {
        Some(Cut::Observe) | None => {}
        Some(cut) => s.push_str(&format!("phase = \"{}\"\n", cut.name())),
    }
    Some(s)
}

fn rejoin_entry(agent: &str, tick: u32) -> String {
    format!("\n[[faults]]\nkind = \"rejoin\"\ntarget = \"{agent}\"\nat = {tick}\n")
}
