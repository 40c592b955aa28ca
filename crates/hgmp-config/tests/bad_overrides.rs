//! Broken `--set` overrides, each with the text its error message must contain: the override,
//! the key and the reason.

mod support;

use support::{Case, check, error_of, scratch};

const OVERRIDES: &[Case] = &[
    (
        "override without =",
        "",
        &["gatherer.queue"],
        &["override `gatherer.queue` is malformed: expected KEY=VALUE"],
    ),
    (
        "override with an empty key",
        "",
        &["=5"],
        &["override `=5` is malformed: the key before `=` is empty"],
    ),
    (
        "override of an unknown key",
        "",
        &["grid.widht=5"],
        &["override `grid.widht=5`: unknown key `grid.widht` (did you mean `grid.width`?)"],
    ),
    (
        "override of the allocator under the scheme",
        "",
        &["scheme.allocator=cbba"],
        &[
            r#"override `scheme.allocator=cbba`: `scheme.allocator` is not a key: use the key `allocator` (allocator = "cbba")"#,
        ],
    ),
    (
        "override of the allocator with the single-type scheme",
        "scheme = \"single-type\"\n",
        &["allocator=greedy"],
        &[
            r#"override `allocator=greedy`: `allocator` = "greedy" needs scheme = "hunter-gatherer""#,
        ],
    ),
    (
        "override of a section",
        "",
        &["grid=5"],
        &["override `grid=5`: unknown key `grid` (did you mean `grid.width`?)"],
    ),
    (
        "override of a bare word",
        "",
        &["queue=5"],
        &["unknown key `queue` (did you mean `gatherer.queue`?)"],
    ),
    (
        "override out of range",
        "",
        &["gatherer.queue=0"],
        &[
            r#"override `gatherer.queue=0`: `gatherer.queue` = 0 is out of range (allowed: 1..=10 with gatherer.ordering = "optimal")"#,
        ],
    ),
    (
        "override with an unknown word",
        "",
        &["auction.price=third"],
        &[
            r#"override `auction.price=third`: `auction.price` = "third" is not allowed (allowed: "second", "first")"#,
        ],
    ),
    (
        "override of the wrong type",
        "",
        &["mission.perpetual=yes"],
        &[
            r#"`mission.perpetual` = "yes" has the wrong type (expected true or false, found a string)"#,
        ],
    ),
    (
        "override with an empty value",
        "",
        &["gatherer.queue="],
        &[r#"`gatherer.queue` = "" has the wrong type"#],
    ),
    (
        "override nan",
        "",
        &["hunter.beta=nan"],
        &["override `hunter.beta=nan`: `hunter.beta` = nan is not a finite number"],
    ),
    (
        "override into a value",
        "grid = 5\n",
        &["grid.width=3"],
        &["`grid` = 5 has the wrong type (expected a table"],
    ),
    (
        "later override wins",
        "",
        &["gatherer.queue=3", "gatherer.queue=99"],
        &["override `gatherer.queue=99`"],
    ),
    (
        "override of a misspelt runtime key",
        "",
        &["runtime.spin=5"],
        &[
            "override `runtime.spin=5`: unknown key `runtime.spin` (did you mean `runtime.spin_us`?)",
        ],
    ),
    (
        "override of the runtime section",
        "",
        &["runtime=5"],
        &[
            "override `runtime=5`: unknown key `runtime` (did you mean `runtime.phase_deadline_ms`?)",
        ],
    ),
    (
        "override of a timeout out of range",
        "[runtime]\nphase_deadline_ms = 250\n",
        &["runtime.phase_deadline_ms=0"],
        &[
            "override `runtime.phase_deadline_ms=0`: `runtime.phase_deadline_ms` = 0 is out of range (allowed: 1..=3600000)",
        ],
    ),
    (
        "override of a timeout with a unit",
        "",
        &["runtime.world_timeout_ms=10s"],
        &[
            r#"override `runtime.world_timeout_ms=10s`: `runtime.world_timeout_ms` = "10s" has the wrong type (expected an integer, found a string)"#,
        ],
    ),
    (
        "override that breaks a rule with the file",
        "[gatherer]\nqueue = 10\n",
        &["gatherer.ordering=optimal", "gatherer.queue=20"],
        &["`gatherer.queue` = 20 is out of range (allowed: 1..=10"],
    ),
    (
        "rule broken by an override, blamed on it",
        "[gatherer]\nqueue = 20\nordering = \"greedy\"\n",
        &["gatherer.ordering=optimal"],
        &[
            "override `gatherer.ordering=optimal`: `gatherer.queue` = 20 is out of range (allowed: 1..=10",
        ],
    ),
];
#[test]
fn broken_overrides() {
    let dir = scratch("overrides");
    for (label, text, overrides, needles) in OVERRIDES {
        check(label, &error_of(text, &dir, overrides), needles);
    }
    // An error from the file's own value does not name an override.
    let e = error_of("[gatherer]\nqueue = 20\n", &dir, &["hunter.alpha=0.4"]);
    assert!(!e.to_string().contains("override"), "{e}");
    let e = error_of(
        "[runtime]\nspin_us = -5\n",
        &dir,
        &["runtime.join_timeout_ms=9"],
    );
    assert!(!e.to_string().contains("override"), "{e}");
}
