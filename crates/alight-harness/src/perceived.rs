//! The rendered camera's images through the stack's perception: the world supplies images with
//! their exposure times, the stack's [`Perception`] turns them into detections with the state it
//! believed at the exposure. Together they are a [`DetectionSource`], so the same fault injection
//! wraps them as it wraps the stand-in.

use alight_msgs::{PadDetection, Time};
use alight_sim::sensors::{DetectionSource, FrameOutput, RenderedCamera};
use alight_vision::{FrameOutcome, Perception};

/// The world's rendered camera and the stack's perception, for the span of one poll.
pub struct PerceivedCamera<'a> {
    /// The images.
    pub camera: &'a mut RenderedCamera,
    /// The stack's perception.
    pub perception: &'a mut Perception,
    /// Where a copy of each processed image goes (recording with images).
    pub tap: Option<&'a mut crate::record::ImageTap>,
}

impl DetectionSource for PerceivedCamera<'_> {
    fn next_frame(&mut self, now: Time) -> Option<FrameOutput> {
        loop {
            let (t, image) = self.camera.front(now)?;
            match self.perception.process(t, image) {
                FrameOutcome::Processed { detection, pose } => {
                    if let Some(tap) = &mut self.tap {
                        tap.keep(t, image);
                    }
                    self.camera.pop_front();
                    return Some(FrameOutput {
                        t_exposure: t,
                        detection,
                        pose,
                    });
                }
                // Exposed after the newest state: try again after the next tick.
                FrameOutcome::TooNew => return None,
                FrameOutcome::TooOld | FrameOutcome::WrongSize => self.camera.pop_front(),
            }
        }
    }

    fn false_detection(&self, frame: &FrameOutput, pixel: [f64; 2]) -> Option<PadDetection> {
        self.perception
            .localize_pixel(frame.t_exposure, &frame.pose, pixel, None)
    }

    fn image_size(&self) -> [u32; 2] {
        let c = self.perception.camera();
        [c.width(), c.height()]
    }
}
