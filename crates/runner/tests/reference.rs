//! References: checkpointed accumulation that resumes bit-identically, adding samples,
//! refusing stale or mismatched references and checkpoints, the reference's own error estimate.

mod common;

use runner::reference::{
    Checkpoint, ReferenceJob, ReferenceOutcome, ReferencePaths, load_reference_in,
};
use std::path::Path;

fn job(scene: &Path, dir: &Path, spp: u32) -> ReferenceJob {
    let mut j = ReferenceJob::new(scene, spp);
    j.dir = dir.to_path_buf();
    j.threads = 1;
    j.checkpoint_every = 2;
    j
}

fn checkpoint(dir: &Path, name: &str) -> Checkpoint {
    Checkpoint::read(&ReferencePaths::new(dir, name).checkpoint)
        .unwrap()
        .unwrap()
}

#[test]
fn interrupted_and_extended_references_equal_an_uninterrupted_run() {
    let d = common::tmp("ref-resume");
    let scene = common::tiny_scene(&d, "cornell-box", "cb", 10);
    // Uninterrupted: 9 spp.
    let once = d.join("once");
    let o = runner::reference::run(&job(&scene, &once, 9)).unwrap();
    let ReferenceOutcome::Done { info, added } = o else {
        panic!("{o:?}")
    };
    assert_eq!((info.spp, added, info.runs), (9, 9, 1));

    // Interrupted after 3 passes, resumed to 5, then extended to 9.
    let parts = d.join("parts");
    let mut j = job(&scene, &parts, 5);
    j.stop_after = Some(3);
    let o = runner::reference::run(&j).unwrap();
    assert_eq!(
        o,
        ReferenceOutcome::Interrupted {
            passes: 3,
            target: 5
        }
    );
    assert!(!ReferencePaths::new(&parts, "cb").image.exists());
    assert_eq!(checkpoint(&parts, "cb").header.passes, 3);
    let ReferenceOutcome::Done { info, added } =
        runner::reference::run(&job(&scene, &parts, 5)).unwrap()
    else {
        panic!()
    };
    assert_eq!((info.spp, added), (5, 2));
    let ReferenceOutcome::Done { info, added } =
        runner::reference::run(&job(&scene, &parts, 9)).unwrap()
    else {
        panic!()
    };
    assert_eq!((info.spp, added, info.runs), (9, 4, 3));

    // Bit-identical sums, counts and images.
    let (a, b) = (checkpoint(&once, "cb"), checkpoint(&parts, "cb"));
    assert_eq!(a.pixels, b.pixels);
    assert_eq!(a.splats, b.splats);
    assert_eq!(a.sumsq, b.sumsq);
    assert_eq!(a.header.rays, b.header.rays);
    assert_eq!(a.header.passes, 9);
    let s = scene::load(&scene).unwrap();
    let (ia, _) = load_reference_in(&once, &s).unwrap();
    let (ib, info_b) = load_reference_in(&parts, &s).unwrap();
    assert_eq!(ia, ib);
    assert!(info_b.half_float);
    assert_eq!(info_b.scene_hash, s.hash);
    assert_eq!(info_b.estimator, "balance");

    // It also equals a plain 9-spp render with the same settings (to half precision).
    let scheme = transport::parse_scheme("balance").unwrap();
    let settings = transport::RenderSettings {
        seed: 0,
        max_depth: -1,
        sampler: transport::SamplerKind::Sobol,
        russian_roulette: true,
        strategy_images: None,
    };
    let r = runner::render_cmd::render(
        &s,
        scheme.as_ref(),
        settings,
        runner::render_cmd::Budget::Spp(9),
        1,
        None,
    )
    .unwrap();
    assert_eq!(r.counts, a.header.rays.counts());
    let exact = a.image();
    assert_eq!(exact.pixels, r.image.pixels);
    for (x, y) in ib.pixels.iter().zip(&exact.pixels) {
        assert!(
            (*x - *y).abs().max_element() <= 1e-3 * y.abs().max_element() + 1e-6,
            "{x} vs {y}"
        );
    }

    // Asking again is a no-op; asking for fewer samples keeps the larger reference.
    let ReferenceOutcome::Done { info, added } =
        runner::reference::run(&job(&scene, &parts, 9)).unwrap()
    else {
        panic!()
    };
    assert_eq!((info.spp, added), (9, 0));
    let ReferenceOutcome::Done { info, .. } =
        runner::reference::run(&job(&scene, &parts, 4)).unwrap()
    else {
        panic!()
    };
    assert_eq!(info.spp, 9);
}

#[test]
fn stale_and_mismatched_references_are_refused() {
    let d = common::tmp("ref-stale");
    let scene = common::tiny_scene(&d, "furnace", "f", 6);
    let dir = d.join("ref");
    runner::reference::run(&job(&scene, &dir, 3)).unwrap();

    // Other settings than the checkpoint's: refused with a clear message.
    let mut j = job(&scene, &dir, 6);
    j.seed = 5;
    let e = runner::reference::run(&j).unwrap_err();
    assert!(
        e.contains("seed 0") && e.contains("asks for 5") && e.contains("--restart"),
        "{e}"
    );
    let mut j = job(&scene, &dir, 6);
    j.scheme = "path-tracing".into();
    let e = runner::reference::run(&j).unwrap_err();
    assert!(e.contains("estimator"), "{e}");

    // The scene changes: the reference is stale, for `grdf reference` and for loading.
    std::fs::write(
        &scene,
        std::fs::read_to_string(&scene)
            .unwrap()
            .replace("0.8", "0.75"),
    )
    .unwrap();
    let s = scene::load(&scene).unwrap();
    let e = load_reference_in(&dir, &s).unwrap_err();
    assert!(
        e.contains("stale") && e.contains("f.exr") && e.contains("--restart"),
        "{e}"
    );
    let e = runner::reference::run(&job(&scene, &dir, 6)).unwrap_err();
    assert!(e.contains("stale"), "{e}");
    // --restart replaces it.
    let mut j = job(&scene, &dir, 2);
    j.restart = true;
    let ReferenceOutcome::Done { info, .. } = runner::reference::run(&j).unwrap() else {
        panic!()
    };
    assert_eq!((info.spp, info.scene_hash.as_str()), (2, s.hash.as_str()));
    assert!(load_reference_in(&dir, &s).is_ok());

    // A missing reference names the command that makes it.
    let e = load_reference_in(&d.join("nowhere"), &s).unwrap_err();
    assert!(
        e.contains("no reference") && e.contains("grdf reference"),
        "{e}"
    );

    // A missing checkpoint: samples cannot be added exactly.
    std::fs::remove_file(ReferencePaths::new(&dir, "f").checkpoint).unwrap();
    let e = runner::reference::run(&job(&scene, &dir, 4)).unwrap_err();
    assert!(e.contains("checkpoint") && e.contains("--restart"), "{e}");

    // A damaged checkpoint is refused.
    runner::reference::run(&{
        let mut j = job(&scene, &dir, 2);
        j.restart = true;
        j
    })
    .unwrap();
    let p = ReferencePaths::new(&dir, "f").checkpoint;
    let mut bytes = std::fs::read(&p).unwrap();
    let n = bytes.len();
    bytes[n / 2] ^= 0x55;
    std::fs::write(&p, bytes).unwrap();
    let e = runner::reference::run(&job(&scene, &dir, 4)).unwrap_err();
    assert!(e.contains("checksum"), "{e}");
}

/// The reference's own error estimate (per-pass variance / spp) predicts the error between two
/// independent references: E[relMSE(a, b)] ≈ est(a) + est(b).
#[test]
fn estimated_error_predicts_the_difference_of_two_references() {
    let d = common::tmp("ref-estimate");
    let scene = common::tiny_scene(&d, "cornell-box", "cb", 16);
    let mut infos = Vec::new();
    for seed in [1, 2] {
        let mut j = job(&scene, &d.join(format!("r{seed}")), 24);
        j.seed = seed;
        j.sampler = transport::SamplerKind::Independent;
        j.scheme = "path-tracing".into();
        j.checkpoint_every = 100;
        let ReferenceOutcome::Done { info, .. } = runner::reference::run(&j).unwrap() else {
            panic!()
        };
        infos.push(info);
    }
    let s = scene::load(&scene).unwrap();
    let (a, _) = load_reference_in(&d.join("r1"), &s).unwrap();
    let (b, _) = load_reference_in(&d.join("r2"), &s).unwrap();
    let m = runner::metrics::compute(&a, &b).unwrap();
    let predicted = infos[0].estimated_rel_mse.unwrap() + infos[1].estimated_rel_mse.unwrap();
    let q = m.rel_mse / predicted;
    // relMSE against a noisy b weighs by b² instead of the truth's: allow a wide band.
    assert!(
        q > 0.5 && q < 2.0,
        "measured {} predicted {predicted}",
        m.rel_mse
    );
}
