//! Tests of `bells.rs`: rings and waits in threads of one process, on a real bells file.

use super::*;

use crate::test_env::env;

/// The timeout of waits that a ring must end: far beyond any scheduling delay.
const LONG: Duration = Duration::from_secs(60);

#[test]
fn a_ring_before_the_wait_ends_it_at_once_and_a_quiet_wait_times_out() {
    let env = env();
    let made = Bells::create(&env, 2).unwrap();
    let opened = Bells::open(&env, Instant::now()).unwrap();
    let mut w = made.waiter(Door::Slot(1));
    opened.ring(Door::Slot(1));
    let t = Instant::now();
    // A wait the ring did not end lasts its whole minute: half of it tells them apart on any
    // machine, however loaded.
    w.wait(LONG);
    assert!(
        t.elapsed() < LONG / 2,
        "the ring before the wait did not end it"
    );
    let t = Instant::now();
    w.wait(Duration::from_millis(30));
    assert!(t.elapsed() >= Duration::from_millis(25));
    // Another door's ring does not end this one's wait.
    opened.ring(Door::World);
    let t = Instant::now();
    w.wait(Duration::from_millis(30));
    assert!(t.elapsed() >= Duration::from_millis(25));
    env.cleanup();
    assert!(!env.iox_root.exists());
}

#[test]
fn a_sleeper_is_woken_by_another_thread_and_doors_out_of_range_do_nothing() {
    let env = env();
    let b = Bells::create(&env, 1).unwrap();
    let mut w = b.waiter(Door::World);
    let ringer = b.clone();
    let t = Instant::now();
    let h = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(20));
        ringer.ring(Door::World);
    });
    w.wait(LONG);
    assert!(t.elapsed() < LONG / 2, "the ring did not wake the sleeper");
    h.join().unwrap();
    b.ring(Door::Slot(7));
    assert!(!b.evented(Door::Slot(7)));
    b.wait_by_event(Door::Slot(0));
    assert!(b.evented(Door::Slot(0)) && !b.evented(Door::World));
}

#[test]
fn everyones_door_wakes_every_agent_and_not_the_world() {
    let env = env();
    let b = Bells::create(&env, 3).unwrap();
    if !b.broadcast() {
        without_futex_waitv(&b);
        return;
    }
    let mut agents: Vec<Waiter> = (0..3).map(|s| b.waiter(Door::Slot(s))).collect();
    let mut world = b.waiter(Door::World);
    let sleepers: Vec<_> = agents
        .drain(..)
        .map(|mut w| {
            std::thread::spawn(move || {
                let t = Instant::now();
                w.wait(LONG);
                t.elapsed()
            })
        })
        .collect();
    std::thread::sleep(Duration::from_millis(30));
    b.ring(Door::Everyone);
    for s in sleepers {
        assert!(
            s.join().unwrap() < LONG / 2,
            "an agent slept through everyone's door"
        );
    }
    let t = Instant::now();
    world.wait(Duration::from_millis(30));
    assert!(
        t.elapsed() >= Duration::from_millis(25),
        "the world woke too"
    );
}

/// A kernel without `futex_waitv` (before Linux 5.16) is not something to install: the
/// broadcast cannot be tested there, so the test fails under `HGMP_REQUIRE_ALL` (a CI on such
/// a kernel sets it to 0, knowingly); else it checks the fallback: agents wait at their own
/// doors only (the world then rings each), so everyone's door wakes nobody.
fn without_futex_waitv(b: &Bells) {
    let why = "this kernel has no futex_waitv (Linux 5.16+), so the broadcast wake-up cannot be \
               tested; that is not installable: run on a newer kernel";
    let required = std::env::var("HGMP_REQUIRE_ALL").is_ok_and(|v| !v.is_empty() && v != "0");
    assert!(!required, "{why} (or set HGMP_REQUIRE_ALL=0, knowingly)");
    eprintln!("SKIPPED everyones_door_wakes_every_agent_and_not_the_world: {why}");
    let mut w = b.waiter(Door::Slot(0));
    b.ring(Door::Everyone);
    let t = Instant::now();
    w.wait(Duration::from_millis(30));
    assert!(
        t.elapsed() >= Duration::from_millis(25),
        "a wake at everyone's door"
    );
}

#[test]
fn a_file_that_is_not_a_bells_file_is_named() {
    let env = env();
    std::fs::create_dir_all(&env.iox_root).unwrap();
    std::fs::write(path_of(&env), vec![7u8; 4096]).unwrap();
    let e = Bells::open(&env, Instant::now()).unwrap_err().to_string();
    assert!(e.contains("bells") && e.contains("version"), "{e}");
}

/// A poll that did not pay stops the next `SKIP_POLLS` windows, then they come back.
#[test]
fn polls_stop_after_a_miss_for_a_while() {
    let mut p = Polls::default();
    assert!(p.window(POLL_WINDOW).is_some());
    assert!(
        p.window(POLL_WINDOW).is_some(),
        "a window that paid changes nothing"
    );
    p.missed();
    for _ in 0..SKIP_POLLS {
        assert!(p.window(POLL_WINDOW).is_none());
    }
    assert!(p.window(POLL_WINDOW).is_some(), "polls again");
}
