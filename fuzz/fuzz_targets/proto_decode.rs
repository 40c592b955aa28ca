//! Fuzz target `proto_decode`: the check `hgmp_fuzzcheck::run("proto_decode", ..)` (see crates/hgmp-fuzzcheck).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    hgmp_fuzzcheck::run("proto_decode", data);
});
