//! The pinhole camera on non-square images and for every `fov_axis`: raster → direction →
//! raster round trips at the corners, borders and inside; row 0 at the top and x to the right;
//! the field of view along the axis it names; the direction density integrates to one over
//! the image; the division-free filter `may_see` admits every direction the projection places in
//! the image. Deterministic.

use glam::{Vec2, Vec3};
use radiometry::{Camera, FovAxis};

fn camera(w: u32, h: u32, axis: FovAxis) -> Camera {
    Camera::new(
        Vec3::new(0.3, -0.2, 2.0),
        Vec3::new(0.1, 0.4, -1.0),
        Vec3::new(0.2, 1.0, 0.1),
        50.0,
        axis,
        w,
        h,
    )
}

const SIZES: [(u32, u32); 5] = [(48, 24), (24, 48), (7, 3), (1, 5), (256, 256)];
const AXES: [FovAxis; 3] = [FovAxis::Horizontal, FovAxis::Vertical, FovAxis::Smaller];

#[test]
fn raster_and_direction_round_trip_at_corners_borders_and_inside() {
    for (w, h) in SIZES {
        for axis in AXES {
            let cam = camera(w, h, axis);
            let (wf, hf) = (w as f32, h as f32);
            // 10⁻³ pixel inside each border: a position exactly on it may round outside.
            let e = 1e-3;
            let points = [
                (e, e),
                (wf - e, e),
                (e, hf - e),
                (wf - e, hf - e),
                (wf / 2.0, e),
                (e, hf / 2.0),
                (wf - e, hf / 2.0),
                (wf / 2.0, hf - e),
                (wf / 2.0, hf / 2.0),
                (wf * 0.3, hf * 0.8),
            ];
            for (x, y) in points {
                let r = Vec2::new(x, y);
                let d = cam.direction(r);
                assert!((d.length() - 1.0).abs() < 1e-5);
                let back = cam
                    .raster_of_direction(d)
                    .unwrap_or_else(|| panic!("{w}×{h} {axis:?}: {r} left the image"));
                assert!(
                    (back - r).abs().max_element() < 2e-3 * w.max(h) as f32,
                    "{w}×{h} {axis:?}: {r} came back as {back}"
                );
            }
            // Outside the image: nothing.
            for r in [
                Vec2::new(-0.5, hf / 2.0),
                Vec2::new(wf + 0.5, 0.5),
                Vec2::new(0.5, hf + 0.5),
            ] {
                assert!(
                    cam.raster_of_direction(cam.direction(r)).is_none(),
                    "{w}×{h}: {r}"
                );
            }
            assert!(cam.raster_of_direction(-cam.forward).is_none());
        }
    }
}

#[test]
fn orientation_and_field_of_view() {
    for (w, h) in SIZES {
        for axis in AXES {
            let cam = camera(w, h, axis);
            let (wf, hf) = (w as f32, h as f32);
            let c = Vec2::new(wf / 2.0, hf / 2.0);
            // x grows to the right, y grows downwards (row 0 at the top).
            let right = cam.direction(c + Vec2::new(wf / 4.0, 0.0));
            let down = cam.direction(c + Vec2::new(0.0, hf / 4.0));
            assert!(
                right.dot(cam.right) > 0.0 && down.dot(cam.up) < 0.0,
                "{w}×{h} {axis:?}"
            );
            // The full angle between opposite edges through the centre.
            let angle = |a: Vec2, b: Vec2| {
                cam.direction(a)
                    .angle_between(cam.direction(b))
                    .to_degrees()
            };
            let horizontal = angle(Vec2::new(0.0, hf / 2.0), Vec2::new(wf, hf / 2.0));
            let vertical = angle(Vec2::new(wf / 2.0, 0.0), Vec2::new(wf / 2.0, hf));
            let along = match axis {
                FovAxis::Horizontal => horizontal,
                FovAxis::Vertical => vertical,
                FovAxis::Smaller => {
                    if w <= h {
                        horizontal
                    } else {
                        vertical
                    }
                }
            };
            assert!((along - 50.0).abs() < 0.01, "{w}×{h} {axis:?}: fov {along}");
            // Square pixels: the image plane's aspect is the raster's.
            let aspect = cam.tan_half_x / cam.tan_half_y;
            assert!(
                (aspect - wf / hf).abs() < 1e-4 * aspect,
                "{w}×{h} {axis:?}: aspect {aspect}"
            );
        }
    }
}

/// The solid-angle density of camera directions times the solid angle of each pixel (by a
/// fine grid over the raster) sums to one: the density is normalised over the image.
#[test]
fn direction_density_integrates_to_one() {
    for (w, h) in [(48u32, 24u32), (7, 3)] {
        for axis in AXES {
            let cam = camera(w, h, axis);
            let k = 64; // sub-cells per pixel side
            let (nx, ny) = (w * k, h * k);
            let mut sum = 0.0f64;
            for j in 0..ny {
                for i in 0..nx {
                    let r = Vec2::new((i as f32 + 0.5) / k as f32, (j as f32 + 0.5) / k as f32);
                    let d = cam.direction(r);
                    // Solid angle of the sub-cell: plane area / (distance² · cosθ⁻¹).
                    let cos = d.dot(cam.forward) as f64;
                    let cell = (2.0 * cam.tan_half_x as f64 / nx as f64)
                        * (2.0 * cam.tan_half_y as f64 / ny as f64);
                    let omega = cell * cos * cos * cos;
                    sum += cam.pdf_direction(d) as f64 * omega;
                }
            }
            assert!((sum - 1.0).abs() < 1e-3, "{w}×{h} {axis:?}: ∫ pdf = {sum}");
        }
    }
}

/// `project` is `raster_of_direction`, `importance · cos_theta` and `pdf_direction` (the same
/// floats) for directions on the image, and None beyond its borders and behind the camera.
#[test]
fn projection_is_the_separate_values() {
    let mut inside = 0;
    for (w, h) in SIZES {
        for axis in AXES {
            let cam = camera(w, h, axis);
            for i in 0..=20 {
                for j in 0..=20 {
                    // Raster positions from −25 % to 125 % of the image, and their reverse.
                    let r = Vec2::new(
                        (i as f32 / 20.0 * 1.5 - 0.25) * w as f32,
                        (j as f32 / 20.0 * 1.5 - 0.25) * h as f32,
                    );
                    let d = cam.direction(r);
                    for d in [d, -d, (d + Vec3::new(0.0, 0.3, 0.0)).normalize()] {
                        let got = cam.project(d);
                        let want = cam.raster_of_direction(d).map(|r| {
                            (
                                r,
                                cam.importance(d) * cam.cos_theta(d),
                                cam.pdf_direction(d),
                            )
                        });
                        assert!(got == want, "{w}x{h} {axis:?} {d}: {got:?} {want:?}");
                        // Outside the image both separate values are zero.
                        if want.is_none() {
                            assert!(cam.importance(d) == 0.0 && cam.pdf_direction(d) == 0.0);
                        }
                        inside += usize::from(got.is_some_and(|(_, _, pdf)| pdf > 0.0));
                    }
                }
            }
        }
    }
    assert!(inside > 1000, "{inside} directions on the image");
}

/// `may_see` admits every direction (of any length) that `raster_of_direction` places in the
/// image, near its borders and corners too, and rejects directions well outside it or behind
/// the camera.
#[test]
fn may_see_admits_every_direction_in_the_image() {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    for (w, h) in SIZES {
        for axis in AXES {
            let cam = camera(w, h, axis);
            let (wf, hf) = (w as f32, h as f32);
            let mut inside = 0;
            for k in 0..20_000 {
                // Raster positions spread over the image and a border of 1 % around it, half
                // of them within 10⁻³ pixel of a border.
                let (mut x, mut y) = (next() * 1.02 - 0.01, next() * 1.02 - 0.01);
                if k % 2 == 0 {
                    let e = (next() - 0.5) * 2e-3;
                    if k % 4 == 0 {
                        x = if next() < 0.5 { e / wf } else { 1.0 + e / wf };
                    } else {
                        y = if next() < 0.5 { e / hf } else { 1.0 + e / hf };
                    }
                }
                let d = cam.direction(Vec2::new(x * wf, y * hf));
                let scale = 0.01 + 100.0 * next();
                if cam.raster_of_direction(d).is_some() {
                    inside += 1;
                    assert!(cam.may_see(d * scale), "{w}x{h} {axis:?}: ({x}, {y})");
                }
                if !(-0.005..=1.005).contains(&x) || !(-0.005..=1.005).contains(&y) {
                    assert!(
                        !cam.may_see(d * scale),
                        "{w}x{h} {axis:?}: ({x}, {y}) outside"
                    );
                }
                assert!(!cam.may_see(-d * scale), "behind the camera");
            }
            assert!(inside > 12_000, "{w}x{h} {axis:?}: {inside}");
        }
    }
}
