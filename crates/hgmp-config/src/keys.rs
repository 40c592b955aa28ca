//! The documentation of every configuration key: name, kind, default, allowed values, meaning.
//! This table is also the schema the TOML tree is checked against before deserialization, so a
//! key that is not listed here cannot be set; `config/README.md` must list the same keys.

/// The TOML type a key takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Kind {
    /// A TOML integer.
    Integer,
    /// A TOML float or integer.
    Number,
    /// `true` or `false`.
    Bool,
    /// A TOML string (a choice among words, or a path).
    String,
}

impl Kind {
    /// What a value of this kind looks like, for error messages.
    pub fn expected(self) -> &'static str {
        match self {
            Kind::Integer => "an integer",
            Kind::Number => "a number",
            Kind::Bool => "true or false",
            Kind::String => "a string",
        }
    }
}

/// One configuration key, as documented in `config/README.md`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct KeyDoc {
    /// Dotted name, e.g. `gatherer.queue`.
    pub name: &'static str,
    pub kind: Kind,
    /// The default, as TOML text where it is a value (`none` and formulas otherwise).
    pub default: &'static str,
    /// The values accepted, as text.
    pub allowed: &'static str,
    /// One line on what the key does.
    pub meaning: &'static str,
}

const fn key(
    name: &'static str,
    kind: Kind,
    default: &'static str,
    allowed: &'static str,
    meaning: &'static str,
) -> KeyDoc {
    KeyDoc {
        name,
        kind,
        default,
        allowed,
        meaning,
    }
}

use Kind::{Bool, Integer, Number, String as Str};

/// Every key, in the order of `config/paper.toml`.
static KEYS: &[KeyDoc] = &[
    key(
        "scheme",
        Str,
        r#""hunter-gatherer""#,
        r#""hunter-gatherer", "single-type""#,
        "hunters and gatherers trading tasks, or the baseline of generalists that do both",
    ),
    key(
        "grid.width",
        Integer,
        "100",
        "1..=4096",
        "tiles along x (taken from the map when grid.map is set)",
    ),
    key(
        "grid.height",
        Integer,
        "100",
        "1..=4096",
        "tiles along y (taken from the map when grid.map is set)",
    ),
    key(
        "grid.map",
        Str,
        "none",
        "path to a MovingAI .map file, relative to the config file",
        "blocked tiles from a map file; width and height come from the map",
    ),
    key(
        "grid.connectivity",
        Integer,
        "4",
        "4, 8",
        "4: unit steps; 8: also diagonals of cost sqrt 2, no corner cutting",
    ),
    key(
        "grid.obstacles",
        Number,
        "0.0",
        "0 <= p < 0.9; not with grid.map",
        "probability that a tile is blocked, drawn from the mission's seed",
    ),
    key(
        "agents.hunters",
        Integer,
        "4",
        r#"1..=1024 (0..=1024 with scheme = "single-type")"#,
        "number of hunters (n_h)",
    ),
    key(
        "agents.gatherers",
        Integer,
        "2",
        r#"1..=1024 (0..=1024 with scheme = "single-type")"#,
        "number of gatherers (n_g)",
    ),
    key(
        "agents.generalists",
        Integer,
        "hunters + gatherers",
        "1..=2048",
        "team size of the single-type baseline",
    ),
    key(
        "agents.start",
        Str,
        r#""border""#,
        r#""border", "random""#,
        "agents start on random free tiles of the map's border, or anywhere",
    ),
    key(
        "agents.speed.hunter",
        Integer,
        "1",
        "1..=10",
        "steps a hunter moves per tick",
    ),
    key(
        "agents.speed.gatherer",
        Integer,
        "1",
        "1..=10",
        "steps a gatherer moves per tick",
    ),
    key(
        "agents.speed.generalist",
        Integer,
        "1",
        "1..=10",
        "steps a generalist moves per tick",
    ),
    key(
        "tasks.count",
        Integer,
        "50",
        "1..=100000, fewer than the free tiles",
        "tasks present at the start (and at every tick in perpetual mode), m_p",
    ),
    key(
        "mission.iterations",
        Integer,
        "1000",
        "1..=10000000",
        "ticks in a mission, tau_max",
    ),
    key(
        "mission.seed",
        Integer,
        "0",
        "0..=9223372036854775807",
        "the one seed that determines the whole mission",
    ),
    key(
        "mission.perpetual",
        Bool,
        "true",
        "true, false",
        "respawn a task whenever one is gathered, and forget explored tiles",
    ),
    key(
        "mission.recovery_window",
        Integer,
        "20",
        "0..=10000000",
        "ticks a lost gatherer's tasks wait for it to rejoin before they go back to hidden",
    ),
    key(
        "reward.hunt",
        Number,
        "140",
        ">= 0",
        "incentive of a hunter for a hunted task, I_h",
    ),
    key(
        "reward.gather",
        Number,
        "140",
        ">= 0",
        "incentive of a gatherer for a gathered task, I_g",
    ),
    key(
        "reward.extra",
        Number,
        "140",
        ">= 0",
        "extra incentive shared by hunter and gatherer, I_ex",
    ),
    key(
        "hunter.alpha",
        Number,
        "0.35",
        "0..=10",
        "hunters' CPM scaling alpha_h",
    ),
    key(
        "hunter.beta",
        Number,
        "0.35",
        "0..=10",
        "hunters' UPM scaling beta_h",
    ),
    key(
        "hunter.sensing_radius",
        Number,
        "3.0",
        "1.5..=50",
        "a hunter sees the tiles at Euclidean distance < radius (1.5: its 8 neighbours)",
    ),
    key(
        "hunter.patience",
        Integer,
        "50",
        "1..=1000000",
        "ticks a holding hunter waits for an agreement before it drops the task",
    ),
    key(
        "hunter.frontier",
        Str,
        r#""nearest""#,
        r#""nearest", "coordinated""#,
        "nearest frontier, or skip frontiers a lower-id hunter already targets",
    ),
    key(
        "gatherer.alpha",
        Number,
        "0.15",
        "0..=10",
        "gatherers' CPM scaling alpha_g",
    ),
    key(
        "gatherer.beta",
        Number,
        "0.15",
        "0..=10",
        "gatherers' UPM scaling beta_g",
    ),
    key(
        "gatherer.queue",
        Integer,
        "4",
        r#"1..=10 with ordering = "optimal", 1..=64 with "greedy""#,
        "tasks a gatherer may hold in its plan, q_max",
    ),
    key(
        "gatherer.sensing_radius",
        Number,
        "1.0",
        "0 < r <= 50",
        "a gatherer sees the tiles at Euclidean distance < radius (1: its own tile)",
    ),
    key(
        "gatherer.ordering",
        Str,
        r#""optimal""#,
        r#""optimal", "greedy""#,
        "order of the plan: shortest open path (Held-Karp), or nearest next",
    ),
    key(
        "gatherer.cost_model",
        Str,
        r#""leg""#,
        r#""leg", "cumulative""#,
        "a task's cost: the leg of the path ending at it, or the whole distance to it",
    ),
    key(
        "gatherer.idle",
        Str,
        r#""stay""#,
        r#""stay", "toward_board""#,
        "a gatherer with an empty plan stays, or steps toward the oldest task on the board",
    ),
    key(
        "cost.rho_hunter",
        Number,
        "0.2",
        ">= 0; not both rho 0",
        "weight of hunters' costs in the collective cost C_t",
    ),
    key(
        "cost.rho_gatherer",
        Number,
        "1.0",
        ">= 0; not both rho 0",
        "weight of gatherers' (and generalists') costs in C_t",
    ),
    key(
        "map.forget_after",
        Integer,
        "500",
        "1..=10000000",
        "ticks after which an explored tile is unknown again (perpetual mode)",
    ),
    key(
        "auction.price",
        Str,
        r#""second""#,
        r#""second", "first""#,
        "an auction's price: the second-highest bid (the paper), or the winner's bid",
    ),
    key(
        "bargain.order",
        Str,
        r#""random""#,
        r#""random", "generous_first""#,
        "order of a hunter's three offers: shuffled (the paper), or most generous first",
    ),
    key(
        "comms.latency_to_hunter",
        Integer,
        "0",
        "0..=1000",
        "ticks a negotiation message towards a hunter takes (readiness, replies, bids); 0: the same phase",
    ),
    key(
        "comms.latency_to_gatherer",
        Integer,
        "0",
        "0..=1000",
        "ticks a negotiation message towards a gatherer takes (offers, bid requests, awards, regrets)",
    ),
    key(
        "comms.loss",
        Number,
        "0.0",
        "0 <= p < 1",
        "probability that a negotiation message is lost (a counter-based draw, the same in every process)",
    ),
    key(
        "comms.range",
        Number,
        "unlimited",
        "0 < r <= 1000000 (leave it out for unlimited)",
        "tiles (Euclidean, between the two agents when it is sent) beyond which a negotiation message is not delivered",
    ),
    key(
        "comms.board",
        Str,
        r#""global""#,
        r#""global", "in_range""#,
        "announcements a gatherer considers: all, or only those of hunters within comms.range",
    ),
    key(
        "comms.timeout",
        Integer,
        "latency_to_hunter + latency_to_gatherer + 1",
        "1..=100000",
        "ticks a party waits for the reply it needs before it gives up (a missing reply is a rejection, a missing bid no bid)",
    ),
    key(
        "runtime.phase_deadline_ms",
        Integer,
        "5000",
        "1..=3600000",
        "how long the world waits for every live agent to finish a phase before it carries on \
         without the missing ones (and says who missed what)",
    ),
    key(
        "runtime.join_timeout_ms",
        Integer,
        "20000",
        "1..=3600000",
        "how long the world waits for all agents to join before it names the missing ones and exits",
    ),
    key(
        "runtime.world_timeout_ms",
        Integer,
        "10000",
        "1..=3600000",
        "how long an agent goes without hearing from its world before it says it is waiting; it \
         leaves only when the world's process is gone (checked every 250 ms while idle)",
    ),
    key(
        "runtime.spin_us",
        Integer,
        "0",
        "0..=1000000",
        "microseconds the world busy-polls for the agents' replies of a phase before it blocks (0: always block)",
    ),
    key(
        "runtime.fuse_phases",
        Bool,
        "true",
        "true, false",
        "send a phase's results with the previous phase's reply when they need nothing from other agents (same results, fewer round trips); false: one barrier per phase",
    ),
];

/// Every configuration key with its documentation.
pub fn keys() -> &'static [KeyDoc] {
    KEYS
}

/// The documentation of one key.
pub(crate) fn find(name: &str) -> Option<&'static KeyDoc> {
    KEYS.iter().find(|k| k.name == name)
}

/// True when `name` is a section (`grid`, `agents.speed`) rather than a key.
pub(crate) fn is_section(name: &str) -> bool {
    first_in(name).is_some()
}

/// The first key of `section`.
pub(crate) fn first_in(section: &str) -> Option<&'static str> {
    KEYS.iter().map(|k| k.name).find(|n| {
        n.strip_prefix(section)
            .is_some_and(|rest| rest.starts_with('.'))
    })
}

/// Every section name, in order of first appearance.
pub(crate) fn sections() -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for k in KEYS {
        for (i, c) in k.name.char_indices() {
            if c == '.' && !out.contains(&&k.name[..i]) {
                out.push(&k.name[..i]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_dotted_lowercase() {
        for (i, k) in KEYS.iter().enumerate() {
            assert!(
                KEYS[..i].iter().all(|o| o.name != k.name),
                "duplicate {}",
                k.name
            );
            assert!(
                k.name
                    .bytes()
                    .all(|b| b.is_ascii_lowercase() || b == b'.' || b == b'_'),
                "{}",
                k.name
            );
            assert!(!k.meaning.is_empty() && !k.allowed.is_empty() && !k.default.is_empty());
            // Table cells of config/README.md may not hold a pipe.
            assert!(
                ![k.default, k.allowed, k.meaning]
                    .iter()
                    .any(|t| t.contains('|')),
                "{}",
                k.name
            );
        }
    }

    #[test]
    fn sections_and_keys() {
        assert!(is_section("grid"));
        assert!(is_section("agents.speed"));
        assert!(!is_section("grid.width"));
        assert!(!is_section("gri"));
        assert!(!is_section("scheme"));
        assert!(find("gatherer.queue").is_some());
        assert_eq!(
            sections(),
            [
                "grid",
                "agents",
                "agents.speed",
                "tasks",
                "mission",
                "reward",
                "hunter",
                "gatherer",
                "cost",
                "map",
                "auction",
                "bargain",
                "comms",
                "runtime"
            ]
        );
    }
}
