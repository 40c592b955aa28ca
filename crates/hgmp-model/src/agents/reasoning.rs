//! Profit margins, states, profit intervals, bargaining offers and auction resolution (SPEC
//! section 4 and 5, the paper's eqs. 3-11). Pure functions of costs and parameters; the agents
//! call them, nothing here keeps state.

use crate::ground::params::{AuctionPrice, Margins};
use serde::Serialize;

/// One role's reasoning parameters: margins and incentives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reasoner {
    pub alpha: f64,
    pub beta: f64,
    /// I_v, the role's own incentive.
    pub incentive: f64,
    /// I_ex, the extra incentive shared by agreement.
    pub extra: f64,
}

/// Where a cost falls relative to the certainty and uncertainty margins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum MarginState {
    /// c < R_c: profitable whatever the share.
    Certain,
    /// R_c <= c <= R_u: profitable for a large enough share.
    Uncertain,
    /// c > R_u: not profitable even with all of I_ex.
    Unprofitable,
}

/// The shares of I_ex for which an agreement is profitable: `[low, up]`, with `up = 1`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ProfitInterval {
    pub low: f64,
    pub up: f64,
}

impl ProfitInterval {
    pub fn contains(&self, share: f64) -> bool {
        share >= self.low && share <= self.up
    }
}

impl Reasoner {
    pub fn new(margins: Margins, incentive: f64, extra: f64) -> Self {
        Reasoner {
            alpha: margins.alpha,
            beta: margins.beta,
            incentive,
            extra,
        }
    }

    /// R_c = alpha I (eq. 3).
    pub fn certainty_radius(&self) -> f64 {
        self.alpha * self.incentive
    }

    /// R_u = R_c + beta I_ex (eq. 4).
    pub fn uncertainty_radius(&self) -> f64 {
        self.certainty_radius() + self.beta * self.extra
    }

    pub fn state(&self, cost: f64) -> MarginState {
        if cost < self.certainty_radius() {
            MarginState::Certain
        } else if cost <= self.uncertainty_radius() {
            MarginState::Uncertain
        } else {
            MarginState::Unprofitable
        }
    }

    /// The profit interval for a task of this cost (from eqs. 6-7); `None` in state 3.
    /// With `beta I_ex = 0` the interval is `[0, 1]` when `c <= R_c`, empty otherwise.
    pub fn interval(&self, cost: f64) -> Option<ProfitInterval> {
        let scale = self.beta * self.extra;
        let excess = cost - self.certainty_radius();
        if excess <= 0.0 {
            return Some(ProfitInterval { low: 0.0, up: 1.0 });
        }
        if scale <= 0.0 || excess > scale {
            return None;
        }
        Some(ProfitInterval {
            low: (excess / scale).clamp(0.0, 1.0),
            up: 1.0,
        })
    }

    /// U = alpha I + beta P I_ex - c (eq. 5).
    pub fn utility(&self, share: f64, cost: f64) -> f64 {
        self.certainty_radius() + self.beta * share * self.extra - cost
    }

    /// Whether inequality (6) holds for this share and cost.
    pub fn profitable(&self, share: f64, cost: f64) -> bool {
        self.utility(share, cost) >= 0.0
    }

    /// The incentive earned: I + P I_ex.
    pub fn earned(&self, share: f64) -> f64 {
        self.incentive + share * self.extra
    }
}

/// The hunter's three offers of the gatherer's share, most generous first:
/// `1 - L_low`, `1 - (L_low + L_up) / 2` (the midpoint; see docs/model.md), `1 - L_up`.
pub fn offers(hunter: ProfitInterval) -> [f64; 3] {
    [
        1.0 - hunter.low,
        1.0 - (hunter.low + hunter.up) / 2.0,
        1.0 - hunter.up,
    ]
}

/// A gatherer's sealed bid: the hunter's share it concedes, `1 - L_low^g` (eq. 9).
pub fn bid(gatherer: ProfitInterval) -> f64 {
    1.0 - gatherer.low
}

/// What an auction decided.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum AuctionOutcome {
    /// The winner (an index into the bids) and the hunter's share it pays.
    Sold { winner: usize, price: f64 },
    /// The price did not reach the hunter's reserve `L_low^h` (eq. 11).
    ReserveNotMet { winner: usize, price: f64 },
}

/// Resolve a sealed-bid auction over at least two bids. `tie_break(n)` picks one of `n` tied
/// highest bidders (the hunter's random stream); it is called only when there is a tie.
pub fn resolve_auction(
    bids: &[f64],
    price_rule: AuctionPrice,
    reserve: f64,
    tie_break: impl FnOnce(usize) -> usize,
) -> AuctionOutcome {
    assert!(bids.len() >= 2, "an auction needs two bids");
    let top = bids.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let tied: Vec<usize> = (0..bids.len()).filter(|&i| bids[i] == top).collect();
    let winner = if tied.len() == 1 {
        tied[0]
    } else {
        tied[tie_break(tied.len()).min(tied.len() - 1)]
    };
    let price = match price_rule {
        AuctionPrice::First => bids[winner],
        AuctionPrice::Second => (0..bids.len())
            .filter(|&i| i != winner)
            .map(|i| bids[i])
            .fold(f64::NEG_INFINITY, f64::max),
    };
    if price >= reserve {
        AuctionOutcome::Sold { winner, price }
    } else {
        AuctionOutcome::ReserveNotMet { winner, price }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(alpha: f64, beta: f64, i: f64) -> Reasoner {
        Reasoner {
            alpha,
            beta,
            incentive: i,
            extra: i,
        }
    }

    #[test]
    fn worked_example_of_section_4_1() {
        // I = 10, alpha = beta = 1, c^h = 8, c^g = 10.
        let hunter = r(1.0, 1.0, 10.0);
        let gatherer = r(1.0, 1.0, 10.0);
        let ih = hunter.interval(8.0).unwrap();
        assert_eq!(ih, ProfitInterval { low: 0.0, up: 1.0 });
        assert_eq!(offers(ih), [1.0, 0.5, 0.0]);
        let ig = gatherer.interval(10.0).unwrap();
        assert_eq!(ig.low, 0.0);
        for o in offers(ih) {
            assert!(ig.contains(o));
            // The equations, not the prose: U_g = 10 P >= 0 for every offer.
            assert!(gatherer.utility(o, 10.0) >= 0.0);
            assert_eq!(gatherer.utility(o, 10.0), 10.0 * o);
        }
    }

    #[test]
    fn states_and_intervals() {
        let a = r(0.35, 0.35, 140.0); // R_c = 49, R_u = 98
        assert_eq!(a.certainty_radius(), 49.0);
        assert_eq!(a.uncertainty_radius(), 98.0);
        assert_eq!(a.state(10.0), MarginState::Certain);
        assert_eq!(a.state(49.0), MarginState::Uncertain);
        assert_eq!(a.state(98.0), MarginState::Uncertain);
        assert_eq!(a.state(98.5), MarginState::Unprofitable);
        assert_eq!(a.interval(10.0), Some(ProfitInterval { low: 0.0, up: 1.0 }));
        let mid = a.interval(73.5).unwrap();
        assert!((mid.low - 0.5).abs() < 1e-12);
        assert_eq!(a.interval(98.0).unwrap().low, 1.0);
        assert_eq!(a.interval(99.0), None);
    }

    #[test]
    fn beta_zero_interval_is_all_or_nothing() {
        let a = r(0.5, 0.0, 10.0); // R_c = R_u = 5
        assert_eq!(a.interval(4.0), Some(ProfitInterval { low: 0.0, up: 1.0 }));
        assert_eq!(a.interval(5.0), Some(ProfitInterval { low: 0.0, up: 1.0 }));
        assert_eq!(a.interval(5.5), None);
        assert_eq!(a.state(5.0), MarginState::Uncertain);
        assert_eq!(a.state(5.5), MarginState::Unprofitable);
    }

    #[test]
    fn offers_from_a_state_two_interval() {
        let o = offers(ProfitInterval { low: 0.4, up: 1.0 });
        assert!((o[0] - 0.6).abs() < 1e-12);
        assert!((o[1] - 0.3).abs() < 1e-12);
        assert_eq!(o[2], 0.0);
    }

    #[test]
    fn second_price_auction() {
        let out = resolve_auction(&[0.9, 0.6, 0.7], AuctionPrice::Second, 0.5, |_| {
            panic!("no tie")
        });
        assert_eq!(
            out,
            AuctionOutcome::Sold {
                winner: 0,
                price: 0.7
            }
        );
        let out = resolve_auction(&[0.9, 0.6, 0.7], AuctionPrice::First, 0.5, |_| {
            panic!("no tie")
        });
        assert_eq!(
            out,
            AuctionOutcome::Sold {
                winner: 0,
                price: 0.9
            }
        );
    }

    #[test]
    fn auction_reserve_not_met() {
        let out = resolve_auction(&[0.9, 0.3], AuctionPrice::Second, 0.5, |_| 0);
        assert_eq!(
            out,
            AuctionOutcome::ReserveNotMet {
                winner: 0,
                price: 0.3
            }
        );
        // First price still sells: the winner's own bid clears the reserve.
        let out = resolve_auction(&[0.9, 0.3], AuctionPrice::First, 0.5, |_| 0);
        assert_eq!(
            out,
            AuctionOutcome::Sold {
                winner: 0,
                price: 0.9
            }
        );
    }

    #[test]
    fn auction_ties_use_the_tie_break_and_price_equals_the_tie() {
        let out = resolve_auction(&[0.8, 0.5, 0.8], AuctionPrice::Second, 0.0, |n| {
            assert_eq!(n, 2);
            1
        });
        assert_eq!(
            out,
            AuctionOutcome::Sold {
                winner: 2,
                price: 0.8
            }
        );
        let out = resolve_auction(&[0.8, 0.5, 0.8], AuctionPrice::Second, 0.0, |_| 0);
        assert_eq!(
            out,
            AuctionOutcome::Sold {
                winner: 0,
                price: 0.8
            }
        );
    }

    #[test]
    fn beta_zero_gatherers_bid_one() {
        // A gatherer with beta = 0 in state 1 has interval [0, 1] and concedes everything.
        let g = r(0.5, 0.0, 10.0);
        assert_eq!(bid(g.interval(1.0).unwrap()), 1.0);
    }
}
