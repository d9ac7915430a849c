//! Arbitrary bytes as a CSV demonstration: parse strictly and with cleaning; whatever
//! parses is learned (few kernels) and rolled out.
#![no_main]
use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(tr) = dmpkit::io::parse_csv("fuzz.csv", &text) {
        common::finite(&tr);
        if tr.len() * tr.dims() <= 100_000 {
            common::learn_both(&tr, &dmpkit::LearnOptions::with_basis(5));
        }
    }
    if let Ok((tr, _)) = dmpkit::io::parse_csv_cleaned("fuzz.csv", &text) {
        common::finite(&tr);
    }
});
