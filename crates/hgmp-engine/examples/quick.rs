use hgmp_model::params::Params;
fn main() {
    let mut p = Params::paper();
    p.seed = std::env::args().nth(1).map_or(7, |s| s.parse().unwrap());
    let t = std::time::Instant::now();
    let r = hgmp_engine::run_inproc(&p).unwrap();
    let el = t.elapsed();
    let mut m = r.mission.clone();
    m.eta_t_per_tick.clear();
    println!("{:#?}", m);
    for a in &r.agents { println!("{:?}", a); }
    println!("elapsed {:?}", el);
}
