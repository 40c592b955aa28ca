//! The `[comms]` section (SPEC section 12): the negotiation's latency, loss and range.

use hgmp_model::comms::{BoardScope, Comms};
use hgmp_model::limits;

use crate::error::ConfigError;
use crate::fields::Fields;
use crate::raw::RawComms;

pub(crate) const BOARDS: &[(&str, BoardScope)] = &[
    ("global", BoardScope::Global),
    ("in_range", BoardScope::InRange),
];

pub(crate) fn comms(raw: &RawComms, f: &Fields<'_>) -> Result<Comms, ConfigError> {
    let latency = |key, value| f.uint(key, value, 0, limits::LATENCY.0..=limits::LATENCY.1, "");
    let latency_to_hunter = latency("comms.latency_to_hunter", raw.latency_to_hunter)?;
    let latency_to_gatherer = latency("comms.latency_to_gatherer", raw.latency_to_gatherer)?;
    let loss = f.number(
        "comms.loss",
        raw.loss,
        0.0,
        |p| (0.0..limits::LOSS_BELOW).contains(&p),
        "0 <= p < 1",
    )?;
    let range = match raw.range {
        None => None,
        Some(r) => Some(f.number(
            "comms.range",
            Some(r),
            r,
            |r| r > 0.0 && r <= limits::RANGE_MAX,
            "0 < r <= 1000000 (leave it out for unlimited)",
        )?),
    };
    let board = f.choice(
        "comms.board",
        raw.board.as_deref(),
        BoardScope::Global,
        BOARDS,
    )?;
    let timeout = f.uint_labelled(
        "comms.timeout",
        raw.timeout,
        Comms::default_timeout(latency_to_hunter, latency_to_gatherer),
        "default: latency_to_hunter + latency_to_gatherer + 1",
        limits::COMMS_TIMEOUT.0..=limits::COMMS_TIMEOUT.1,
        "",
    )?;
    Ok(Comms {
        latency_to_hunter,
        latency_to_gatherer,
        loss,
        range,
        board,
        timeout,
    })
}
