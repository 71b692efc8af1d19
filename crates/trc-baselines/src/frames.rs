//! Pseudo-random percept frames for benchmarks, from a fixed seed, so every
//! engine and every run sees the same inputs.
//!
//! A truth percept is exactly 1 with probability 1/4, exactly 0 with 1/4,
//! else uniform in (0, 1): crisp programs (cut 1.0) then see a mix of true and
//! false conditions, fuzzy ones graded values. A numeric percept is uniform in
//! [−2, 2].

use trc_ir::{InputKind, Netlist};

/// The seed `trc bench` and `cargo bench` use.
pub const SEED: u64 = 0x7EE0_5EED;

/// SplitMix64: tiny, deterministic, good enough for benchmark inputs.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// How many frames a benchmark cycles through: 256, or fewer (at least 4)
/// so that the ring stays within [`RING_BYTES`].
///
/// Why a cap: a controller ticks on the frame its sensors have just written,
/// which is in cache. A ring of 256 frames of a 10 000-rule program's 8 000
/// percepts is 16 MB, so every tick would start with cache misses on a cold
/// frame, and the benchmark would time the memory system, the same for every
/// engine, rather than the engines.
pub fn ring_len(netlist: &Netlist) -> usize {
    let frame = 8 * netlist.inputs.len().max(1);
    (RING_BYTES / frame).clamp(4, 256)
}

/// The most bytes of frames [`ring_len`] lets a benchmark cycle through.
pub const RING_BYTES: usize = 1 << 20;

/// `count` frames of one value per [`Netlist::inputs`], concatenated.
pub fn frames(netlist: &Netlist, count: usize, seed: u64) -> Vec<f64> {
    let mut rng = SplitMix(seed);
    let mut out = Vec::with_capacity(count * netlist.inputs.len());
    for _ in 0..count {
        for input in &netlist.inputs {
            let v = match input.kind {
                InputKind::Truth => match rng.next_u64() % 4 {
                    0 => 1.0,
                    1 => 0.0,
                    _ => rng.unit(),
                },
                InputKind::Number => -2.0 + 4.0 * rng.unit(),
            };
            out.push(v);
        }
    }
    out
}
