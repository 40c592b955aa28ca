//! The allocators a host can build, by name: the built-in ones, and those an executable
//! registers before it hands over to HGMP (`docs/allocators.md`). A host (the in-process
//! transport, an agent process) builds each gatherer's gatherer-side allocator from here.

use hgmp_model::allocator::{Decision, GathererAllocator, Setup, Turn};
use hgmp_model::cbba::Cbba;
use hgmp_model::greedy::Greedy;
use hgmp_model::limits::allocator_name_ok;
use hgmp_model::params::{Allocator, Params, Scheme, TaskRoute};
use std::sync::Arc;
use thiserror::Error;

/// Builds one gatherer's allocator.
pub type Make = Arc<dyn Fn(&Setup) -> Box<dyn GathererAllocator> + Send + Sync>;

/// A registered allocator: its name, how to build it, and whether it may message other
/// gatherers (the in-process engine and the `peer` service carry such messages; the Zenoh
/// bridge carries them between hosts).
#[derive(Clone)]
struct Entry {
    name: String,
    make: Make,
    talks: bool,
}

/// A registry's refusal.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum AllocError {
    #[error("no allocator is named {name:?} here (known: {known})")]
    Unknown { name: String, known: String },
    #[error(
        "cannot register an allocator named {name:?}: it is built in, registered already, or not \
         1 to 32 of a-z, 0-9, - and _ from a letter"
    )]
    BadName { name: String },
    #[error(
        "this gatherer brings its own allocator, but the mission's allocator {name:?} has no \
         gatherer-side one for it to take the place of (greedy, cbba or a registered one has)"
    )]
    NoSeat { name: String },
}

/// See the module doc.
#[derive(Clone, Default)]
pub struct Registry {
    own: Vec<Entry>,
    /// What every gatherer-side allocator is, whatever the mission names ([`Registry::instead`]).
    instead: Option<Make>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.names()).finish()
    }
}

impl Registry {
    /// The built-in allocators only.
    pub fn built_in() -> Self {
        Registry::default()
    }

    /// Register a user's gatherer-side allocator under `name` (what `allocator = "NAME"`
    /// selects). It may send messages to other gatherers, so a mission with gatherers on
    /// other hosts refuses it: see [`Registry::register_silent`].
    pub fn register(
        &mut self,
        name: &str,
        make: impl Fn(&Setup) -> Box<dyn GathererAllocator> + Send + Sync + 'static,
    ) -> Result<&mut Self, AllocError> {
        self.add(name, Arc::new(make), true)
    }

    /// Register an allocator that sends no messages to other gatherers (its `Decision`s'
    /// messages are dropped, in every transport alike).
    pub fn register_silent(
        &mut self,
        name: &str,
        make: impl Fn(&Setup) -> Box<dyn GathererAllocator> + Send + Sync + 'static,
    ) -> Result<&mut Self, AllocError> {
        let make: Make =
            Arc::new(move |s: &Setup| -> Box<dyn GathererAllocator> { Box::new(Silent(make(s))) });
        self.add(name, make, false)
    }

    fn add(&mut self, name: &str, make: Make, talks: bool) -> Result<&mut Self, AllocError> {
        let taken = !matches!(Allocator::from_name(name), Allocator::Own(_))
            || self.own.iter().any(|e| e.name == name);
        if taken || !allocator_name_ok(name) {
            return Err(AllocError::BadName { name: name.into() });
        }
        self.own.push(Entry {
            name: name.to_owned(),
            make,
            talks,
        });
        Ok(self)
    }

    /// Whether the mission's allocator may send gatherer-to-gatherer messages (CBBA, a user's
    /// registered with [`Registry::register`]).
    pub fn talks(&self, params: &Params) -> bool {
        match &params.allocator {
            Allocator::Cbba => true,
            Allocator::Own(name) => self.own.iter().any(|e| e.name == *name && e.talks),
            _ => false,
        }
    }

    /// Every gatherer-side allocator it makes is `make`'s, whatever allocator with one the
    /// mission names (greedy, CBBA, a registered one, known here or not): an agent process
    /// that brings its own allocator to a mission (`python -m hgmp.agent --allocator`). A
    /// mission whose gatherers have none (the paper's scheme, SSI, central) is refused by
    /// [`Registry::check`].
    pub fn instead(
        mut self,
        make: impl Fn(&Setup) -> Box<dyn GathererAllocator> + Send + Sync + 'static,
    ) -> Self {
        self.instead = Some(Arc::new(make));
        self
    }

    /// Every name it knows: the built-in ones, then the registered ones.
    pub fn names(&self) -> Vec<String> {
        Allocator::BUILT_IN
            .iter()
            .map(|a| a.name().to_owned())
            .chain(self.own.iter().map(|e| e.name.clone()))
            .collect()
    }

    /// Whether it can run the mission's allocator.
    pub fn check(&self, params: &Params) -> Result<(), AllocError> {
        if self.instead.is_some() {
            return if params.allocator.route() == TaskRoute::Claims {
                Ok(())
            } else {
                Err(AllocError::NoSeat {
                    name: params.allocator.name().to_owned(),
                })
            };
        }
        match &params.allocator {
            Allocator::Own(name) if params.scheme == Scheme::HunterGatherer => {
                if self.own.iter().any(|e| e.name == *name) {
                    Ok(())
                } else {
                    Err(AllocError::Unknown {
                        name: name.clone(),
                        known: self.names().join(", "),
                    })
                }
            }
            _ => Ok(()),
        }
    }

    /// The gatherer-side allocator of gatherer `gatherer` of the mission, for the allocators
    /// that have one (greedy, CBBA, a registered one).
    pub fn make(&self, params: &Params, gatherer: u32) -> Option<Box<dyn GathererAllocator>> {
        let setup = Setup {
            gatherer,
            gatherers: params.gatherers,
            hunters: params.hunters,
            queue: params.gatherer_queue,
            seed: params.seed,
        };
        if let Some(make) = &self.instead
            && params.allocator.route() == TaskRoute::Claims
        {
            return Some(make(&setup));
        }
        match &params.allocator {
            Allocator::Greedy => Some(Box::new(Greedy)),
            Allocator::Cbba => Some(Box::new(Cbba::new(&setup))),
            Allocator::Own(name) => self
                .own
                .iter()
                .find(|e| e.name == *name)
                .map(|e| (e.make)(&setup)),
            _ => None,
        }
    }
}

/// An allocator registered as silent: what it decides, without messages.
struct Silent(Box<dyn GathererAllocator>);

impl GathererAllocator for Silent {
    fn decide(&mut self, turn: &Turn) -> Decision {
        let mut d = self.0.decide(turn);
        d.messages.clear();
        d
    }
}
