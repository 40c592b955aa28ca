//! Shared helpers of the engine tests: random mission parameters (`missions`), random fault
//! cases and their every-tick check (`fault_cases`), and a transport wrapper that records every
//! negotiation report.

#![allow(dead_code)]

pub mod fault_cases;
pub mod missions;

use hgmp_engine::inproc::InProc;
use hgmp_engine::transport::{Announced, Transport, TransportError};
use hgmp_model::messages::{AgentId, Announcement, MapShare, NegotiationReport, Observation, Step};
use hgmp_model::metrics::Report;

/// The in-process transport, keeping a copy of every negotiation report.
pub struct Recording {
    pub inner: InProc,
    pub reports: Vec<(u32, NegotiationReport)>,
}

impl Transport for Recording {
    fn observe(&mut self, tick: u32, o: Vec<(AgentId, Observation)>) -> Result<(), TransportError> {
        self.inner.observe(tick, o)
    }
    fn announce(&mut self, tick: u32) -> Result<Announced, TransportError> {
        self.inner.announce(tick)
    }
    fn ready(
        &mut self,
        tick: u32,
        board: &[Announcement],
        shares: &[MapShare],
    ) -> Result<(), TransportError> {
        self.inner.ready(tick, board, shares)
    }
    fn negotiate(&mut self, tick: u32) -> Result<Vec<NegotiationReport>, TransportError> {
        let r = self.inner.negotiate(tick)?;
        self.reports.extend(r.iter().cloned().map(|x| (tick, x)));
        Ok(r)
    }
    fn moves(&mut self, tick: u32) -> Result<Vec<(AgentId, Step)>, TransportError> {
        self.inner.moves(tick)
    }
    fn finish(&mut self, report: &Report) -> Result<(), TransportError> {
        self.inner.finish(report)
    }
    fn refused_messages(&self) -> u32 {
        self.inner.refused_messages()
    }
}
