//! The hasher of the crate's internal maps, whose keys are bit patterns of floats or hashes
//! of them: SipHash, the default, cost more than the rest of a lookup (a tenth of building the
//! interior-point model of a side-17 block with 50 rows).

use std::hash::{BuildHasherDefault, Hasher};

/// A multiply–rotate mix with a fold of the high half down: the maps pick buckets by the low
/// bits, and a plain multiply leaves them depending on the keys' low bits only, which are zero
/// for integers and dyadic values.
#[derive(Default)]
pub(crate) struct MixHasher(u64);

impl Hasher for MixHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut w = [0u8; 8];
            w[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(w));
        }
    }
    fn write_u64(&mut self, v: u64) {
        let x = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        self.0 = x ^ (x >> 32);
    }
}

/// [`MixHasher`] for `HashMap`s.
pub(crate) type MixState = BuildHasherDefault<MixHasher>;

/// [`MixHasher`]'s value over a sequence of words.
pub(crate) fn mix_words(words: impl IntoIterator<Item = u64>) -> u64 {
    let mut h = MixHasher::default();
    for w in words {
        h.write_u64(w);
    }
    h.finish()
}
