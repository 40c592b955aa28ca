//! The order in which a gatherer visits the tasks of its plan: exact (Held-Karp over the
//! distance matrix) or greedy (nearest next). The path is open: it starts at the gatherer's tile
//! and does not return.

/// An order of waypoints and the legs of the open path through them.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// Waypoint indices in visiting order.
    pub order: Vec<usize>,
    /// `legs[k]` is the length of the leg that ends at `order[k]`.
    pub legs: Vec<f64>,
    pub total: f64,
}

/// The shortest open path from the start through every waypoint. `from_start[i]` is the
/// distance from the start to waypoint `i`; `between` is the symmetric `n x n` distance matrix,
/// row-major. Ties (within 1e-9): the lexicographically smallest order.
pub fn optimal(from_start: &[f64], between: &[f64]) -> Route {
    let _ = (from_start, between);
    todo!("helper")
}

/// Nearest next waypoint first (ties: lowest index).
pub fn greedy(from_start: &[f64], between: &[f64]) -> Route {
    let _ = (from_start, between);
    todo!("helper")
}
