//! One value per ray of a batch of the ground's shading: the working arrays that the batches
//! keep from batch to batch (in the tracing's scratch), so that a batch starts without clearing
//! them.

use super::texture::MAX_BATCH;

/// [`MAX_BATCH`] values of `T` (zero, false, … by default).
#[derive(Debug, Clone)]
pub struct Lane<T>([T; MAX_BATCH]);

impl<T: Default + Copy> Default for Lane<T> {
    fn default() -> Self {
        Lane([T::default(); MAX_BATCH])
    }
}

impl<T> std::ops::Deref for Lane<T> {
    type Target = [T; MAX_BATCH];
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

impl<T> std::ops::DerefMut for Lane<T> {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.0
    }
}
