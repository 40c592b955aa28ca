//! The children (gatherers) of the benchmark: spawned as this executable with `child KIND MODE
//! ARG`, pinned where asked, killed and reaped when dropped; and the hunter's side of a case.

use crate::common::{IDLE_BLOCK, Mode, R, err};
use iceoryx2::port::listener::Listener;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The hunter's side of one case.
pub trait Pinger {
    /// One full round trip of iteration `i`, checked.
    fn once(&mut self, i: u32) -> R<()>;
    /// Ask the child to exit, and reap it.
    fn stop(&mut self);
}

/// The CPU the children are pinned to (`pin=same`: 0, `pin=split`: 1), if any.
pub static GATHERER_CPU: std::sync::OnceLock<Option<&'static str>> = std::sync::OnceLock::new();

/// Pin this process to CPU 0 with `taskset` (no unsafe code in this workspace).
pub fn pin_self() -> R<()> {
    let st = Command::new("taskset")
        .args(["-p", "-c", "0", &std::process::id().to_string()])
        .stdout(Stdio::null())
        .status()
        .map_err(err("taskset"))?;
    if st.success() {
        Ok(())
    } else {
        Err(format!("taskset -p -c 0: {st}"))
    }
}

/// A child process of this benchmark; killed and reaped when dropped.
pub struct Kid {
    what: String,
    child: Option<Child>,
}

impl Kid {
    pub fn spawn(args: &[&str]) -> R<Kid> {
        let exe = std::env::current_exe().map_err(err("current_exe"))?;
        let mut cmd = match GATHERER_CPU.get().copied().flatten() {
            // taskset execs the benchmark: the child is still this pid.
            Some(cpu) => {
                let mut c = Command::new("taskset");
                c.arg("-c").arg(cpu).arg(exe);
                c
            }
            None => Command::new(exe),
        };
        let child = cmd
            .arg("child")
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .map_err(err("spawning a child"))?;
        Ok(Kid {
            what: args.join(" "),
            child: Some(child),
        })
    }

    pub fn alive(&mut self) -> bool {
        matches!(self.child.as_mut().map(|c| c.try_wait()), Some(Ok(None)))
    }

    /// Wait up to `grace` for the child to exit by itself, then kill it; reap it either way.
    pub fn finish(&mut self, grace: Duration) {
        let Some(mut c) = self.child.take() else {
            return;
        };
        let end = Instant::now() + grace;
        loop {
            match c.try_wait() {
                Ok(Some(st)) if st.success() => return,
                Ok(Some(st)) => {
                    eprintln!("child `{}` ended with {st}", self.what);
                    return;
                }
                Ok(None) if Instant::now() < end => std::thread::sleep(Duration::from_millis(2)),
                _ => break,
            }
        }
        eprintln!("child `{}` did not exit; killing it", self.what);
        let _ = c.kill();
        let _ = c.wait();
    }
}

impl Drop for Kid {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// What a child's `serve` did once.
pub enum Served {
    /// Answered something: look again at once.
    Busy,
    /// Nothing waited.
    Idle,
    /// The parent asked it to exit.
    Stop,
}

/// How a child waits when idle (block mode) for [`serve_loop`].
pub trait Sleep {
    /// Nothing to serve: wait for a wake-up, at most `t`.
    fn sleep(&mut self, t: Duration);
    /// Something was served.
    fn served(&mut self) {}
}

/// A child's loop: `serve` what waits; when idle, poll on (spin mode, up to `SPIN` since the
/// last answer) and then `sleep` (at most the time it is given). Ends when asked, or when the
/// parent is gone.
pub fn serve_loop(
    mode: Mode,
    parent: u32,
    sleep: &mut dyn Sleep,
    mut serve: impl FnMut() -> R<Served>,
) -> R<()> {
    let mut idle_since = Instant::now();
    loop {
        match serve()? {
            Served::Stop => return Ok(()),
            Served::Busy => {
                idle_since = Instant::now();
                sleep.served();
                continue;
            }
            Served::Idle => {}
        }
        if idle_since.elapsed() < mode.spin() {
            std::hint::spin_loop();
            continue;
        }
        let t = Instant::now();
        sleep.sleep(IDLE_BLOCK);
        if t.elapsed() >= IDLE_BLOCK && std::os::unix::process::parent_id() != parent {
            return Err("the parent is gone".into());
        }
    }
}

/// A blocking wait on an iceoryx2 listener, for [`serve_loop`].
pub struct OnListener<'a, S: iceoryx2::service::Service>(pub &'a Listener<S>);

impl<S: iceoryx2::service::Service> Sleep for OnListener<'_, S> {
    fn sleep(&mut self, t: Duration) {
        let _ = self.0.timed_wait(|_| {}, t);
    }
}

pub fn child(args: &[String]) -> R<()> {
    let parent = std::os::unix::process::parent_id();
    let get = |i: usize| args.get(i).map(String::as_str).unwrap_or("");
    let mode = Mode::parse(get(1));
    match get(0) {
        "hgmp" => crate::hgmp::child(get(2), mode, parent),
        "raw" => crate::raw::child::<hgmp_shm::S>("raw", get(2), mode, parent),
        "sem" => crate::raw::child::<crate::sem::Sem>("sem", get(2), mode, parent),
        "socket" => crate::socket::child(Path::new(get(2)), mode),
        other => Err(format!("unknown child kind {other:?}")),
    }
}
