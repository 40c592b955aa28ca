//! The launcher behind `hgmp run`: starts the world server and one process per agent from the
//! same executable, follows the world's progress, collects its report, and makes sure nothing is
//! left: no child process, no shared-memory file, no runtime directory of the mission.

use crate::env::{MissionEnv, runtime_root};
use crate::error::IpcError;
use crate::slots;
use hgmp_model::messages::AgentId;
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// What to launch.
#[derive(Clone, Debug)]
pub struct LaunchArgs {
    /// The `hgmp` executable to start the processes from.
    pub exe: PathBuf,
    pub mission: Option<String>,
    pub config: Option<PathBuf>,
    pub overrides: Vec<String>,
    pub log_dir: Option<PathBuf>,
    /// More arguments for the world process (`--record FILE`, `--pace-ms MS`).
    pub world_args: Vec<String>,
}

/// One line of the world's progress (`--progress` output).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    pub tick: u32,
    pub iterations: u32,
    pub gathered: u32,
    pub eta_t: f64,
}

impl Progress {
    /// The line the world prints.
    pub fn line(&self) -> String {
        format!(
            "progress {} {} {} {}",
            self.tick, self.iterations, self.gathered, self.eta_t
        )
    }

    pub fn parse(line: &str) -> Option<Progress> {
        let mut it = line.strip_prefix("progress ")?.split(' ');
        Some(Progress {
            tick: it.next()?.parse().ok()?,
            iterations: it.next()?.parse().ok()?,
            gathered: it.next()?.parse().ok()?,
            eta_t: it.next()?.parse().ok()?,
        })
    }
}

/// What a launched mission produced.
#[derive(Clone, Debug)]
pub struct Launched {
    pub mission: String,
    /// The world's JSON report, as it wrote it.
    pub report_json: String,
    pub digests: String,
    /// What was left of the mission after cleanup (should be empty).
    pub leftovers: Vec<PathBuf>,
}

/// Child processes that are killed and reaped when dropped, whatever happened.
struct Children(Vec<(String, Child)>);

impl Children {
    /// Wait up to `grace` for every child to exit by itself, then kill the rest.
    fn finish(&mut self, grace: Duration) {
        let end = Instant::now() + grace;
        for (name, c) in &mut self.0 {
            loop {
                match c.try_wait() {
                    Ok(Some(status)) => {
                        if !status.success() {
                            tracing::warn!("{name} exited with {status}");
                        }
                        break;
                    }
                    Ok(None) if Instant::now() < end => {
                        std::thread::sleep(Duration::from_millis(5))
                    }
                    _ => {
                        tracing::warn!("{name} did not exit in time: killed");
                        let _ = c.kill();
                        let _ = c.wait();
                        break;
                    }
                }
            }
        }
        self.0.clear();
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        for (_, c) in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn log_args(dir: &Option<PathBuf>) -> Vec<String> {
    match dir {
        Some(d) => vec!["--log-dir".into(), d.display().to_string()],
        None => Vec::new(),
    }
}

/// Run a mission as processes: the world, then every agent; `on_progress` sees each tick.
pub fn launch(
    args: &LaunchArgs,
    mut on_progress: impl FnMut(Progress),
) -> Result<Launched, IpcError> {
    let name = args.mission.clone().unwrap_or_else(crate::env::unique_name);
    let env = MissionEnv::new(&name)?;
    let mission = match &args.config {
        Some(p) => hgmp_config::load_mission(p, &args.overrides)?,
        None => hgmp_config::parse_mission("", std::path::Path::new("."), &args.overrides)?,
    };
    let out = runtime_root().join(format!("{name}.out"));
    std::fs::create_dir_all(&out)
        .map_err(|e| IpcError::io(format!("creating {}", out.display()), e))?;
    let (report_path, digests_path) = (out.join("report.json"), out.join("digests.txt"));
    let result = (|| {
        let mut world_cmd = Command::new(&args.exe);
        world_cmd
            .arg("world")
            .arg("--mission")
            .arg(&name)
            .arg("--progress");
        world_cmd
            .arg("--json")
            .arg(&report_path)
            .arg("--digests")
            .arg(&digests_path);
        if let Some(c) = &args.config {
            world_cmd.arg("--config").arg(c);
        }
        for o in &args.overrides {
            world_cmd.arg("--set").arg(o);
        }
        world_cmd
            .args(&args.world_args)
            .args(log_args(&args.log_dir))
            .stdout(Stdio::piped())
            .stdin(Stdio::null());
        let mut world = world_cmd
            .spawn()
            .map_err(|e| IpcError::io("starting the world process", e))?;
        let stdout = world.stdout.take().expect("piped");
        let mut children = Children(vec![("world".into(), world)]);
        for id in slots::agents(&mission.params) {
            children
                .0
                .push((id.to_string(), spawn_agent(args, &name, id)?));
        }
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if let Some(p) = Progress::parse(&line) {
                on_progress(p);
            }
        }
        let status = children.0[0]
            .1
            .wait()
            .map_err(|e| IpcError::io("waiting for the world", e))?;
        children.0.remove(0);
        // The world told the agents to finish; give them a moment, then make sure.
        children.finish(Duration::from_secs(5));
        if !status.success() {
            return Err(IpcError::Other(format!(
                "the world process of mission {name} failed ({status})"
            )));
        }
        let report_json = std::fs::read_to_string(&report_path)
            .map_err(|e| IpcError::io(format!("reading {}", report_path.display()), e))?;
        let digests = std::fs::read_to_string(&digests_path).unwrap_or_default();
        Ok((report_json, digests))
    })();
    env.cleanup();
    let _ = std::fs::remove_dir_all(&out);
    let leftovers = env.leftovers();
    let (report_json, digests) = result?;
    Ok(Launched {
        mission: name,
        report_json,
        digests,
        leftovers,
    })
}

fn spawn_agent(args: &LaunchArgs, mission: &str, id: AgentId) -> Result<Child, IpcError> {
    Command::new(&args.exe)
        .arg(id.role.name())
        .arg("--mission")
        .arg(mission)
        .arg("--id")
        .arg(id.index.to_string())
        .args(log_args(&args.log_dir))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .map_err(|e| IpcError::io(format!("starting {id}"), e))
}
