//! The check every port makes before it believes a message: of this mission and protocol
//! version, of the kind it expects, and (where the port knows it) of the tick it is in.

use hgmp_proto::convert::{self, Expect};
use hgmp_proto::header::Header;

/// Whether `header` is of `mission`, of `kind` and, when `tick` is given, of that tick.
pub fn fits(header: &Header, mission: u64, kind: u16, tick: Option<u32>) -> bool {
    convert::check(
        header,
        Expect {
            mission,
            kind,
            tick,
        },
    )
    .is_ok()
}
