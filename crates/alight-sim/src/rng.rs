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
    /// The camera stand-in: detection noise (pixel and attitude).
    Camera = 4,
    /// The image renderer: ground textures, random distractors, sensor noise (drawn inside
    /// `alight-render`, which holds this number as `alight_render::rng::RENDER_STREAM`).
    Render = 5,
    /// The faults injected into the detection stream: bursts, dropouts, latency, false positives.
    CameraFaults = 6,
    /// The flight controller's odometry: drift, noise, biases.
    FcOdometry = 7,
    /// The RTK receiver: noise, random outages.
    Rtk = 8,
    /// The rangefinder: noise, dropouts.
    Rangefinder = 9,
    /// `alight eval vision`'s motion blur: which frames, how long, which way (its own stream, so
    /// the scenes the other draws make are those of the eval without blur).
    EvalBlur = 10,
}

/// The random stream `id` of the trial with `seed`.
pub fn stream(seed: u64, id: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(id as u64);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn the_renderer_draws_from_its_own_stream_number() {
        assert_eq!(Stream::Render as u64, alight_render::rng::RENDER_STREAM);
        let a: u64 = stream(7, Stream::Render).random();
        let b: u64 = alight_render::rng::render_stream(7).random();
        assert_eq!(a, b);
        let c: u64 = stream(7, Stream::Camera).random();
        assert_ne!(a, c);
    }
}
