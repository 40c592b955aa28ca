//! The agents' rules: the hunter, the gatherer and the generalist as state machines, with what
//! they decide by (profit reasoning, exploration, the order of a plan, one agent's end of the
//! network). It imports `ground` and `maps`, never `mission`.

pub mod allocator;
pub mod cbba;
pub mod explore;
pub mod gatherer;
pub mod generalist;
pub mod greedy;
pub mod hunter;
pub mod link;
pub mod ordering;
pub mod reasoning;
