//! A transport that loses agents mid-mission (as the iceoryx2 runtime does when one dies or
//! stops answering): their tasks go back to hidden, nothing is lost or counted twice, and the
//! mission goes on with the others.

use hgmp_engine::host::Agent;
use hgmp_engine::inproc::InProc;
use hgmp_engine::transport::{Announced, Transport, TransportError};
use hgmp_model::faults::Cut;
use hgmp_model::messages::{AgentId, Announcement, MapShare, NegotiationReport, Observation, Step};
use hgmp_model::metrics::Report;
use hgmp_model::params::Params;
use hgmp_model::world::{Noticed, TaskState, TickEvent, World};

/// In-process agents, except that `lose` go silent from the given tick on, and `back` come
/// back with a fresh state at the given tick.
struct Losing {
    inner: InProc,
    lose: Vec<(u32, AgentId)>,
    lost: Vec<AgentId>,
    pending: Vec<AgentId>,
    back: Vec<(u32, Agent)>,
}

impl Losing {
    fn new(world: &World, lose: Vec<(u32, AgentId)>) -> Self {
        Losing {
            inner: InProc::new(world),
            lose,
            lost: Vec::new(),
            pending: Vec::new(),
            back: Vec::new(),
        }
    }

    /// `id` restarts (a fresh state machine) at `tick`.
    fn restart_at(&mut self, world: &World, tick: u32, id: AgentId) {
        let fresh = Agent::new(
            id,
            world.params(),
            world.grid().clone(),
            world.discs().clone(),
        );
        self.back.push((tick, fresh));
    }
}

impl Losing {
    fn silenced(&self, id: AgentId) -> bool {
        self.lost.contains(&id)
    }
}

impl Transport for Losing {
    fn begin_tick(&mut self, tick: u32) -> Result<Vec<TickEvent>, TransportError> {
        let mut back = Vec::new();
        for (t, agent) in std::mem::take(&mut self.back) {
            if t == tick {
                let id = agent.id();
                self.lost.retain(|l| *l != id);
                self.lose.retain(|l| l.1 != id || l.0 > tick);
                assert!(self.inner.replace(agent));
                back.push(TickEvent::Rejoined {
                    agent: id,
                    restarted: true,
                });
            } else {
                self.back.push((t, agent));
            }
        }
        Ok(back)
    }
    fn observe(&mut self, tick: u32, o: Vec<(AgentId, Observation)>) -> Result<(), TransportError> {
        for &(t, id) in &self.lose {
            if t == tick && !self.lost.contains(&id) {
                self.lost.push(id);
                self.pending.push(id);
            }
        }
        self.inner.observe(tick, o)
    }
    fn announce(&mut self, tick: u32) -> Result<Announced, TransportError> {
        let mut a = self.inner.announce(tick)?;
        let lost = self.lost.clone();
        a.shares.retain(|s| !lost.contains(&s.from));
        a.announcements
            .retain(|x| !lost.contains(&AgentId::hunter(x.hunter)));
        a.drops
            .retain(|x| !lost.contains(&AgentId::hunter(x.hunter)));
        Ok(a)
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
        let mut r = self.inner.negotiate(tick)?;
        r.retain(|x| !self.silenced(AgentId::hunter(x.hunter)));
        Ok(r)
    }
    fn moves(&mut self, tick: u32) -> Result<Vec<(AgentId, Step)>, TransportError> {
        let mut m = self.inner.moves(tick)?;
        m.retain(|(id, _)| !self.silenced(*id));
        Ok(m)
    }
    fn finish(&mut self, report: &Report) -> Result<(), TransportError> {
        self.inner.finish(report)
    }
    fn take_lost(&mut self) -> Vec<TickEvent> {
        let lost = std::mem::take(&mut self.pending);
        lost.into_iter()
            .map(|agent| TickEvent::Lost {
                agent,
                cut: Cut::End,
                noticed: Noticed::Runtime,
            })
            .collect()
    }
}

#[test]
fn lost_agents_return_their_tasks_and_the_mission_goes_on() {
    let mut returned = 0;
    for seed in 0..4 {
        let mut p = Params::paper();
        p.seed = seed;
        p.gatherer_queue = 10;
        // Tasks go back at once (the recovery window is tested below).
        p.recovery_window = 0;
        let mut world = World::new(&p).unwrap();
        let lose = vec![
            (150, AgentId::gatherer(0)),
            (250, AgentId::hunter(1)),
            (400, AgentId::hunter(2)),
        ];
        let mut t = Losing::new(&world, lose.clone());
        let mut frozen: Vec<(AgentId, u32)> = Vec::new();
        let report = hgmp_engine::run(&mut world, &mut t, |w| {
            w.check_invariant()
                .unwrap_or_else(|e| panic!("seed {seed} tick {}: {e}", w.tick()));
            for &(tick, id) in &lose {
                if w.tick() > tick {
                    // Nothing is held by, assigned to or claimed by a lost agent.
                    for task in w.tasks() {
                        let theirs = match task.state {
                            TaskState::Held { hunter } => AgentId::hunter(hunter) == id,
                            TaskState::Assigned { agent } => agent == id,
                            _ => false,
                        };
                        assert!(
                            !theirs,
                            "seed {seed}: task {} still with lost {id}",
                            task.id
                        );
                    }
                }
                if w.tick() == tick + 2 {
                    frozen.push((id, w.report().agent(id).unwrap().tasks));
                }
            }
        })
        .unwrap();
        assert_eq!(report.mission.agents_lost, 3);
        returned += report.mission.tasks_returned;
        for (id, tasks) in frozen {
            assert_eq!(
                report.agent(id).unwrap().tasks,
                tasks,
                "seed {seed}: lost {id} kept working"
            );
        }
        // The others go on: the remaining gatherer still gathers after the first loss.
        assert!(
            report.agent(AgentId::gatherer(1)).unwrap().tasks > 0 || report.mission.gathered > 0
        );
        assert_eq!(report.mission.ticks, p.iterations);
    }
    // The losses did hit agents with tasks (a gatherer with a plan of up to 10, holding hunters).
    assert!(
        returned > 0,
        "no task was ever returned: the test does not test anything"
    );
}

/// Tasks assigned to `id` in `w`.
fn assigned_to(w: &World, id: AgentId) -> usize {
    w.tasks()
        .iter()
        .filter(|t| t.state == TaskState::Assigned { agent: id })
        .count()
}

#[test]
fn a_gatherer_back_within_the_window_gets_its_tasks_back() {
    let (mut recovered, mut gathered_after) = (0, 0);
    for seed in 0..4 {
        let mut p = Params::paper();
        p.seed = seed;
        p.gatherer_queue = 10;
        p.recovery_window = 20;
        let g = AgentId::gatherer(0);
        let mut world = World::new(&p).unwrap();
        let mut t = Losing::new(&world, vec![(150, g)]);
        t.restart_at(&world, 155, g);
        let mut before = 0;
        let report = hgmp_engine::run(&mut world, &mut t, |w| {
            w.check_invariant()
                .unwrap_or_else(|e| panic!("seed {seed} tick {}: {e}", w.tick()));
            // w.tick() is the next tick: 151 after tick 150, when the loss was reported.
            match w.tick() {
                151 => before = assigned_to(w, g),
                152..=155 => assert_eq!(assigned_to(w, g), before, "seed {seed}: kept"),
                _ => {}
            }
        })
        .unwrap();
        assert_eq!(report.mission.agents_lost, 1);
        assert_eq!(report.mission.agents_rejoined, 1);
        assert_eq!(report.mission.tasks_recovered as usize, before);
        assert_eq!(report.mission.tasks_returned, 0, "seed {seed}");
        assert_eq!((report.tasks.lost, report.tasks.duplicated), (0, 0));
        recovered += before;
        gathered_after += report.agent(g).unwrap().tasks;
    }
    assert!(
        recovered > 0,
        "the lost gatherer never had a task: nothing tested"
    );
    assert!(gathered_after > 0);
}

#[test]
fn past_the_window_the_tasks_go_back_to_hidden() {
    let mut returned = 0;
    for seed in 0..4 {
        let mut p = Params::paper();
        p.seed = seed;
        p.gatherer_queue = 10;
        p.recovery_window = 5;
        let g = AgentId::gatherer(0);
        let mut world = World::new(&p).unwrap();
        let mut t = Losing::new(&world, vec![(150, g)]);
        t.restart_at(&world, 300, g);
        let mut held = 0;
        let report = hgmp_engine::run(&mut world, &mut t, |w| {
            w.check_invariant().unwrap();
            match w.tick() {
                151 => held = assigned_to(w, g),
                // Lost in tick 150: its tasks wait through tick 154, are back at the end of 155.
                155 => assert_eq!(assigned_to(w, g), held),
                156..=300 => assert_eq!(assigned_to(w, g), 0, "seed {seed}"),
                _ => {}
            }
        })
        .unwrap();
        // Also counted: agreements that hunters reported with the lost gatherer (this test's
        // transport still lets its state machine answer them; the world refuses them).
        assert!(report.mission.tasks_returned as usize >= held);
        assert_eq!(report.mission.tasks_recovered, 0);
        assert_eq!(report.mission.agents_rejoined, 1);
        assert_eq!((report.tasks.lost, report.tasks.duplicated), (0, 0));
        returned += held;
    }
    assert!(returned > 0);
}
