//! `--max-memory SIZE`: the memory budget of the missions a command runs, and the check of a
//! mission's estimate (`Params::memory_estimate`, a pure function of its parameters) against
//! it before anything is built. The default budget is the smaller of 8 GiB and 3/4 of the
//! machine's memory (`MemTotal` of /proc/meminfo).

use crate::Failure;
use clap::Args;
use hgmp_model::memory::{Estimate, show_bytes};
use hgmp_model::params::Params;

/// The default budget when the machine's memory is larger (or unknown).
const DEFAULT_CAP: u64 = 8 << 30;

#[derive(Args, Debug, Clone)]
pub struct MemoryArgs {
    /// Refuse a mission whose estimated memory exceeds SIZE: bytes, or with a unit K, M, G, T
    /// (powers of 1024), e.g. 512M, 8G, 1.5T [default: the smaller of 8G and 3/4 of this
    /// machine's memory].
    #[arg(long, value_name = "SIZE", value_parser = parse_size)]
    pub max_memory: Option<u64>,
}

/// `512M`, `8G`, `1.5T`, `4096`, with K, M, G, T powers of 1024.
fn parse_size(text: &str) -> Result<u64, String> {
    let n = parse_size::Config::new()
        .with_binary()
        .parse_size(text)
        .map_err(|e| format!("{e}: give a size such as 512M, 8G or 1.5T"))?;
    if n == 0 {
        return Err("a budget of 0 bytes fits no mission: give a size such as 512M or 8G".into());
    }
    Ok(n)
}

/// The budget of a run, and where it comes from (for messages).
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    pub bytes: u64,
    /// `--max-memory` gave it.
    given: bool,
    /// MemTotal, when the default was derived from it.
    machine: Option<u64>,
}

impl MemoryArgs {
    pub fn budget(&self) -> Budget {
        match self.max_memory {
            Some(bytes) => Budget {
                bytes,
                given: true,
                machine: None,
            },
            None => {
                let machine = mem_total();
                Budget {
                    bytes: machine.map_or(DEFAULT_CAP, |m| DEFAULT_CAP.min(m / 4 * 3)),
                    given: false,
                    machine,
                }
            }
        }
    }
}

/// The machine's memory in bytes (`MemTotal` of /proc/meminfo), if it can be read.
fn mem_total() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line
        .trim_start_matches("MemTotal:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kib * 1024)
}

impl Budget {
    /// `8 GiB (--max-memory)`, `8 GiB (the default: the smaller of 8 GiB and 3/4 of this
    /// machine's 15.6 GiB)`.
    fn describe(&self) -> String {
        let b = show_bytes(self.bytes);
        match (self.given, self.machine) {
            (true, _) => format!("{b} (--max-memory)"),
            (false, Some(m)) => format!(
                "{b} (the default: the smaller of 8 GiB and 3/4 of this machine's {})",
                show_bytes(m)
            ),
            (false, None) => format!("{b} (the default)"),
        }
    }

    /// Refuse `needs` bytes beyond the budget, with `what` needs them and how they add up.
    pub fn check(&self, what: &str, needs: u64, parts: &str) -> Result<(), Failure> {
        if needs <= self.bytes {
            return Ok(());
        }
        Err(Failure::Input(format!(
            "{what} needs about {} of memory ({parts}), more than the budget of {}: make the \
             grid or the teams smaller or the mission shorter, or raise the budget with \
             --max-memory (e.g. --max-memory {})",
            show_bytes(needs),
            self.describe(),
            suggest(needs)
        )))
    }

    /// Check the mission of `params` run in this process (`inproc`) or as processes (`ipc`).
    pub fn check_mission(&self, params: &Params, processes: bool) -> Result<(), Failure> {
        let e = params.memory_estimate();
        if processes {
            self.check("the mission", e.processes(), &as_processes(&e))
        } else {
            self.check("the mission", e.in_process(), &in_process(&e))
        }
    }
}

/// A `--max-memory` value just above `needs`: whole GiB, or MiB below 1 GiB.
fn suggest(needs: u64) -> String {
    const MIB: u64 = 1 << 20;
    const GIB: u64 = 1 << 30;
    if needs < GIB {
        format!("{}M", needs.div_ceil(MIB))
    } else {
        format!("{}G", needs.div_ceil(GIB))
    }
}

/// `4 hunters of 240 KiB each` (`4 hunter processes of ...` with `processes`), for the roles
/// the team has.
fn team_parts(e: &Estimate, processes: bool) -> Vec<String> {
    let roles = [
        ("hunter", e.hunter),
        ("gatherer", e.gatherer),
        ("generalist", e.generalist),
    ];
    roles
        .iter()
        .zip(e.team)
        .filter(|(_, n)| *n > 0)
        .map(|(&(role, bytes), n)| {
            let (noun, each) = match (processes, n == 1) {
                (true, true) => (format!("{role} process"), e.agent_process(bytes)),
                (true, false) => (format!("{role} processes"), e.agent_process(bytes)),
                (false, true) => (role.to_string(), in_process_agent(e, role, bytes)),
                (false, false) => (format!("{role}s"), in_process_agent(e, role, bytes)),
            };
            format!("{n} {noun} of {} each", show_bytes(each))
        })
        .collect()
}

/// One agent in a process with the others: explorers without a known map of their own.
fn in_process_agent(e: &Estimate, role: &str, bytes: u64) -> u64 {
    match role {
        "gatherer" => bytes,
        _ => bytes - e.explorer,
    }
}

/// How an in-process mission's estimate adds up.
pub fn in_process(e: &Estimate) -> String {
    let mut parts = vec![
        format!("the grid {}", show_bytes(e.grid + e.grid_build)),
        format!("the world {}", show_bytes(e.world)),
    ];
    parts.extend(team_parts(e, false));
    if e.team[0] + e.team[2] > 0 {
        parts.push(format!(
            "the explorers' shared map {}",
            show_bytes(e.team_map)
        ));
    }
    parts.push(format!("the report {}", show_bytes(e.report)));
    format!("in one process: {}", parts.join(", "))
}

/// How a multi-process mission's estimate adds up.
pub fn as_processes(e: &Estimate) -> String {
    let mut parts = vec![format!(
        "the world process {}",
        show_bytes(e.world_process())
    )];
    parts.extend(team_parts(e, true));
    parts.push(format!(
        "shared memory {}",
        show_bytes(e.agent_count() * hgmp_model::memory::SHARED_BYTES_PER_AGENT)
    ));
    format!("as processes: {}", parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_in_powers_of_1024() {
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("8G"), Ok(8 << 30));
        assert_eq!(parse_size("8GiB"), Ok(8 << 30));
        assert_eq!(parse_size("1.5T"), Ok(3 << 39));
        assert_eq!(parse_size("4096"), Ok(4096));
        assert!(parse_size("lots").unwrap_err().contains("512M"));
        assert!(parse_size("0").unwrap_err().contains("fits no mission"));
        assert_eq!(suggest(3 << 29), "2G");
        assert_eq!(suggest((100 << 20) + 1), "101M");
    }

    #[test]
    fn the_default_budget_is_at_most_8_gib() {
        let b = MemoryArgs { max_memory: None }.budget();
        assert!(b.bytes <= 8 << 30 && b.bytes > 0);
        if let Some(m) = mem_total() {
            assert!(b.bytes <= m / 4 * 3 + 1);
        }
    }
}
