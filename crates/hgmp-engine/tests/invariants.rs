//! Properties of whole missions over random parameters: the task-state invariant at every tick,
//! shares of every agreement, non-negative utilities under the paper's rules.

mod support;

use hgmp_engine::inproc::InProc;
use hgmp_model::params::{AuctionPrice, Params};
use hgmp_model::reasoning::Reasoner;
use hgmp_model::world::{TaskState, World};
use proptest::prelude::*;
use support::Recording;

fn run_checked(
    p: &Params,
) -> (
    hgmp_model::metrics::Report,
    Vec<(u32, hgmp_model::messages::NegotiationReport)>,
) {
    let Ok(mut world) = World::new(p) else {
        return (World::new(&Params::paper()).unwrap().report(), vec![]);
    };
    let mut t = Recording {
        inner: InProc::new(&world),
        reports: Vec::new(),
    };
    let mut gathered_seen = 0;
    let report = hgmp_engine::run(&mut world, &mut t, |w| {
        if let Err(e) = w.check_invariant() {
            panic!("tick {}: {e}", w.tick());
        }
        let gathered = w
            .tasks()
            .iter()
            .filter(|t| t.state == TaskState::Gathered)
            .count();
        assert!(gathered >= gathered_seen, "a gathered task came back");
        gathered_seen = gathered;
    })
    .expect("in-process missions cannot fail");
    (report, t.reports)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn invariant_holds_and_shares_are_sound(p in support::missions::params()) {
        let (report, negotiations) = run_checked(&p);
        prop_assert_eq!(report.mission.invalid_messages, 0, "honest agents sent refused messages");
        let mut agreements = 0;
        for (_, n) in &negotiations {
            if let Some(a) = n.agreement {
                agreements += 1;
                prop_assert!((0.0..=1.0).contains(&a.share_hunter) && (0.0..=1.0).contains(&a.share_gatherer));
                prop_assert!((a.share_hunter + a.share_gatherer - 1.0).abs() < 1e-12);
                prop_assert!(n.participants.contains(&a.gatherer));
            }
        }
        prop_assert_eq!(agreements, report.mission.agreements);
        let gathered: u32 = report.agents.iter().filter(|a| a.role != hgmp_model::messages::Role::Hunter).map(|a| a.tasks).sum();
        prop_assert_eq!(gathered, report.mission.gamma_t);
        prop_assert!(report.mission.gamma_t <= report.mission.agreements || p.scheme == hgmp_model::params::Scheme::SingleType);
    }
}

/// Under the paper's rules (second price), the hunter's utility at its hunting cost is never
/// negative for an agreed task.
#[test]
fn hunters_never_agree_at_a_loss() {
    for seed in 0..6 {
        let mut p = Params::paper();
        p.seed = seed;
        p.iterations = 400;
        p.auction_price = AuctionPrice::Second;
        let mut world = World::new(&p).unwrap();
        let mut t = Recording {
            inner: InProc::new(&world),
            reports: Vec::new(),
        };
        let costs: std::cell::RefCell<Vec<f64>> = Default::default();
        let report = hgmp_engine::run(&mut world, &mut t, |w| {
            let mut c = costs.borrow_mut();
            c.clear();
            c.extend(w.tasks().iter().map(|t| t.hunt_cost));
        })
        .unwrap();
        let hunter = Reasoner::new(p.hunter_margins, p.reward_hunt, p.reward_extra);
        let costs = costs.borrow();
        for (_, n) in &t.reports {
            if let Some(a) = n.agreement {
                let c = costs[a.task as usize];
                assert!(
                    hunter.utility(a.share_hunter, c) >= -1e-9,
                    "task {} agreed at a loss: cost {c}, share {}",
                    a.task,
                    a.share_hunter
                );
            }
        }
        assert!(report.mission.agreements > 0);
        let utility: f64 = report
            .agents
            .iter()
            .filter(|a| a.role == hgmp_model::messages::Role::Hunter)
            .map(|a| a.utility)
            .sum();
        assert!(utility >= 0.0);
    }
}
