//! The rendered camera: at every frame time the renderer draws the image the camera sees from the
//! true UAV and car states; the images wait, with their exposure times, for the stack's perception
//! to take them (`alight sim --camera rendered`). The world supplies images, never detections.

use crate::car::CarTrajectory;
use alight_msgs::road::Track;
use alight_msgs::{Time, UavState};
use alight_render::{RenderConfig, RenderError, Renderer};
use alight_vision::{CameraMount, FisheyeCamera};

/// Images that can wait to be taken (at 93 fps, two arrive within a 10 ms control period).
pub const IMAGE_CAPACITY: usize = 4;

/// Renderer → a small ring of exposed images.
pub struct RenderedCamera {
    renderer: Renderer,
    period: Time,
    images: Vec<Vec<u8>>,
    times: [Time; IMAGE_CAPACITY],
    head: usize,
    len: usize,
    overflow: u64,
    failed: u64,
}

impl RenderedCamera {
    /// The camera `camera` on `mount`, at `rate_hz`, rendering the scene of `render` (and the
    /// road `track`) for the trial `seed`; frames on rayon's pool when `parallel`.
    pub fn new(
        render: &RenderConfig,
        camera: &FisheyeCamera,
        mount: &CameraMount,
        rate_hz: f64,
        track: Option<&Track>,
        seed: u64,
        parallel: bool,
    ) -> Result<Self, RenderError> {
        let mut renderer = Renderer::new(render, camera, mount, track, seed)?;
        renderer.set_parallel(parallel);
        let n = (camera.width() * camera.height()) as usize;
        Ok(RenderedCamera {
            renderer,
            period: Time::period_of_hz(rate_hz),
            images: (0..IMAGE_CAPACITY).map(|_| vec![0; n]).collect(),
            times: [Time::ZERO; IMAGE_CAPACITY],
            head: 0,
            len: 0,
            overflow: 0,
            failed: 0,
        })
    }

    /// The camera model.
    pub fn camera(&self) -> &FisheyeCamera {
        self.renderer.camera()
    }

    /// Images discarded because nobody took them.
    pub fn overflow_count(&self) -> u64 {
        self.overflow
    }

    /// Frames that could not be rendered (a non-finite state).
    pub fn failed_count(&self) -> u64 {
        self.failed
    }

    /// Expose every frame due by `now` (see `CameraStandIn::capture_due`).
    pub fn capture_due(&mut self, next: &mut Time, now: Time, uav: &UavState, car: &CarTrajectory) {
        while *next <= now {
            let t = *next;
            let c = car.interpolated_state(t);
            if self.len == IMAGE_CAPACITY {
                self.head = (self.head + 1) % IMAGE_CAPACITY;
                self.len -= 1;
                self.overflow += 1;
            }
            let slot = (self.head + self.len) % IMAGE_CAPACITY;
            if self
                .renderer
                .render(t, uav, Some(&c), &mut self.images[slot])
                .is_ok()
            {
                self.times[slot] = t;
                self.len += 1;
            } else {
                self.failed += 1;
            }
            *next = t + self.period;
        }
    }

    /// The oldest image exposed by `now`, with its exposure time.
    pub fn front(&self, now: Time) -> Option<(Time, &[u8])> {
        (self.len > 0 && self.times[self.head] <= now)
            .then(|| (self.times[self.head], self.images[self.head].as_slice()))
    }

    /// Done with the oldest image.
    pub fn pop_front(&mut self) {
        if self.len > 0 {
            self.head = (self.head + 1) % IMAGE_CAPACITY;
            self.len -= 1;
        }
    }
}
