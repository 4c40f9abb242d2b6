//! The renderer's random stream: stream 5 of the trial's seed (ChaCha8), the number the
//! simulator's stream table (`alight_sim::rng::Stream::Render`) reserves for it, so that adding
//! another noise source to the world never changes an image.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The stream number of the renderer among a trial's random streams.
pub const RENDER_STREAM: u64 = 5;

/// The renderer's random stream for the trial `seed`.
pub fn render_stream(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(RENDER_STREAM);
    rng
}
