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
        roulette_depth: 1,
        strategy_images: None,
        planned_spp: None,
    };
    let r = runner::render::render(
        &s,
        scheme.as_ref(),
        settings,
        runner::render::Budget::Spp(9),
        None,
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

    // A sampler laid out for a fixed count: refused before anything is written.
    let mut j = job(&scene, &d.join("ref-z"), 3);
    j.sampler = transport::SamplerKind::ZSobol;
    let e = runner::reference::run(&j).unwrap_err();
    assert!(
        e.contains("--sampler zsobol") && e.contains("`sobol`"),
        "{e}"
    );
    assert!(!d.join("ref-z").exists() || std::fs::read_dir(d.join("ref-z")).unwrap().count() == 0);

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

/// FNV-1a, the checksum of checkpoint files (so that crafted files pass the checksum).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    })
}

/// Found by fuzzing: a checkpoint whose header length is `u64::MAX` (with a valid checksum)
/// panicked. Every length read from the file is checked against its size.
#[test]
fn crafted_checkpoints_are_errors_not_panics() {
    // A real checkpoint's header, with its image size replaced.
    let d = common::tmp("ref-crafted");
    let scene = common::tiny_scene(&d, "furnace", "f", 1);
    runner::reference::run(&job(&scene, &d.join("ref"), 2)).unwrap();
    let real = std::fs::read(ReferencePaths::new(&d.join("ref"), "f").checkpoint).unwrap();
    let hlen = u64::from_le_bytes(real[8..16].try_into().unwrap()) as usize;
    let mut real_header: serde_json::Value = serde_json::from_slice(&real[16..16 + hlen]).unwrap();
    let mut header = |w: u64, h: u64| {
        real_header["width"] = w.into();
        real_header["height"] = h.into();
        real_header.to_string()
    };
    let craft = |hlen: u64, header: &str, data: usize| {
        let mut b = b"GRDFCKP1".to_vec();
        b.extend_from_slice(&hlen.to_le_bytes());
        b.extend_from_slice(header.as_bytes());
        b.extend(std::iter::repeat_n(0u8, data));
        let h = fnv1a(&b);
        b.extend_from_slice(&h.to_le_bytes());
        b
    };
    let h = header(1, 1);
    let big = header(u32::MAX as u64, u32::MAX as u64);
    let cases = [
        ("header length u64::MAX", craft(u64::MAX, &h, 72)),
        (
            "header length past the end",
            craft(h.len() as u64 + 1, &h, 0),
        ),
        ("header length 2^63", craft(1 << 63, &h, 72)),
        (
            "image size that overflows",
            craft(big.len() as u64, &big, 72),
        ),
        ("data shorter than the image", craft(h.len() as u64, &h, 71)),
        ("nothing but the magic", b"GRDFCKP1".to_vec()),
    ];
    for (what, bytes) in cases {
        let r =
            std::panic::catch_unwind(|| Checkpoint::from_bytes(&bytes, Path::new("x.checkpoint")));
        match r {
            Err(_) => panic!("{what}: panicked"),
            Ok(Ok(_)) => panic!("{what}: accepted"),
            Ok(Err(e)) => assert!(
                e.contains("x.checkpoint") && e.contains("not a valid"),
                "{what}: {e}"
            ),
        }
    }
    // The well-formed 1×1 checkpoint reads (the crafting matches the format).
    let ok = craft(h.len() as u64, &h, 72);
    if let Err(e) = Checkpoint::from_bytes(&ok, Path::new("x.checkpoint")) {
        panic!("a well-formed crafted checkpoint was refused: {e}");
    }
}
