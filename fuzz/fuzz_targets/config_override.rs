//! Fuzz target `config_override`: the check `hgmp_fuzzcheck::run("config_override", ..)` (see crates/hgmp-fuzzcheck).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    hgmp_fuzzcheck::run("config_override", data);
});
