//! `[[faults]]` (and `--fault` text) and `[restart]`: the fault schedule the launcher plays and
//! how it restarts agents (`[[expect]]`, taken out of the config with them, is `expect`'s). Neither is part of `Params`: a mission without faults gives the same
//! results whatever they say.
//!
//! ```toml
//! [[faults]]
//! kind = "kill"          # kill | stop | continue | crash | silence
//! target = "random"      # "gatherer:1", "hunter", "gatherer", "generalist", "random"
//! every = 50             # or: at = 200 | rate = 0.01; with every/rate: from, until
//! duration = 100         # stop: ticks until SIGCONT; silence: ticks without an answer
//!
//! [restart]
//! policy = "on-failure"  # never | on-failure | always
//! max = 5                # restarts per agent
//! backoff_ticks = 0      # ticks before the first restart, doubled after each
//! [[restart.agents]]     # per role or agent; the first that matches wins
//! target = "gatherer:0"
//! policy = "never"
//! ```
//!
//! `--fault "kill gatherer:1 at=200"`: the kind, the target, then `key=value` words with the
//! keys of a `[[faults]]` entry.

use hgmp_model::fault_plan::{FaultPlan, RejoinRule};
use hgmp_model::faults::{Cut, FaultKind, FaultSpec, Target, When};
use hgmp_model::messages::{AgentId, Role};
use hgmp_model::params::Params;
use toml::{Table, Value};

use crate::Mission;
use crate::error::{ConfigError, Origin};
use crate::expect::Expectation;

pub use crate::fault_fit::{check_fault, check_target, describe};

/// When the launcher restarts an agent that the world lost.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RestartMode {
    Never,
    /// When its process died or stopped answering.
    OnFailure,
    /// Also when its process ended by itself.
    Always,
}

impl RestartMode {
    const NAMES: [(&'static str, RestartMode); 3] = [
        ("never", RestartMode::Never),
        ("on-failure", RestartMode::OnFailure),
        ("always", RestartMode::Always),
    ];

    pub fn name(self) -> &'static str {
        Self::NAMES.iter().find(|n| n.1 == self).map_or("", |n| n.0)
    }

    /// `never`, `on-failure` or `always`.
    pub fn from_name(name: &str) -> Option<RestartMode> {
        Self::NAMES.iter().find(|n| n.0 == name).map(|n| n.1)
    }
}

/// How one agent is restarted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RestartRule {
    pub mode: RestartMode,
    /// Restarts at most, per agent.
    pub max: u32,
    /// Ticks from the loss to the first restart; doubled after each restart.
    pub backoff_ticks: u32,
}

impl Default for RestartRule {
    fn default() -> Self {
        RestartRule {
            mode: RestartMode::Never,
            max: 5,
            backoff_ticks: 0,
        }
    }
}

/// `[restart]`: the default rule and the per-target ones.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Restart {
    pub default: RestartRule,
    pub agents: Vec<(Target, RestartRule)>,
}

impl Restart {
    /// The rule of `id`: the first per-target rule that matches it, else the default.
    pub fn rule(&self, id: AgentId) -> RestartRule {
        self.agents
            .iter()
            .find(|(t, _)| match t {
                Target::Agent(a) => *a == id,
                Target::Role(r) => *r == id.role,
                Target::Random => true,
            })
            .map_or(self.default, |(_, r)| *r)
    }

    /// The rule of `id` as the model plays it: a planned loss is a failure, so `on-failure`
    /// and `always` both restart.
    pub fn rejoin_rule(&self, id: AgentId) -> RejoinRule {
        let r = self.rule(id);
        RejoinRule {
            restart: r.mode != RestartMode::Never,
            max: r.max,
            backoff_ticks: r.backoff_ticks,
        }
    }

    /// Whether any agent may be restarted.
    pub fn any(&self) -> bool {
        self.default.mode != RestartMode::Never
            || self
                .agents
                .iter()
                .any(|(_, r)| r.mode != RestartMode::Never)
    }
}

/// The fault plan of `mission` with `extra` faults (`--fault`) for the agents of `team` (in
/// sender order; the local ones of a mission that has agents on other hosts): the schedule
/// drawn from the mission's seed, and the `[restart]` rules. The in-process engine and the
/// launcher make the same.
pub fn plan(mission: &Mission, extra: &[FaultSpec], team: &[AgentId]) -> FaultPlan {
    let specs: Vec<FaultSpec> = mission.faults.iter().chain(extra).copied().collect();
    let p = &mission.params;
    let schedule = hgmp_model::faults::schedule(&specs, team, p.iterations, p.seed);
    FaultPlan::new(team, schedule, p.iterations, |id| {
        mission.restart.rejoin_rule(id)
    })
}

pub(crate) fn err(origin: &Origin, entry: &str, reason: impl Into<String>) -> ConfigError {
    ConfigError::Fault {
        origin: origin.clone(),
        entry: entry.to_owned(),
        reason: reason.into(),
    }
}

/// `gatherer:1`, `hunter`, `random`, ...
pub fn parse_target(text: &str) -> Option<Target> {
    if text == "random" {
        return Some(Target::Random);
    }
    match text.split_once(':') {
        Some(_) => AgentId::parse(text).map(Target::Agent),
        None => Role::from_name(text).map(Target::Role),
    }
}

const TARGETS: &str =
    r#""ROLE:INDEX" (e.g. "gatherer:1"), "hunter", "gatherer", "generalist" or "random""#;

pub(crate) fn tick(
    t: &Table,
    key: &str,
    o: &Origin,
    entry: &str,
) -> Result<Option<u32>, ConfigError> {
    match t.get(key) {
        None => Ok(None),
        Some(Value::Integer(i)) if (0..=u32::MAX as i64).contains(i) => Ok(Some(*i as u32)),
        Some(v) => Err(err(
            o,
            entry,
            format!("`{key}` = {v} is not a tick (an integer >= 0)"),
        )),
    }
}

/// One fault from its table (the entry's keys).
fn fault(t: &Table, o: &Origin, entry: &str) -> Result<FaultSpec, ConfigError> {
    const KEYS: [&str; 9] = [
        "kind", "target", "at", "every", "rate", "from", "until", "duration", "phase",
    ];
    if let Some(k) = t.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(err(
            o,
            entry,
            format!("unknown key `{k}` (keys: {})", KEYS.join(", ")),
        ));
    }
    let word = |key: &str| -> Result<&str, ConfigError> {
        match t.get(key) {
            Some(Value::String(s)) => Ok(s),
            Some(v) => Err(err(o, entry, format!("`{key}` = {v} is not a string"))),
            None => Err(err(o, entry, format!("`{key}` is missing"))),
        }
    };
    let kind_text = word("kind")?;
    let kind = FaultKind::from_name(kind_text).ok_or_else(|| {
        err(
            o,
            entry,
            format!(
                "kind {kind_text:?} is not allowed (allowed: kill, stop, continue, crash, \
                 silence, rejoin)"
            ),
        )
    })?;
    let target_text = word("target")?;
    let target = parse_target(target_text).ok_or_else(|| {
        err(
            o,
            entry,
            format!("target {target_text:?} is not allowed (allowed: {TARGETS})"),
        )
    })?;
    let when = when(t, o, entry)?;
    let duration = tick(t, "duration", o, entry)?;
    let phase = phase(t, o, entry, kind)?;
    match (kind, duration) {
        (FaultKind::Silence, None) => {
            return Err(err(o, entry, "a `silence` needs a `duration` (ticks)"));
        }
        (FaultKind::Kill | FaultKind::Crash | FaultKind::Continue | FaultKind::Rejoin, Some(_)) => {
            return Err(err(
                o,
                entry,
                format!("a `{}` takes no `duration`", kind.name()),
            ));
        }
        (_, Some(0)) => return Err(err(o, entry, "`duration` = 0: at least 1 tick")),
        _ => {}
    }
    Ok(FaultSpec {
        kind,
        target,
        when,
        duration,
        phase,
    })
}

/// When a `[[faults]]` entry fires: exactly one of `at`, `every` and `rate`, with `from` and
/// `until` for the last two.
fn when(t: &Table, o: &Origin, entry: &str) -> Result<When, ConfigError> {
    let (at, every) = (tick(t, "at", o, entry)?, tick(t, "every", o, entry)?);
    let rate = match t.get("rate") {
        None => None,
        Some(Value::Float(r)) if (0.0..=1.0).contains(r) => Some(*r),
        Some(Value::Integer(r)) if (0..=1).contains(r) => Some(*r as f64),
        Some(v) => {
            return Err(err(
                o,
                entry,
                format!("`rate` = {v} is not a probability in [0, 1]"),
            ));
        }
    };
    let from = tick(t, "from", o, entry)?;
    let until = tick(t, "until", o, entry)?.unwrap_or(u32::MAX);
    let when = match (at, every, rate) {
        (Some(at), None, None) => {
            if from.is_some() || t.contains_key("until") {
                return Err(err(
                    o,
                    entry,
                    "`from` and `until` go with `every` or `rate`, not `at`",
                ));
            }
            When::At(at)
        }
        (None, Some(0), None) => return Err(err(o, entry, "`every` = 0: at least 1")),
        (None, Some(every), None) => When::Every {
            every,
            from: from.unwrap_or(every),
            until,
        },
        (None, None, Some(rate)) => When::Rate {
            rate,
            from: from.unwrap_or(0),
            until,
        },
        _ => {
            return Err(err(
                o,
                entry,
                "give exactly one of `at`, `every` and `rate`",
            ));
        }
    };
    Ok(when)
}

/// The phase before which a `kill` loses its agent (`observe` when not given).
fn phase(t: &Table, o: &Origin, entry: &str, kind: FaultKind) -> Result<Cut, ConfigError> {
    let phase = match t.get("phase") {
        None => Cut::Observe,
        Some(_) if kind != FaultKind::Kill => {
            return Err(err(o, entry, "only a `kill` takes a `phase`"));
        }
        Some(Value::String(p)) => Cut::from_name(p).ok_or_else(|| {
            err(
                o,
                entry,
                format!(
                    "phase {p:?} is not allowed (allowed: observe, announce, ready, negotiate, \
                     move, end: the agent is lost before that phase of its tick, or after them)"
                ),
            )
        })?,
        Some(v) => return Err(err(o, entry, format!("`phase` = {v} is not a string"))),
    };
    Ok(phase)
}

/// `--fault "KIND TARGET key=value..."`.
pub fn parse_fault(text: &str) -> Result<FaultSpec, ConfigError> {
    let o = Origin::Text;
    let entry = format!("--fault {text:?}");
    let mut words = text.split_whitespace();
    let (Some(kind), Some(target)) = (words.next(), words.next()) else {
        return Err(err(
            &o,
            &entry,
            "expected KIND TARGET [at=T | every=N | rate=P] [from=T] [until=T] [duration=N] \
             [phase=PHASE], e.g. \"kill gatherer:1 at=200\"",
        ));
    };
    let mut t = Table::new();
    t.insert("kind".into(), Value::String(kind.into()));
    t.insert("target".into(), Value::String(target.into()));
    for w in words {
        let (k, v) = w
            .split_once('=')
            .ok_or_else(|| err(&o, &entry, format!("`{w}` is not key=value")))?;
        let value = crate::overrides::parse_value(v);
        if t.insert(k.to_owned(), value).is_some() {
            return Err(err(&o, &entry, format!("`{k}` is given twice")));
        }
    }
    fault(&t, &o, &entry)
}

/// `--fault` text checked against the mission of `params`: as [`parse_fault`], and refused if
/// it cannot fire there (an agent the team does not have, ticks after the mission's last).
pub fn parse_fault_for(text: &str, params: &Params) -> Result<FaultSpec, ConfigError> {
    let spec = parse_fault(text)?;
    check_fault(&spec, params)
        .map_err(|reason| err(&Origin::Text, &format!("--fault {text:?}"), reason))?;
    Ok(spec)
}

/// Check every `[[faults]]` entry and `[[restart.agents]]` target of a config (from `origin`)
/// against its mission: each must be able to fire, or to match an agent.
pub(crate) fn check_all(
    faults: &[FaultSpec],
    restart: &Restart,
    params: &Params,
    origin: &Origin,
) -> Result<(), ConfigError> {
    for (i, f) in faults.iter().enumerate() {
        check_fault(f, params)
            .map_err(|reason| err(origin, &format!("faults[{i}] ({})", describe(f)), reason))?;
    }
    for (i, (target, _)) in restart.agents.iter().enumerate() {
        check_target(*target, params)
            .map_err(|reason| err(origin, &format!("restart.agents[{i}]"), reason))?;
    }
    Ok(())
}

fn restart_rule(
    t: &Table,
    base: RestartRule,
    o: &Origin,
    entry: &str,
    extra: &[&str],
) -> Result<RestartRule, ConfigError> {
    const KEYS: [&str; 3] = ["policy", "max", "backoff_ticks"];
    if let Some(k) = t
        .keys()
        .find(|k| !KEYS.contains(&k.as_str()) && !extra.contains(&k.as_str()))
    {
        return Err(err(
            o,
            entry,
            format!(
                "unknown key `{k}` (keys: {})",
                KEYS.iter()
                    .chain(extra)
                    .copied()
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    let mode = match t.get("policy") {
        None => base.mode,
        Some(Value::String(s)) => RestartMode::NAMES
            .iter()
            .find(|n| n.0 == s)
            .map(|n| n.1)
            .ok_or_else(|| {
                err(
                    o,
                    entry,
                    format!("policy {s:?} is not allowed (allowed: never, on-failure, always)"),
                )
            })?,
        Some(v) => return Err(err(o, entry, format!("`policy` = {v} is not a string"))),
    };
    Ok(RestartRule {
        mode,
        max: tick(t, "max", o, entry)?.unwrap_or(base.max),
        backoff_ticks: tick(t, "backoff_ticks", o, entry)?.unwrap_or(base.backoff_ticks),
    })
}

/// What `take` takes out of a config: the fault schedule, the restart rules, the expectations.
pub(crate) type Taken = (Vec<FaultSpec>, Restart, Vec<Expectation>);

/// Take `faults`, `restart` and `expect` out of the config tree (the rest is checked by the
/// schema).
pub(crate) fn take(table: &mut Table, origin: &Origin) -> Result<Taken, ConfigError> {
    let expect = crate::expect::read(table.remove("expect"), origin)?;
    let mut faults = Vec::new();
    match table.remove("faults") {
        None => {}
        Some(Value::Array(entries)) => {
            for (i, e) in entries.iter().enumerate() {
                let entry = format!("faults[{i}]");
                match e {
                    Value::Table(t) => faults.push(fault(t, origin, &entry)?),
                    _ => return Err(err(origin, &entry, "not a table: write [[faults]]")),
                }
            }
        }
        Some(_) => {
            return Err(err(
                origin,
                "faults",
                "not a list of tables: write each fault as a [[faults]] table",
            ));
        }
    }
    let mut restart = Restart::default();
    match table.remove("restart") {
        None => {}
        Some(Value::Table(mut t)) => {
            let agents = t.remove("agents");
            restart.default = restart_rule(&t, restart.default, origin, "restart", &[])?;
            match agents {
                None => {}
                Some(Value::Array(list)) => {
                    for (i, a) in list.iter().enumerate() {
                        let entry = format!("restart.agents[{i}]");
                        let Value::Table(a) = a else {
                            return Err(err(
                                origin,
                                &entry,
                                "not a table: write [[restart.agents]]",
                            ));
                        };
                        let target = match a.get("target") {
                            Some(Value::String(s)) => parse_target(s).ok_or_else(|| {
                                err(
                                    origin,
                                    &entry,
                                    format!("target {s:?} is not allowed (allowed: {TARGETS})"),
                                )
                            })?,
                            _ => return Err(err(origin, &entry, "`target` (a string) is missing")),
                        };
                        let rule = restart_rule(a, restart.default, origin, &entry, &["target"])?;
                        restart.agents.push((target, rule));
                    }
                }
                Some(_) => {
                    return Err(err(
                        origin,
                        "restart.agents",
                        "write [[restart.agents]] tables",
                    ));
                }
            }
        }
        Some(_) => return Err(err(origin, "restart", "not a table: write [restart]")),
    }
    Ok((faults, restart, expect))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn faults_and_restarts_parse() {
        let mut t = table(
            r#"
            [[faults]]
            kind = "kill"
            target = "random"
            every = 50
            [[faults]]
            kind = "stop"
            target = "gatherer:1"
            at = 100
            duration = 100
            [restart]
            policy = "on-failure"
            max = 100
            [[restart.agents]]
            target = "hunter"
            policy = "never"
            "#,
        );
        let (f, r, _) = take(&mut t, &Origin::Text).unwrap();
        assert!(t.is_empty());
        assert_eq!(f.len(), 2);
        assert_eq!(
            f[0].when,
            When::Every {
                every: 50,
                from: 50,
                until: u32::MAX
            }
        );
        assert_eq!(f[1].target, Target::Agent(AgentId::gatherer(1)));
        assert_eq!(r.rule(AgentId::gatherer(0)).mode, RestartMode::OnFailure);
        assert_eq!(r.rule(AgentId::gatherer(0)).max, 100);
        assert_eq!(r.rule(AgentId::hunter(2)).mode, RestartMode::Never);
        assert_eq!(r.rule(AgentId::hunter(2)).max, 100, "inherits the default");
        assert!(r.any());
        assert_eq!(
            parse_fault("silence hunter:0 at=10 duration=5").unwrap(),
            FaultSpec {
                kind: FaultKind::Silence,
                target: Target::Agent(AgentId::hunter(0)),
                when: When::At(10),
                duration: Some(5),
                phase: Cut::Observe,
            }
        );
        assert_eq!(
            parse_fault("kill gatherer:1 at=10 phase=move")
                .unwrap()
                .phase,
            Cut::Move
        );
    }

    #[test]
    fn bad_faults_say_what_is_wrong() {
        for (text, says) in [
            ("kill", "expected KIND TARGET"),
            ("explode gatherer:1 at=3", "kind \"explode\""),
            ("kill robot:1 at=3", "target \"robot:1\""),
            ("kill gatherer:1", "exactly one of"),
            ("kill gatherer:1 at=3 every=4", "exactly one of"),
            ("kill gatherer:1 at=-3", "`at` = -3"),
            ("kill gatherer:1 every=0", "`every` = 0"),
            ("kill gatherer:1 rate=1.5", "`rate` = 1.5"),
            ("kill gatherer:1 at=3 duration=4", "takes no `duration`"),
            ("silence gatherer:1 at=3", "needs a `duration`"),
            ("stop gatherer:1 at=3 wobble=1", "unknown key `wobble`"),
            ("stop gatherer:1 at=3 at=4", "given twice"),
            ("stop gatherer:1 at=3 from=1", "go with `every`"),
            (
                "stop gatherer:1 at=3 phase=move",
                "only a `kill` takes a `phase`",
            ),
            ("kill gatherer:1 at=3 phase=later", "phase \"later\""),
            ("rejoin gatherer:1 at=3 duration=2", "takes no `duration`"),
            ("kill gatherer:1 at", "not key=value"),
        ] {
            let e = parse_fault(text).unwrap_err().to_string();
            assert!(e.contains(says), "{text}: {e}");
            assert!(e.contains("--fault"), "{e}");
        }
        for (toml_text, says) in [
            ("faults = 3", "[[faults]]"),
            ("[restart]\npolicy = \"sometimes\"", "policy \"sometimes\""),
            ("[restart]\nmax = -1", "`max` = -1"),
            ("[restart]\nretries = 1", "unknown key `retries`"),
            ("[[restart.agents]]\npolicy = \"always\"", "`target`"),
            ("[[faults]]\nkind = \"kill\"\nat = 3", "`target` is missing"),
            ("[[expect]]\nat = 3", "`check`"),
            ("[[expect]]\ncheck = \"x\"\nwhen = 3", "unknown key `when`"),
            ("expect = 1", "[[expect]]"),
        ] {
            let mut t = table(toml_text);
            let e = take(&mut t, &Origin::Text).unwrap_err().to_string();
            assert!(e.contains(says), "{toml_text}: {e}");
        }
    }
}
