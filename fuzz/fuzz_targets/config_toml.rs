//! Fuzz target `config_toml`: the check `hgmp_fuzzcheck::run("config_toml", ..)` (see crates/hgmp-fuzzcheck).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    hgmp_fuzzcheck::run("config_toml", data);
});
