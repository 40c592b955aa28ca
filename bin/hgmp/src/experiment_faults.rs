//! `hgmp experiment faults` (E7): agents killed at a rate, restarted by a policy, a recovery
//! window for a lost gatherer's tasks; in-process, with the faults played at their ticks. Its
//! `--shard` outputs join with `hgmp experiment merge` as the other sweeps'.

use crate::Failure;
use crate::experiment::ExperimentArgs;
use crate::run::TransportKind;

/// The flags E7 does not take.
fn refuse_others(args: &ExperimentArgs) -> Result<(), Failure> {
    let given = [
        ("--missions", args.missions.is_some()),
        ("--transport ipc", args.transport != TransportKind::Inproc),
        ("--degree", args.degree.is_some()),
        ("--d0", args.d0.is_some()),
        ("--full-grid", args.full_grid),
        ("--variants", !args.variants.is_empty()),
    ];
    if let Some((flag, _)) = given.iter().find(|g| g.1) {
        return Err(Failure::Input(format!(
            "`faults` (E7) does not take {flag}: it takes --config, --set, --cells or --seeds \
             (seeds per cell, default 20), --shard, --jobs and --out"
        )));
    }
    if !args.dirs.is_empty() {
        return Err(Failure::Input(format!(
            "unexpected argument `{}`: only `merge` takes directories",
            args.dirs[0].display()
        )));
    }
    Ok(())
}

/// E7's options from the command line (seeds per cell: `--cells N` or `--seeds A..B`).
pub fn options(args: &ExperimentArgs) -> Result<hgmp_lab::faults::Options, Failure> {
    refuse_others(args)?;
    let mut seeds = hgmp_lab::SeedRange { start: 0, end: 20 };
    if let Some(text) = &args.seeds {
        seeds = text.parse().map_err(crate::experiment::failure)?;
    }
    if let Some(n) = args.cells {
        seeds = hgmp_lab::SeedRange::first(n).map_err(crate::experiment::failure)?;
    }
    let shard = match &args.shard {
        Some(text) => Some(text.parse().map_err(crate::experiment::failure)?),
        None => None,
    };
    Ok(hgmp_lab::faults::Options {
        config: args.config.clone(),
        overrides: args.overrides.clone(),
        seeds,
        shard,
    })
}
