//! `Model::decode` on arbitrary bytes. A decoded model re-encodes (it passed `validate`,
//! which `encode` repeats), the encoding decodes to an equal model, and encoding that
//! again gives the same bytes: decode ∘ encode is the identity the model tests assert.
//! (Not asserted: that the encoding equals the input — postcard accepts some
//! non-canonical bodies.)

use myogrip_shared::model::{MAX_MODEL_BYTES, Model};

pub fn run(input: &[u8]) {
    let Ok(model) = Model::decode(input) else {
        return;
    };
    let mut first = vec![0u8; MAX_MODEL_BYTES];
    let n = model.encode(&mut first).expect("a decoded model encodes");
    assert_eq!(model.encoded_len(), Some(n));
    let first = &first[..n];
    let again = Model::decode(first).expect("an encoded model decodes");
    assert_eq!(again, model);
    let mut second = vec![0u8; MAX_MODEL_BYTES];
    let m = again.encode(&mut second).expect("re-encodes");
    assert_eq!(&second[..m], first);
}
