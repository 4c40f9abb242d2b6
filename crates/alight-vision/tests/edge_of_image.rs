//! Rendered frames with the pattern low over the pad at the image border, far off the axis
//! (`data/rendered-edge`, see its README): found with the retry of smaller threshold boxes, not
//! without it; and frames through the MBZIRC lens where a ring fitted to something else, larger
//! than the image and clipped by its border, had been confirmed by a "cross".
#![allow(clippy::unwrap_used)]

use alight_vision::detector::{Detector, DetectorConfig};
use alight_vision::FisheyeCamera;

/// (file, height above the pad m, true centre px).
const FRAMES: [(&str, f64, [f64; 2]); 2] = [
    ("seed1_frame02399_h1.562.png", 1.562, [435.94, 34.94]),
    ("seed2_frame04727_h1.908.png", 1.908, [222.45, 470.03]),
];

fn load(name: &str) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/rendered-edge")
        .join(name);
    image::open(&path).unwrap().into_luma8().into_raw()
}

#[test]
fn the_squeezed_pattern_at_the_border_is_found_with_smaller_boxes() {
    let camera = FisheyeCamera::default();
    let mut with = Detector::new(&DetectorConfig::default(), 752, 480).unwrap();
    let without_cfg = DetectorConfig {
        retry_smaller_boxes_below_m: 0.0,
        ..DetectorConfig::default()
    };
    let mut without = Detector::new(&without_cfg, 752, 480).unwrap();
    for (name, height, truth) in FRAMES {
        let image = load(name);
        let d = with.detect(&image, Some(height), &camera);
        let d = d.unwrap_or_else(|| panic!("{name}: not found"));
        let err = (d.centre_px[0] - truth[0]).hypot(d.centre_px[1] - truth[1]);
        assert!(err < 3.0, "{name}: {:?} vs {truth:?}", d.centre_px);
        assert!(
            without.detect(&image, Some(height), &camera).is_none(),
            "{name}: found without the retry (the test no longer shows it)"
        );
        // Above the retry's height the box of the height alone is used.
        let high = DetectorConfig {
            retry_smaller_boxes_below_m: height - 0.1,
            ..DetectorConfig::default()
        };
        let mut det = Detector::new(&high, 752, 480).unwrap();
        assert!(
            det.detect(&image, Some(height), &camera).is_none(),
            "{name}"
        );
    }
}

#[test]
fn a_clipped_ring_larger_than_the_height_allows_is_not_the_pattern() {
    let camera = alight_vision::CameraCalibration::mbzirc()
        .to_camera()
        .unwrap();
    let mut det = Detector::new(&DetectorConfig::default(), 752, 480).unwrap();
    // Low over the pad, the whole pattern in view: the pattern, not a 490 px "ring" beside it.
    let image = load("mbzirc_seed1_frame02666_h1.078.png");
    let d = det.detect(&image, Some(1.078), &camera).unwrap();
    let truth = [277.81, 325.12];
    let err = (d.centre_px[0] - truth[0]).hypot(d.centre_px[1] - truth[1]);
    assert!(err < 3.0, "{:?}", d.centre_px);
    // 6 m up, a blurred 7 px ring at the border: nothing, rather than a 480 px "ring" 300 px away.
    let image = load("mbzirc_seed1_frame03509_h6.207.png");
    let truth = [291.61, 462.34];
    if let Some(d) = det.detect(&image, Some(6.207), &camera) {
        let err = (d.centre_px[0] - truth[0]).hypot(d.centre_px[1] - truth[1]);
        assert!(err < 5.0, "{:?}", d.centre_px);
    }
}
