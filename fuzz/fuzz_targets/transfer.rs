#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| myogrip_fuzz::transfer::run(data));
