//! Fuzz target `map_file`: the check `hgmp_fuzzcheck::run("map_file", ..)` (see crates/hgmp-fuzzcheck).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    hgmp_fuzzcheck::run("map_file", data);
});
