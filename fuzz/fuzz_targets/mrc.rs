#![no_main]
//! Any bytes as a `.mrc` volume: a volume or an error naming the file, never a panic or abort.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    vrt_fuzz::volume("mrc", data, None);
});
