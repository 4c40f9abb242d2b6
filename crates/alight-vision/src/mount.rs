//! The down-facing camera under the UAV: its pose on the body and the frame changes it implies.
//!
//! Convention (fixed rotation, stated once): the optical axis points down the body, z_c = −b3;
//! the top of the image looks toward the UAV's front, so image-down is body-backward, y_c = −b1;
//! image-right is the UAV's right, x_c = −b2. As a matrix whose columns are the camera axes in
//! the body frame (camera → body):
//! ```text
//!        x_c  y_c  z_c
//! R_bc = [ 0   −1    0 ]   b1 (forward)
//!        [−1    0    0 ]   b2 (left)
//!        [ 0    0   −1 ]   b3 (up)
//! ```
//! (det = +1; R_bc is symmetric, so R_cb = R_bc.) With the UAV level and heading east, a point
//! ahead (east) of and below the UAV appears above the image centre (v < cy), one to the north
//! (the UAV's left) left of it (u < cx).

use crate::FisheyeCamera;
use alight_msgs::{Quat, UavState, Vec3};
use nalgebra::{Matrix3, UnitVector3, Vector3};
use serde::{Deserialize, Serialize};

/// Where the camera sits on the body. Its rotation is fixed (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraMount {
    /// Optical centre in the body frame (FLU), m, relative to the centre of mass.
    pub offset_b: Vec3,
}

impl Default for CameraMount {
    /// 0.1 m below the centre of mass.
    fn default() -> Self {
        CameraMount {
            offset_b: Vec3::new(0.0, 0.0, -0.1),
        }
    }
}

/// A ray in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Start point (the optical centre), world frame, m.
    pub origin_w: Vec3,
    /// Direction, world frame.
    pub dir_w: UnitVector3<f64>,
}

impl Ray {
    /// Where the ray meets the horizontal plane z = `z_w` ahead of its origin (distance > 0);
    /// `None` if it runs parallel to the plane (|d_z| < 1e-9) or away from it.
    pub fn intersect_horizontal_plane(&self, z_w: f64) -> Option<Vec3> {
        let dz = self.dir_w.z;
        if dz.abs() < 1e-9 {
            return None;
        }
        let s = (z_w - self.origin_w.z) / dz;
        (s > 0.0 && s.is_finite()).then(|| self.origin_w + self.dir_w.into_inner() * s)
    }
}

impl CameraMount {
    /// The fixed rotation camera → body, R_bc (module docs).
    pub fn r_bc() -> Matrix3<f64> {
        Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0)
    }

    /// A body-frame point in the camera frame.
    pub fn body_to_camera(&self, p_b: &Vec3) -> Vector3<f64> {
        // R_cb = R_bcᵀ = R_bc.
        Self::r_bc().transpose() * (p_b - self.offset_b)
    }

    /// A camera-frame direction in the body frame.
    pub fn camera_dir_to_body(&self, d_c: &Vector3<f64>) -> Vec3 {
        Self::r_bc() * d_c
    }

    /// A world point in the camera frame, for the UAV at `p_w_uav` with attitude `q_wb`.
    pub fn world_to_camera_at(&self, p_w_uav: &Vec3, q_wb: &Quat, p_w: &Vec3) -> Vector3<f64> {
        self.body_to_camera(&q_wb.inverse_transform_vector(&(p_w - p_w_uav)))
    }

    /// A world point in the camera frame of the UAV in `uav`.
    pub fn world_to_camera(&self, uav: &UavState, p_w: &Vec3) -> Vector3<f64> {
        self.world_to_camera_at(&uav.p_w, &uav.q_wb, p_w)
    }

    /// The world ray of a camera-frame direction, for the UAV at `p_w_uav` with attitude `q_wb`.
    pub fn camera_ray_to_world_at(
        &self,
        p_w_uav: &Vec3,
        q_wb: &Quat,
        d_c: &UnitVector3<f64>,
    ) -> Ray {
        let origin_w = p_w_uav + q_wb * self.offset_b;
        let dir = q_wb * self.camera_dir_to_body(d_c);
        Ray {
            origin_w,
            dir_w: UnitVector3::new_normalize(dir),
        }
    }

    /// The world ray through `pixel`, for the UAV at `p_w_uav` with attitude `q_wb`; `None`
    /// outside the camera's valid image circle.
    pub fn pixel_to_world_ray_at(
        &self,
        camera: &FisheyeCamera,
        p_w_uav: &Vec3,
        q_wb: &Quat,
        pixel: [f64; 2],
    ) -> Option<Ray> {
        let d_c = camera.unproject(pixel)?;
        Some(self.camera_ray_to_world_at(p_w_uav, q_wb, &d_c))
    }

    /// The world ray through `pixel` for the UAV in `uav`.
    pub fn pixel_to_world_ray(
        &self,
        camera: &FisheyeCamera,
        uav: &UavState,
        pixel: [f64; 2],
    ) -> Option<Ray> {
        self.pixel_to_world_ray_at(camera, &uav.p_w, &uav.q_wb, pixel)
    }

    /// Project a world point into the image of the UAV in `uav` (`None` outside θ_max or outside
    /// the image).
    pub fn world_to_pixel(
        &self,
        camera: &FisheyeCamera,
        uav: &UavState,
        p_w: &Vec3,
    ) -> Option<[f64; 2]> {
        camera.project_in_image(&self.world_to_camera(uav, p_w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_proper_and_axes_are_as_documented() {
        let r = CameraMount::r_bc();
        assert!((r.determinant() - 1.0).abs() < 1e-15);
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-15);
        assert_eq!(r * Vector3::z(), -Vector3::z()); // optical axis = −b3
        assert_eq!(r * Vector3::y(), -Vector3::x()); // image down = body backward
        assert_eq!(r * Vector3::x(), -Vector3::y()); // image right = body right
    }

    #[test]
    fn level_uav_heading_east_sees_east_at_the_top_and_north_on_the_left() {
        let cam = FisheyeCamera::default();
        let mount = CameraMount::default();
        let uav = UavState::at_rest(Vec3::new(0.0, 0.0, 8.0));
        let below = mount
            .world_to_pixel(&cam, &uav, &Vec3::new(0.0, 0.0, 0.0))
            .unwrap();
        assert!((below[0] - 376.0).abs() < 1e-9 && (below[1] - 240.0).abs() < 1e-9);
        let east = mount
            .world_to_pixel(&cam, &uav, &Vec3::new(2.0, 0.0, 0.0))
            .unwrap();
        assert!(
            east[1] < 240.0 && (east[0] - 376.0).abs() < 1e-9,
            "{east:?}"
        );
        let north = mount
            .world_to_pixel(&cam, &uav, &Vec3::new(0.0, 2.0, 0.0))
            .unwrap();
        assert!(
            north[0] < 376.0 && (north[1] - 240.0).abs() < 1e-9,
            "{north:?}"
        );
        // Yawed to face north: north is now at the top.
        let yawed = UavState {
            q_wb: Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2),
            ..uav
        };
        let north = mount
            .world_to_pixel(&cam, &yawed, &Vec3::new(0.0, 2.0, 0.0))
            .unwrap();
        assert!(
            north[1] < 240.0 && (north[0] - 376.0).abs() < 1e-9,
            "{north:?}"
        );
    }

    #[test]
    fn pixel_ray_hits_the_point_it_came_from() {
        let cam = FisheyeCamera::mbzirc();
        let mount = CameraMount::default();
        let uav = UavState {
            q_wb: Quat::from_euler_angles(0.2, -0.1, 1.0),
            ..UavState::at_rest(Vec3::new(3.0, -2.0, 6.0))
        };
        let p = Vec3::new(5.0, 1.0, 1.5);
        let px = mount.world_to_pixel(&cam, &uav, &p).unwrap();
        let ray = mount.pixel_to_world_ray(&cam, &uav, px).unwrap();
        let hit = ray.intersect_horizontal_plane(1.5).unwrap();
        assert!((hit - p).norm() < 1e-9, "{hit:?}");
        assert!(ray.intersect_horizontal_plane(7.0).is_none());
    }
}
