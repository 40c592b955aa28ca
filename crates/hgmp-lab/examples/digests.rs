//! Prints the report (JSON) and every tick's digest of seeds 0..3 of a config, in-process:
//! `cargo run --release -p hgmp-lab --example digests -- CONFIG [KEY=VALUE ...]`. For comparing
//! missions across versions of the model (the same output = the same missions).
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(config) = args.get(1) else {
        eprintln!("usage: digests CONFIG [KEY=VALUE ...]");
        std::process::exit(2);
    };
    for seed in 0..3u64 {
        let mut overrides = args[2..].to_vec();
        overrides.push(format!("mission.seed={seed}"));
        let p = match hgmp_config::load(std::path::Path::new(config), &overrides) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(2);
            }
        };
        let mut out = String::new();
        let report = hgmp_engine::mission::run_inproc_observed(&p, |w| {
            out.push_str(&hgmp_engine::mission::digest_line(w))
        })
        .expect("mission");
        println!("{}", serde_json::to_string(&report).expect("json"));
        print!("{out}");
    }
}
