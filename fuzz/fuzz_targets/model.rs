//! Arbitrary bytes as a model file: whatever loads runs (briefly, finitely) and saves to a
//! file that loads to the same model.
#![no_main]
use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match dmpkit::Model::from_json(&text) {
        Ok(m) => {
            common::run(&m);
            let back = dmpkit::Model::from_json(&m.to_json()).expect("a loaded model saves");
            // the model itself, not only its file: a field read but not written shows here
            assert_eq!(back, m);
        }
        Err(e) => assert!(!e.to_string().contains('\n')),
    }
});
