//! Renderer configuration (scenario key `render`): every field has a documented default and
//! [`RenderConfig::validate`] rejects unusable values with a message naming the key.

use serde::{Deserialize, Serialize};

/// The ground's material (its procedural texture).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GroundKind {
    /// Light grey concrete with fine grain and stains.
    #[default]
    Concrete,
    /// Dark asphalt with fine grain.
    Asphalt,
    /// Bright sand with low-frequency dunes and ripples.
    Sand,
    /// Mid-dark, high-contrast grass.
    Grass,
    /// Very bright, low-contrast snow.
    Snow,
}

/// How the car's road is painted on the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoadStyle {
    /// No road markings.
    None,
    /// White lines along both road edges.
    EdgeLines,
    /// A grey asphalt band.
    Band,
    /// A grey band with white edge lines.
    #[default]
    BandAndLines,
}

/// The road painted along the track's centre line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoadConfig {
    /// What is painted.
    pub style: RoadStyle,
    /// Distance of each edge line's centre from the centre line, m.
    pub half_width_m: f64,
    /// Width of each edge line, m.
    pub line_width_m: f64,
    /// Reflectance of the lines, in [0, 1].
    pub line_albedo: f64,
    /// Reflectance of the band, in [0, 1].
    pub band_albedo: f64,
}

impl Default for RoadConfig {
    /// 0.15 m white lines at ±1.5 m around a grey band.
    fn default() -> Self {
        RoadConfig {
            style: RoadStyle::default(),
            half_width_m: 1.5,
            line_width_m: 0.15,
            line_albedo: 0.85,
            band_albedo: 0.22,
        }
    }
}

/// The car: a box with the landing pattern on its roof. The roof height is the pad height of
/// the car state (`CarState::p_w.z`, the pad centre).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CarLookConfig {
    /// Length of the box, m. Not a configuration key: the world states the car's size once
    /// (a scenario's `contact.car_length_m`) and sets it.
    #[serde(skip)]
    pub length_m: f64,
    /// Width of the box, m (the world sets it, as the length).
    #[serde(skip)]
    pub width_m: f64,
    /// Reflectance of the sides.
    pub side_albedo: f64,
    /// Reflectance of the roof outside the pattern.
    pub roof_albedo: f64,
}

impl Default for CarLookConfig {
    /// 4.5 × 1.9 m, dark sides, mid-grey roof.
    fn default() -> Self {
        CarLookConfig {
            length_m: 4.5,
            width_m: 1.9,
            side_albedo: 0.08,
            roof_albedo: 0.3,
        }
    }
}

/// The MBZIRC 2017 landing pattern (paper §4): black on white.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PatternConfig {
    /// Side of the white square, m. Not a configuration key: the world states the pad's size
    /// once (a scenario's `contact.pad_size_m`) and sets it.
    #[serde(skip)]
    pub square_m: f64,
    /// Width of the black border inside the square, m.
    pub border_m: f64,
    /// Outer diameter of the black ring, m.
    pub ring_outer_diameter_m: f64,
    /// Width of the ring, m.
    pub ring_width_m: f64,
    /// Length of each bar of the "X", tip to tip, m.
    pub cross_length_m: f64,
    /// Width of each bar of the "X", m.
    pub cross_width_m: f64,
    /// Reflectance of the white.
    pub white_albedo: f64,
    /// Reflectance of the black.
    pub black_albedo: f64,
}

impl Default for PatternConfig {
    /// The MBZIRC 2017 dimensions.
    fn default() -> Self {
        PatternConfig {
            square_m: 1.5,
            border_m: 0.10,
            ring_outer_diameter_m: 1.0,
            ring_width_m: 0.10,
            cross_length_m: 0.76,
            cross_width_m: 0.10,
            white_albedo: 0.85,
            black_albedo: 0.05,
        }
    }
}

/// The sun and the sky. The sun's direction moves linearly in time (rates may be 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightingConfig {
    /// Sun elevation above the horizon at t = 0, degrees.
    pub sun_elevation_deg: f64,
    /// Sun azimuth at t = 0, degrees counter-clockwise from east (ENU).
    pub sun_azimuth_deg: f64,
    /// Change of the elevation, degrees per second.
    pub sun_elevation_rate_deg_per_s: f64,
    /// Change of the azimuth, degrees per second.
    pub sun_azimuth_rate_deg_per_s: f64,
    /// Irradiance of the direct sun on a surface facing it (relative units).
    pub direct: f64,
    /// Irradiance of the sky on any surface (relative units): what remains in shadow.
    pub ambient: f64,
    /// Radiance of the sky seen directly (relative; 1 is white at gain 1).
    pub sky: f64,
    /// Distance at which the ground is half faded into the haze, m (0: no haze).
    pub haze_distance_m: f64,
}

impl Default for LightingConfig {
    /// Sun 60° high in the south-east, no motion.
    fn default() -> Self {
        LightingConfig {
            sun_elevation_deg: 60.0,
            sun_azimuth_deg: -45.0,
            sun_elevation_rate_deg_per_s: 0.0,
            sun_azimuth_rate_deg_per_s: 0.0,
            direct: 0.8,
            ambient: 0.3,
            sky: 1.0,
            haze_distance_m: 400.0,
        }
    }
}

/// The camera's exposure: a constant gain times a piecewise-linear profile in time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExposureConfig {
    /// Constant gain: radiance 1 maps to 255 × gain.
    pub gain: f64,
    /// `[t_s, factor]` pairs, increasing in t, linearly interpolated and held at the ends; empty:
    /// factor 1.
    pub keyframes: Vec<[f64; 2]>,
    /// Vignetting: the brightness falls by this fraction at the edge of the image circle (as the
    /// square of (1 − cos θ) relative to its value at θ_max).
    pub vignetting: f64,
}

impl Default for ExposureConfig {
    /// Gain 0.9, constant, 30 % vignetting.
    fn default() -> Self {
        ExposureConfig {
            gain: 0.9,
            keyframes: Vec::new(),
            vignetting: 0.3,
        }
    }
}

/// Sensor noise: Gaussian, σ² = read² + shot · signal (signal and σ in 8-bit levels).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// Read-noise standard deviation, 8-bit levels.
    pub read_std_dn: f64,
    /// Shot-noise coefficient, levels per level of signal.
    pub shot_dn: f64,
}

impl Default for NoiseConfig {
    /// σ = 1.5 levels in the dark, ≈ 2.9 at 200.
    fn default() -> Self {
        NoiseConfig {
            read_std_dn: 1.5,
            shot_dn: 0.03,
        }
    }
}

/// Motion blur: the image is the average of `samples` renders at sub-poses spread evenly over
/// `exposure_time_s`, centred on the frame time (constant-velocity extrapolation of the UAV and
/// the car). `samples = 1` or `exposure_time_s = 0`: no blur.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionBlurConfig {
    /// Number of sub-poses, 1 ..= 4.
    pub samples: u32,
    /// Exposure time, s.
    pub exposure_time_s: f64,
}

impl Default for MotionBlurConfig {
    /// Off.
    fn default() -> Self {
        MotionBlurConfig {
            samples: 1,
            exposure_time_s: 0.0,
        }
    }
}

/// Shape of a distractor painted on the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistractorKind {
    /// A filled square of side `size_m`.
    Square,
    /// A filled disc of diameter `size_m`.
    Circle,
    /// A ring of outer diameter `size_m` and width `line_width_m`.
    Ring,
    /// A "+" of two bars `size_m` tip to tip and `line_width_m` wide.
    Cross,
    /// A straight line `size_m` long and `line_width_m` wide.
    Line,
    /// A full landing pattern (white square `size_m`, black marks scaled with it): the hardest
    /// false positive.
    Pattern,
}

/// One distractor on the ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Distractor {
    /// Shape.
    pub kind: DistractorKind,
    /// Centre, east, m.
    pub x_m: f64,
    /// Centre, north, m.
    pub y_m: f64,
    /// Size (meaning per [`DistractorKind`]), m.
    pub size_m: f64,
    /// Width of the strokes of rings, crosses and lines, m.
    pub line_width_m: f64,
    /// Rotation, degrees counter-clockwise.
    pub yaw_deg: f64,
    /// Reflectance of the paint.
    pub albedo: f64,
}

impl Default for Distractor {
    /// A 1 m white square at the origin.
    fn default() -> Self {
        Distractor {
            kind: DistractorKind::Square,
            x_m: 0.0,
            y_m: 0.0,
            size_m: 1.0,
            line_width_m: 0.1,
            yaw_deg: 0.0,
            albedo: 0.85,
        }
    }
}

/// Distractors: the listed ones plus `random_count` seeded random ones (white squares, circles,
/// rings, crosses and lines of 0.3–1.5 m) uniform in a disc of radius `random_radius_m` around
/// (`random_centre_x_m`, `random_centre_y_m`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DistractorConfig {
    /// Placed distractors.
    pub items: Vec<Distractor>,
    /// Number of random distractors.
    pub random_count: u32,
    /// Radius of the disc they are drawn in, m.
    pub random_radius_m: f64,
    /// Centre of that disc, east, m.
    pub random_centre_x_m: f64,
    /// Centre of that disc, north, m.
    pub random_centre_y_m: f64,
}

impl Default for DistractorConfig {
    /// None.
    fn default() -> Self {
        DistractorConfig {
            items: Vec::new(),
            random_count: 0,
            random_radius_m: 40.0,
            random_centre_x_m: 0.0,
            random_centre_y_m: 0.0,
        }
    }
}

/// The UAV's own shadow: a disc (the frame) with a cross (the arms), horizontal, cast along the
/// sun direction onto the ground and the roof.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UavShadowConfig {
    /// Whether the shadow is drawn.
    pub enabled: bool,
    /// Radius of the central disc, m.
    pub body_radius_m: f64,
    /// Half-length of the arms, m.
    pub arm_length_m: f64,
    /// Width of the arms, m.
    pub arm_width_m: f64,
}

impl Default for UavShadowConfig {
    /// An F550-sized shadow.
    fn default() -> Self {
        UavShadowConfig {
            enabled: true,
            body_radius_m: 0.12,
            arm_length_m: 0.4,
            arm_width_m: 0.05,
        }
    }
}

/// Most arena structures a scene may have (a frame holds their shadows without allocating).
pub const MAX_ARENA_STRUCTURES: usize = 8;

/// One structure of the arena (a pole, a beam of a gantry): an oriented box that casts a shadow
/// on the ground and on the car's roof. The box itself is not drawn (the structures stand
/// outside the camera's view or are thin): only its shadow is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArenaStructure {
    /// Centre of the box's footprint, [east, north], m.
    pub centre_m: [f64; 2],
    /// Length (along the yaw direction), width and height of the box, m.
    pub size_m: [f64; 3],
    /// Height of the box's bottom above the ground, m: 0 for a pole standing on the ground, > 0
    /// for a beam carried by poles.
    pub base_m: f64,
    /// Rotation of the length axis, degrees counter-clockwise from east.
    pub yaw_deg: f64,
}

impl Default for ArenaStructure {
    /// A 0.3 × 0.3 × 6 m pole at the origin.
    fn default() -> Self {
        ArenaStructure {
            centre_m: [0.0, 0.0],
            size_m: [0.3, 0.3, 6.0],
            base_m: 0.0,
            yaw_deg: 0.0,
        }
    }
}

/// The arena's structures (at most [`MAX_ARENA_STRUCTURES`]), which cast shadows.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArenaConfig {
    /// The structures; none by default.
    pub structures: Vec<ArenaStructure>,
}

impl ArenaConfig {
    /// An illustrative support structure (not surveyed from the MBZIRC arena): a gantry across
    /// the origin along east (two 0.3 × 0.3 × 6 m poles 20 m apart carrying a 20.3 × 0.4 ×
    /// 0.4 m beam at 6 m) and two free-standing 6 m poles 15 m north and south of the origin.
    pub fn mbzirc_gantry() -> Self {
        let pole = |x: f64, y: f64| ArenaStructure {
            centre_m: [x, y],
            ..ArenaStructure::default()
        };
        ArenaConfig {
            structures: vec![
                pole(-10.0, 0.0),
                pole(10.0, 0.0),
                ArenaStructure {
                    centre_m: [0.0, 0.0],
                    size_m: [20.3, 0.4, 0.4],
                    base_m: 6.0,
                    yaw_deg: 0.0,
                },
                pole(0.0, 15.0),
                pole(0.0, -15.0),
            ],
        }
    }
}

/// Everything the renderer draws (scenario key `render`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderConfig {
    /// Ground material.
    pub ground: GroundKind,
    /// Scale of the ground texture: 1 is the material's natural grain.
    pub ground_texture_scale: f64,
    /// The road markings along the track (when a track is given).
    pub road: RoadConfig,
    /// The car's box.
    pub car: CarLookConfig,
    /// The pattern on its roof.
    pub pattern: PatternConfig,
    /// Sun and sky.
    pub lighting: LightingConfig,
    /// Exposure and vignetting.
    pub exposure: ExposureConfig,
    /// Sensor noise.
    pub noise: NoiseConfig,
    /// Motion blur.
    pub motion_blur: MotionBlurConfig,
    /// Distractors on the ground.
    pub distractors: DistractorConfig,
    /// The UAV's shadow.
    pub uav_shadow: UavShadowConfig,
    /// Whether the car casts a shadow on the ground.
    pub car_shadow: bool,
    /// The arena's structures, whose shadows fall on the ground and the roof.
    pub arena: ArenaConfig,
    /// Supersample (2 × 2) the pixels at silhouette edges (car against ground, ground against
    /// sky); painted edges are always antialiased analytically.
    pub edge_supersampling: bool,
}

impl Default for RenderConfig {
    /// Concrete ground, the MBZIRC pattern, a grey road with white edge lines, sun 60° high,
    /// shadows and edge supersampling on, no motion blur, no distractors, no arena structures.
    fn default() -> Self {
        RenderConfig {
            ground: GroundKind::default(),
            ground_texture_scale: 1.0,
            road: RoadConfig::default(),
            car: CarLookConfig::default(),
            pattern: PatternConfig::default(),
            lighting: LightingConfig::default(),
            exposure: ExposureConfig::default(),
            noise: NoiseConfig::default(),
            motion_blur: MotionBlurConfig::default(),
            distractors: DistractorConfig::default(),
            uav_shadow: UavShadowConfig::default(),
            car_shadow: true,
            arena: ArenaConfig::default(),
            edge_supersampling: true,
        }
    }
}

impl RenderConfig {
    /// Check every value; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        fn in_range(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), String> {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!("render.{key} must be in [{lo}, {hi}], got {v}"))
            }
        }
        in_range(
            "ground_texture_scale",
            self.ground_texture_scale,
            0.01,
            100.0,
        )?;
        let r = &self.road;
        in_range("road.half_width_m", r.half_width_m, 0.1, 20.0)?;
        in_range("road.line_width_m", r.line_width_m, 0.01, 2.0)?;
        in_range("road.line_albedo", r.line_albedo, 0.0, 1.0)?;
        in_range("road.band_albedo", r.band_albedo, 0.0, 1.0)?;
        let c = &self.car;
        in_range("car.length_m", c.length_m, 0.5, 30.0)?;
        in_range("car.width_m", c.width_m, 0.5, 10.0)?;
        in_range("car.side_albedo", c.side_albedo, 0.0, 1.0)?;
        in_range("car.roof_albedo", c.roof_albedo, 0.0, 1.0)?;
        let p = &self.pattern;
        in_range("pattern.square_m", p.square_m, 0.1, 10.0)?;
        in_range("pattern.border_m", p.border_m, 0.0, 0.5 * p.square_m)?;
        in_range(
            "pattern.ring_outer_diameter_m",
            p.ring_outer_diameter_m,
            0.0,
            p.square_m,
        )?;
        in_range(
            "pattern.ring_width_m",
            p.ring_width_m,
            0.0,
            0.5 * p.ring_outer_diameter_m,
        )?;
        in_range(
            "pattern.cross_length_m",
            p.cross_length_m,
            0.0,
            p.square_m * 1.5,
        )?;
        in_range("pattern.cross_width_m", p.cross_width_m, 0.0, p.square_m)?;
        in_range("pattern.white_albedo", p.white_albedo, 0.0, 1.0)?;
        in_range("pattern.black_albedo", p.black_albedo, 0.0, 1.0)?;
        if p.square_m > c.length_m.min(c.width_m) + 1e-9 {
            return Err(format!(
                "render.pattern.square_m ({}) must fit on the roof ({} × {} m)",
                p.square_m, c.length_m, c.width_m
            ));
        }
        let l = &self.lighting;
        in_range(
            "lighting.sun_elevation_deg",
            l.sun_elevation_deg,
            -90.0,
            90.0,
        )?;
        in_range("lighting.sun_azimuth_deg", l.sun_azimuth_deg, -360.0, 360.0)?;
        in_range(
            "lighting.sun_elevation_rate_deg_per_s",
            l.sun_elevation_rate_deg_per_s,
            -10.0,
            10.0,
        )?;
        in_range(
            "lighting.sun_azimuth_rate_deg_per_s",
            l.sun_azimuth_rate_deg_per_s,
            -10.0,
            10.0,
        )?;
        in_range("lighting.direct", l.direct, 0.0, 10.0)?;
        in_range("lighting.ambient", l.ambient, 0.0, 10.0)?;
        in_range("lighting.sky", l.sky, 0.0, 10.0)?;
        in_range("lighting.haze_distance_m", l.haze_distance_m, 0.0, 1e6)?;
        let e = &self.exposure;
        in_range("exposure.gain", e.gain, 0.0, 100.0)?;
        in_range("exposure.vignetting", e.vignetting, 0.0, 1.0)?;
        let mut last = f64::NEG_INFINITY;
        for (i, k) in e.keyframes.iter().enumerate() {
            in_range(&format!("exposure.keyframes[{i}][0]"), k[0], -1e9, 1e9)?;
            in_range(&format!("exposure.keyframes[{i}][1]"), k[1], 0.0, 100.0)?;
            if k[0] <= last {
                return Err(format!(
                    "render.exposure.keyframes must increase in time; [{i}] is at {} s",
                    k[0]
                ));
            }
            last = k[0];
        }
        in_range("noise.read_std_dn", self.noise.read_std_dn, 0.0, 100.0)?;
        in_range("noise.shot_dn", self.noise.shot_dn, 0.0, 10.0)?;
        let m = &self.motion_blur;
        if !(1..=4).contains(&m.samples) {
            return Err(format!(
                "render.motion_blur.samples must be in [1, 4], got {}",
                m.samples
            ));
        }
        in_range("motion_blur.exposure_time_s", m.exposure_time_s, 0.0, 0.1)?;
        let d = &self.distractors;
        if d.random_count > 10_000 {
            return Err(format!(
                "render.distractors.random_count must be at most 10000, got {}",
                d.random_count
            ));
        }
        in_range("distractors.random_radius_m", d.random_radius_m, 0.0, 1e4)?;
        in_range(
            "distractors.random_centre_x_m",
            d.random_centre_x_m,
            -1e5,
            1e5,
        )?;
        in_range(
            "distractors.random_centre_y_m",
            d.random_centre_y_m,
            -1e5,
            1e5,
        )?;
        if d.items.len() > 10_000 {
            return Err("render.distractors.items: at most 10000".to_string());
        }
        for (i, it) in d.items.iter().enumerate() {
            in_range(&format!("distractors.items[{i}].x_m"), it.x_m, -1e5, 1e5)?;
            in_range(&format!("distractors.items[{i}].y_m"), it.y_m, -1e5, 1e5)?;
            in_range(
                &format!("distractors.items[{i}].size_m"),
                it.size_m,
                0.01,
                50.0,
            )?;
            in_range(
                &format!("distractors.items[{i}].line_width_m"),
                it.line_width_m,
                0.0,
                10.0,
            )?;
            in_range(
                &format!("distractors.items[{i}].yaw_deg"),
                it.yaw_deg,
                -1e4,
                1e4,
            )?;
            in_range(
                &format!("distractors.items[{i}].albedo"),
                it.albedo,
                0.0,
                1.0,
            )?;
        }
        let s = &self.uav_shadow;
        in_range("uav_shadow.body_radius_m", s.body_radius_m, 0.0, 5.0)?;
        in_range("uav_shadow.arm_length_m", s.arm_length_m, 0.0, 5.0)?;
        in_range("uav_shadow.arm_width_m", s.arm_width_m, 0.0, 1.0)?;
        let a = &self.arena;
        if a.structures.len() > MAX_ARENA_STRUCTURES {
            return Err(format!(
                "render.arena.structures: at most {MAX_ARENA_STRUCTURES}, got {}",
                a.structures.len()
            ));
        }
        for (i, st) in a.structures.iter().enumerate() {
            for (k, v) in st.centre_m.iter().enumerate() {
                in_range(
                    &format!("arena.structures[{i}].centre_m[{k}]"),
                    *v,
                    -1e5,
                    1e5,
                )?;
            }
            for (k, v) in st.size_m.iter().enumerate() {
                in_range(&format!("arena.structures[{i}].size_m[{k}]"), *v, 1e-3, 1e3)?;
            }
            in_range(
                &format!("arena.structures[{i}].base_m"),
                st.base_m,
                0.0,
                1e3,
            )?;
            in_range(
                &format!("arena.structures[{i}].yaw_deg"),
                st.yaw_deg,
                -1e4,
                1e4,
            )?;
        }
        Ok(())
    }
}
