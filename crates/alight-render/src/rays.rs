//! Every pixel's camera-frame ray, computed once at construction: the unit direction of the pixel
//! centre ([`FisheyeCamera::unproject`]) with its angular size, one 16-byte entry per pixel (the
//! edge supersampling reads a pixel's and its four neighbours' rays: three or four cache lines), and its
//! vignetting factor, an array of its own for the film pass. The tracing reads its own copy of
//! the rays, in tile order (`super::tiles`).

use super::pages::PageBuf;
use alight_vision::FisheyeCamera;

/// The rays of a `width` × `height` image, row-major.
#[derive(Debug, Clone)]
pub struct Rays {
    /// Per pixel: the unit direction (camera frame) and the angular size (rad: the mean chord
    /// to the right and lower neighbours; 0 marks a pixel outside the valid image circle).
    rays: PageBuf<[f32; 4]>,
    /// Vignetting factor (0 outside the valid image circle).
    pub vignette: PageBuf<f32>,
}

impl Rays {
    /// The rays of `camera`, with vignetting `vignetting` (the brightness falls by this fraction
    /// at the edge of the image circle, as the square of (1 − cos θ)).
    pub fn new(camera: &FisheyeCamera, vignetting: f32) -> Self {
        let (width, height) = (camera.width() as usize, camera.height() as usize);
        let mut dirs: Vec<[f32; 3]> = Vec::with_capacity(width * height);
        let mut valid = Vec::with_capacity(width * height);
        for j in 0..height {
            for i in 0..width {
                let r = camera.unproject([i as f64, j as f64]);
                valid.push(r.is_some());
                dirs.push(match r {
                    Some(r) => [r.x as f32, r.y as f32, r.z as f32],
                    None => [0.0, 0.0, 1.0],
                });
            }
        }
        // Angular size: the mean chord to the neighbours (the other side at the edges).
        let mut alpha = vec![0.0f32; width * height];
        for j in 0..height {
            for i in 0..width {
                let idx = j * width + i;
                if !valid[idx] {
                    continue;
                }
                let chord = |a: usize, b: usize| {
                    let (p, q) = (dirs[a], dirs[b]);
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
                };
                let ui = if i + 1 < width { idx + 1 } else { idx - 1 };
                let vi = if j + 1 < height {
                    idx + width
                } else {
                    idx - width
                };
                alpha[idx] = (0.5 * (chord(idx, ui) + chord(idx, vi))).max(1e-6);
            }
        }
        let cos_max = camera.max_theta().cos() as f32;
        let scale = 1.0 / (1.0 - cos_max).max(1e-3);
        let vignette: Vec<f32> = dirs
            .iter()
            .zip(&alpha)
            .map(|(d, &a)| {
                let x = (1.0 - d[2]) * scale;
                if a > 0.0 {
                    1.0 - vignetting * x * x
                } else {
                    0.0
                }
            })
            .collect();
        let rays: Vec<[f32; 4]> = dirs
            .iter()
            .zip(&alpha)
            .map(|(d, &a)| [d[0], d[1], d[2], a])
            .collect();
        Rays {
            rays: PageBuf::from(&rays[..]),
            vignette: PageBuf::from(&vignette[..]),
        }
    }

    /// Direction (x, y, z) and angular size of pixel `idx`.
    #[inline]
    pub fn get(&self, idx: usize) -> [f32; 4] {
        self.rays[idx]
    }

    /// All pixels' [`Rays::get`], row-major.
    #[inline]
    pub fn table(&self) -> &[[f32; 4]] {
        &self.rays
    }
}
