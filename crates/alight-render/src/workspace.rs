//! A renderer's working memory for a frame: the radiance and class buffers, the motion-blur sum,
//! the tiles' work and the tracing's scratch arrays. Nothing in it outlives a frame, so
//! renderers of one image size can take turns with one workspace
//! ([`super::Renderer::render_in`]): it then stays in cache from frame to frame, as a single
//! renderer's does.

use super::pages::PageBuf;
use super::tiles::{TileWork, TILE};
use super::trace::TraceScratch;
use super::DEVELOP_ROWS;

/// The working buffers of frames of one size.
#[derive(Debug, Clone)]
pub struct RenderWorkspace {
    pub(super) width: usize,
    pub(super) height: usize,
    /// Each tile's work in the frame being traced.
    pub(super) work: Vec<TileWork>,
    pub(super) radiance: PageBuf<f32>,
    pub(super) accum: PageBuf<f32>,
    pub(super) ids: PageBuf<u8>,
    /// The tracing's working arrays: one set per band of rows (the bands of a parallel frame
    /// run at once), the first used for all on this thread.
    pub(super) scratch: Vec<TraceScratch>,
}

impl RenderWorkspace {
    /// Buffers for `width` × `height` frames of `tiles` tiles, with scratch for every band of
    /// rows when `parallel` (the bands of a parallel frame run at once), else for one.
    pub(super) fn new(width: usize, height: usize, tiles: usize, parallel: bool) -> Self {
        let bands = if parallel { bands(height) } else { 1 };
        RenderWorkspace {
            width,
            height,
            work: vec![TileWork::Full; tiles],
            radiance: PageBuf::zeroed(width * height),
            accum: PageBuf::zeroed(width * height),
            ids: PageBuf::zeroed(width * height),
            scratch: vec![TraceScratch::new(width * TILE.max(DEVELOP_ROWS)); bands],
        }
    }

    /// Whether it serves frames of `width` × `height` with `tiles` tiles.
    pub(super) fn fits(&self, width: usize, height: usize, tiles: usize) -> bool {
        self.width == width && self.height == height && self.work.len() == tiles
    }

    /// Whether it holds scratch for every band, as a parallel frame needs.
    pub(super) fn serves_parallel(&self) -> bool {
        self.scratch.len() >= bands(self.height)
    }

    /// Give it scratch for every band (an allocation: at set-up time).
    pub(super) fn make_parallel(&mut self) {
        let bands = bands(self.height);
        if let Some(first) = self.scratch.first().cloned() {
            self.scratch.resize(bands.max(self.scratch.len()), first);
        }
    }
}

/// Bands of rows of a frame `height` rows high: of the tiles, and of the film pass.
fn bands(height: usize) -> usize {
    height.div_ceil(TILE.min(DEVELOP_ROWS))
}
