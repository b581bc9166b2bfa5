//! Shadow rays and camera rays see the same geometry. A black panel stands 5·10⁻⁵ in front of
//! the pinhole and covers the left half of the view: camera rays (which start at the pinhole)
//! hit it, so the left half is black. Light tracing joins wall points to the pinhole with a
//! shadow ray, which must hit the panel too. With shadow rays shortened by a relative 10⁻⁴ of
//! their length (as they were), they stopped short of the panel and light tracing and balance
//! BDPT saw the wall through it (image mean 0.156 instead of 0.078). Now only the robust
//! offsets at the two ends decide what a connection may miss. Welch t-tests of each channel's
//! image mean over independent passes against path tracing, family-wise level 0.001 (Šidák
//! over 3 channels × 2 schemes): false-positive rate at most 0.1 %.

mod common;
use common::*;

const SCENE: &str = r#"{
  "camera": {"position": [0, 0.5, 2], "look_at": [0, 0.5, 0], "up": [0, 1, 0], "fov_deg": 50,
             "fov_axis": "vertical", "width": 16, "height": 16},
  "materials": {"white": {"type": "lambert", "albedo": [0.6, 0.6, 0.6]},
                "black": {"type": "lambert", "albedo": [0, 0, 0]}},
  "shapes": [
    {"type": "quad", "name": "wall", "material": "white", "origin": [-2, -1, 0],
     "edge_u": [4, 0, 0], "edge_v": [0, 3, 0]},
    {"type": "quad", "name": "light", "material": "black", "origin": [-0.5, 1.5, 0.5],
     "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "emission": [5, 5, 5]},
    {"type": "quad", "name": "panel", "material": "black", "origin": [-1, -1, 1.99995],
     "edge_u": [1, 0, 0], "edge_v": [0, 3, 0]}
  ]
}"#;

#[test]
fn connections_to_the_camera_see_an_occluder_at_the_pinhole() {
    let scene = scene_from(SCENE);
    let pt = transport::parse_scheme("path-tracing").unwrap();
    let reference = render_passes(&scene, pt.as_ref(), 400, 11, 1);
    let level = sidak(1e-3, 3 * 2);
    for (name, passes) in [("light-tracing", 400), ("balance", 200)] {
        let s = transport::parse_scheme(name).unwrap();
        let stats = render_passes(&scene, s.as_ref(), passes, 12, 1);
        assert_eq!(stats.lost, transport::Lost::default());
        for c in 0..3 {
            let (a, b) = (column(&stats.channel, c), column(&reference.channel, c));
            let (ma, sa) = mean_se(&a);
            let (mb, sb) = mean_se(&b);
            let p = welch_p(&a, &b);
            eprintln!(
                "{name} channel {c}: {ma:.5} ± {sa:.5} vs path tracing {mb:.5} ± {sb:.5}, p = {p:.3e}"
            );
            assert!(
                p > level,
                "{name} sees the wall through the panel: {ma} vs {mb} (p = {p:e})"
            );
        }
    }
}
