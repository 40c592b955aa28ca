//! Whether a fault (or a restart rule) fits the mission it is given with: a target the team has,
//! ticks within the mission. A fault that cannot fire is refused, never silently dropped; the
//! checks run once the team sizes and `mission.iterations` are known (after the overrides).

use hgmp_model::faults::{FaultSpec, Target, When};
use hgmp_model::messages::Role;
use hgmp_model::params::{Params, Scheme};

/// `kill gatherer:1 at=200`: the spec in the `--fault` syntax, to name it in messages.
pub fn describe(spec: &FaultSpec) -> String {
    let mut out = format!("{} {}", spec.kind.name(), target_text(spec.target));
    let until = |u: u32| {
        if u == u32::MAX {
            String::new()
        } else {
            format!(" until={u}")
        }
    };
    match spec.when {
        When::At(t) => out.push_str(&format!(" at={t}")),
        When::Every {
            every,
            from,
            until: u,
        } => {
            out.push_str(&format!(" every={every} from={from}{}", until(u)));
        }
        When::Rate {
            rate,
            from,
            until: u,
        } => {
            out.push_str(&format!(" rate={rate} from={from}{}", until(u)));
        }
    }
    if let Some(d) = spec.duration {
        out.push_str(&format!(" duration={d}"));
    }
    if spec.phase != hgmp_model::faults::Cut::Observe {
        out.push_str(&format!(" phase={}", spec.phase.name()));
    }
    out
}

fn target_text(t: Target) -> String {
    match t {
        Target::Agent(a) => format!("{}:{}", a.role.name(), a.index),
        Target::Role(r) => r.name().to_owned(),
        Target::Random => "random".to_owned(),
    }
}

/// How many agents of `role` the mission has, and the key that says so.
fn team(p: &Params, role: Role) -> (u32, &'static str) {
    match (p.scheme, role) {
        (Scheme::HunterGatherer, Role::Hunter) => (p.hunters, "agents.hunters"),
        (Scheme::HunterGatherer, Role::Gatherer) => (p.gatherers, "agents.gatherers"),
        (Scheme::SingleType, Role::Generalist) => (p.generalists, "agents.generalists"),
        _ => (0, "scheme"),
    }
}

/// What the team of `p` has, for messages.
fn roster(p: &Params) -> String {
    match p.scheme {
        Scheme::HunterGatherer => format!(
            "`scheme` = \"hunter-gatherer\" has hunters and gatherers, no generalists \
             ({} hunters, {} gatherers)",
            p.hunters, p.gatherers
        ),
        Scheme::SingleType => format!(
            "`scheme` = \"single-type\" has generalists only ({})",
            p.generalists
        ),
    }
}

/// Whether the team of `p` has `target`; why not if it does not.
pub fn check_target(target: Target, p: &Params) -> Result<(), String> {
    let role = match target {
        Target::Random => return Ok(()),
        Target::Role(r) => r,
        Target::Agent(a) => a.role,
    };
    let (n, key) = team(p, role);
    let text = target_text(target);
    if key == "scheme" {
        return Err(format!(
            "target \"{text}\": the mission has no {}s: {}",
            role.name(),
            roster(p)
        ));
    }
    if let Target::Agent(a) = target
        && a.index >= n
    {
        let r = role.name();
        return Err(format!(
            "target \"{text}\" names an agent the mission does not have: `{key}` = {n} \
             (allowed: {r}:0 to {r}:{})",
            n - 1
        ));
    }
    Ok(())
}

/// Whether `spec` can fire in the mission of `p`: its target exists, and at least one of its
/// ticks is one of the mission's (`0` to `mission.iterations - 1`). Why not, if it cannot.
pub fn check_fault(spec: &FaultSpec, p: &Params) -> Result<(), String> {
    check_target(spec.target, p)?;
    let last = p.iterations - 1;
    let allowed = |key: &str| {
        format!(
            "`{key}` must be at most the mission's last tick, {last} (`mission.iterations` = {})",
            p.iterations
        )
    };
    let (from, until) = match spec.when {
        When::At(at) if at > last => {
            return Err(format!(
                "`at` = {at} is after the mission: {}",
                allowed("at")
            ));
        }
        When::At(_) => return Ok(()),
        When::Every { every, from, until } => {
            if from == every && from > last {
                return Err(format!(
                    "`every` = {every} puts the first fault at tick {every}, after the mission: \
                     {} (or give a smaller `every`)",
                    allowed("from")
                ));
            }
            (from, until)
        }
        When::Rate { rate, from, until } => {
            if rate == 0.0 {
                return Err("`rate` = 0 never fires (allowed: 0 < rate <= 1)".to_owned());
            }
            (from, until)
        }
    };
    if from > last {
        return Err(format!(
            "`from` = {from} is after the mission: {}",
            allowed("from")
        ));
    }
    // `until` left out is u32::MAX: to the end of the mission.
    if until != u32::MAX && until > last {
        return Err(format!(
            "`until` = {until} is after the mission: {} (or leave it out: to the end)",
            allowed("until")
        ));
    }
    if until < from {
        return Err(format!(
            "`until` = {until} is before `from` = {from}: no tick is left (allowed: until >= from)"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::parse_fault;

    fn fits(text: &str, p: &Params) -> Result<(), String> {
        check_fault(&parse_fault(text).expect("a fault"), p)
    }

    #[test]
    fn faults_that_cannot_fire_say_why() {
        let p = Params::paper(); // 4 hunters, 2 gatherers, 1000 ticks
        for ok in [
            "kill gatherer:1 at=0",
            "kill gatherer:1 at=999",
            "kill hunter:3 every=50",
            "kill random every=999",
            "crash hunter rate=0.1 from=10 until=999",
            "stop gatherer every=10 from=5 until=5 duration=3",
        ] {
            assert_eq!(fits(ok, &p), Ok(()), "{ok}");
        }
        for (bad, says) in [
            (
                "kill gatherer:7 at=10",
                "target \"gatherer:7\" names an agent the mission does not have: \
                 `agents.gatherers` = 2 (allowed: gatherer:0 to gatherer:1)",
            ),
            (
                "kill generalist at=10",
                "target \"generalist\": the mission has no generalists: `scheme` = \
                 \"hunter-gatherer\" has hunters and gatherers, no generalists (4 hunters, 2 \
                 gatherers)",
            ),
            (
                "kill gatherer:1 at=5000",
                "`at` = 5000 is after the mission: `at` must be at most the mission's last \
                 tick, 999 (`mission.iterations` = 1000)",
            ),
            (
                "kill gatherer:1 at=1000",
                "`at` = 1000 is after the mission",
            ),
            (
                "kill random every=1000",
                "`every` = 1000 puts the first fault at tick 1000",
            ),
            (
                "kill random every=10 from=1000",
                "`from` = 1000 is after the mission",
            ),
            (
                "kill random rate=0.5 until=1000",
                "`until` = 1000 is after the mission",
            ),
            (
                "kill random every=5 from=20 until=10",
                "`until` = 10 is before `from` = 20: no tick is left",
            ),
            ("crash hunter rate=0", "`rate` = 0 never fires"),
        ] {
            let e = fits(bad, &p).expect_err(bad);
            assert!(e.starts_with(says), "{bad}: {e}");
        }
        let mut single = Params::paper();
        single.scheme = Scheme::SingleType;
        assert!(
            fits("kill hunter:0 at=3", &single)
                .unwrap_err()
                .contains("has generalists only (6)")
        );
        assert_eq!(fits("kill generalist:5 at=3", &single), Ok(()));
    }

    #[test]
    fn a_spec_is_named_in_the_fault_syntax() {
        for text in [
            "kill gatherer:1 at=200",
            "stop gatherer:0 at=100 duration=100",
            "kill random every=50 from=50",
            "crash hunter rate=0.01 from=0 until=500",
        ] {
            assert_eq!(describe(&parse_fault(text).unwrap()), text);
        }
    }
}
