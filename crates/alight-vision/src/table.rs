//! Precomputed undistortion: the unit ray of every pixel, computed once.
//!
//! The paper (§4) found the library's undistortion too slow and precomputed it from the known
//! distortion coefficients. [`UndistortionTable`] stores the camera-frame unit ray at the nodes of
//! a grid with spacing `step` pixels (step 1: every pixel centre) and looks rays up by bilinear
//! interpolation of the four surrounding nodes followed by normalisation. Construction allocates
//! once; lookups allocate nothing.
//!
//! Rays, not normalised image coordinates (x/z, y/z), are stored because the fisheye sees past 90°
//! where z ≤ 0; [`UndistortionTable::normalised`] derives them where z > 0.
//!
//! Measured error against [`FisheyeCamera::unproject`] (test `table_matches_exact_unprojection`,
//! all pixel centres and half-pixel points of the 752 × 480 image; max / RMS, rad):
//! equidistant step 1: 1.5e-6 / 8.6e-7 (0.0003 px), step 4: 2.4e-5 / 1.4e-5 (0.006 px);
//! MBZIRC step 1: 3.8e-6 / 1.2e-6 (0.0009 px), step 4: 6.1e-5 / 1.9e-5 (0.014 px).
//! The error grows as step²; see `docs/camera.md` for all steps.

use crate::{CameraError, FisheyeCamera};
use nalgebra::{UnitVector3, Vector3};

/// The grid of precomputed rays.
#[derive(Debug, Clone)]
pub struct UndistortionTable {
    step: u32,
    nodes_u: usize,
    nodes_v: usize,
    max_u: f64,
    max_v: f64,
    /// Unit rays, row-major over (node v, node u); `None` outside the valid image circle.
    rays: Vec<Option<[f64; 3]>>,
}

impl UndistortionTable {
    /// Build the table for `camera` with node spacing `step` pixels (1 ..= 64; 1 stores every
    /// pixel centre and is exact there).
    pub fn new(camera: &FisheyeCamera, step: u32) -> Result<Self, CameraError> {
        if !(1..=64).contains(&step) {
            return Err(CameraError::invalid(
                "step",
                format!("must be in [1, 64] pixels, got {step}"),
            ));
        }
        let (w, h) = (camera.width() as usize, camera.height() as usize);
        if w < 2 || h < 2 {
            return Err(CameraError::invalid(
                "image_width",
                format!("the table needs an image of at least 2 × 2 pixels, got {w} × {h}"),
            ));
        }
        let nodes = |n: usize| (n - 1).div_ceil(step as usize) + 1;
        let (nodes_u, nodes_v) = (nodes(w), nodes(h));
        let mut rays = Vec::with_capacity(nodes_u * nodes_v);
        for j in 0..nodes_v {
            for i in 0..nodes_u {
                let px = [(i as u32 * step) as f64, (j as u32 * step) as f64];
                rays.push(camera.unproject(px).map(|r| [r.x, r.y, r.z]));
            }
        }
        Ok(UndistortionTable {
            step,
            nodes_u,
            nodes_v,
            max_u: (w - 1) as f64,
            max_v: (h - 1) as f64,
            rays,
        })
    }

    /// Node spacing, pixels.
    pub fn step(&self) -> u32 {
        self.step
    }

    /// Number of stored nodes.
    pub fn len(&self) -> usize {
        self.rays.len()
    }

    /// True if the table has no nodes (never, for a valid camera).
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }

    /// The stored ray of the integer pixel (i, j) when it is a node (always for step 1).
    pub fn ray_at(&self, i: u32, j: u32) -> Option<UnitVector3<f64>> {
        let (a, b) = (i / self.step, j / self.step);
        if a * self.step != i || b * self.step != j {
            return None;
        }
        let (a, b) = (a as usize, b as usize);
        if a >= self.nodes_u || b >= self.nodes_v {
            return None;
        }
        self.rays[b * self.nodes_u + a]
            .map(|r| UnitVector3::new_unchecked(Vector3::new(r[0], r[1], r[2])))
    }

    /// The camera-frame unit ray through a pixel inside the image, bilinearly interpolated
    /// between the four surrounding nodes. `None` outside the image or when a surrounding node lies
    /// outside the valid image circle (so a thin band just inside the circle's edge, one grid cell
    /// wide, is not covered).
    pub fn ray(&self, pixel: [f64; 2]) -> Option<UnitVector3<f64>> {
        let (u, v) = (pixel[0], pixel[1]);
        if !((0.0..=self.max_u).contains(&u) && (0.0..=self.max_v).contains(&v)) {
            return None;
        }
        let s = self.step as f64;
        let (gu, gv) = (u / s, v / s);
        let a = (gu.floor() as usize).min(self.nodes_u - 2);
        let b = (gv.floor() as usize).min(self.nodes_v - 2);
        let (fu, fv) = (gu - a as f64, gv - b as f64);
        let at = |i: usize, j: usize| self.rays[j * self.nodes_u + i];
        let (r00, r10, r01, r11) = (at(a, b)?, at(a + 1, b)?, at(a, b + 1)?, at(a + 1, b + 1)?);
        let mut out = [0.0; 3];
        for (k, o) in out.iter_mut().enumerate() {
            let top = r00[k] + fu * (r10[k] - r00[k]);
            let bottom = r01[k] + fu * (r11[k] - r01[k]);
            *o = top + fv * (bottom - top);
        }
        let ray = Vector3::new(out[0], out[1], out[2]);
        let n = ray.norm();
        (n > 0.0).then(|| UnitVector3::new_unchecked(ray / n))
    }

    /// Normalised image coordinates (x/z, y/z) of a pixel whose ray points in front of the image
    /// plane (z > 1e-9).
    pub fn normalised(&self, pixel: [f64; 2]) -> Option<[f64; 2]> {
        let r = self.ray(pixel)?;
        (r.z > 1e-9).then(|| [r.x / r.z, r.y / r.z])
    }
}
