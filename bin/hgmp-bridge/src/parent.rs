//! The bridge's side of its link to the `hgmp` process that started it (`--parent PID`): it
//! dies with that process (the parent-death signal, as a thread of it would), takes the end of
//! its standard input as the request to finish, and says on standard output that it is up or
//! why it failed (`hgmp_shm::BridgeSays`). Started by hand, it does none of that and says
//! what went wrong on standard error, as `hgmp` does.

use hgmp_shm::BridgeSays;
use std::io::Read;
use std::process::ExitCode;
use std::sync::Mutex;

/// How the bridge ended.
pub enum Outcome {
    Done,
    Input(String),
    Run(String),
}

/// The process that started this one, if one did.
pub struct Parent {
    pid: Option<u32>,
    /// Standard output, one record at a time (the watcher writes from one thread, the others
    /// once each).
    out: Mutex<std::io::Stdout>,
}

impl Parent {
    /// The link to `pid`, the parent `hgmp` names. If it is gone already (it died before this
    /// process could ask to die with it), so is this process.
    pub fn new(pid: Option<u32>) -> Parent {
        if let Some(pid) = pid {
            let sig = Some(rustix::process::Signal::KILL);
            let set = rustix::process::set_parent_process_death_signal(sig);
            let ppid = rustix::process::getppid().map(|p| p.as_raw_pid() as u32);
            if set.is_err() || ppid != Some(pid) {
                std::process::exit(1);
            }
        }
        Parent {
            pid,
            out: Mutex::new(std::io::stdout()),
        }
    }

    /// Write `r` to standard output; false if nobody reads it any more.
    pub fn say(&self, r: &BridgeSays) -> bool {
        let mut out = self.out.lock().unwrap_or_else(|e| e.into_inner());
        r.write_to(&mut *out).is_ok()
    }

    /// The bridge is up: tell the parent, and call `finish` when its standard input ends (the
    /// parent asks the bridge to finish, or is gone).
    pub fn up(&self, finish: impl FnOnce() + Send + 'static) {
        if self.pid.is_none() {
            return;
        }
        self.say(&BridgeSays::Up);
        let watch = std::thread::Builder::new()
            .name("parent".into())
            .spawn(move || {
                let mut buf = [0u8; 64];
                let mut input = std::io::stdin().lock();
                // Bounded by the parent: it writes nothing and closes its end once.
                while matches!(input.read(&mut buf), Ok(n) if n > 0) {}
                finish();
            });
        if let Err(e) = watch {
            tracing::warn!("cannot watch standard input: {e}");
        }
    }

    /// Say how the bridge ended (to the parent, or on standard error) and its exit code.
    pub fn end(&self, outcome: Outcome) -> ExitCode {
        let (input, why) = match outcome {
            Outcome::Done => return ExitCode::SUCCESS,
            Outcome::Input(why) => (true, why),
            Outcome::Run(why) => (false, why),
        };
        let said = self.pid.is_some()
            && self.say(&BridgeSays::Failed {
                input,
                why: why.clone(),
            });
        if !said {
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "error: {why}");
        }
        ExitCode::from(if input { 2 } else { 1 })
    }
}
