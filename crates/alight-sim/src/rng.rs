//! Seeded random streams: one per noise source, so adding a source never changes the others.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Identifiers of the independent random streams of a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Wind gusts.
    Wind = 1,
    /// The car's start point and direction.
    CarStart = 2,
    /// The car driver's steering and speed noise.
    CarDriver = 3,
    /// The camera stand-in: detection noise, dropouts, latency, false positives.
    Camera = 4,
    /// The image renderer: ground textures, random distractors, sensor noise.
    Render = 5,
}

/// The random stream `id` of the trial with `seed`.
pub fn stream(seed: u64, id: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(id as u64);
    rng
}
