//! Ctrl-C (SIGINT) on the real binary: `grdf reference` and `grdf sweep` stop at a pass
//! boundary, leave only complete files (no temporary files, no partial JSON line) and the next
//! run resumes to the same result as an uninterrupted one.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn grdf(dir: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_grdf"));
    c.args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let t = Instant::now();
    while !cond() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn interrupt(child: Child) -> (Option<i32>, String) {
    let st = Command::new("kill")
        .arg("-INT")
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(st.success());
    let o = child.wait_with_output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn no_temp_files(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            !n.contains(".tmp-"),
            "temporary file {n} left in {}",
            dir.display()
        );
    }
}

#[test]
fn ctrl_c_during_reference_leaves_a_checkpoint_that_resumes() {
    let d = common::tmp("int-ref");
    common::tiny_scene(&d, "cornell-box", "cb", 24);
    let ck = d.join("ref/cb.checkpoint");
    let child = grdf(
        &d,
        &[
            "reference",
            "cb.json",
            "--spp",
            "1000000",
            "--dir",
            "ref",
            "--checkpoint-every",
            "2",
            "--threads",
            "1",
        ],
    )
    .spawn()
    .unwrap();
    wait_for("the first checkpoint", || ck.exists());
    let (code, err) = interrupt(child);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("interrupted") && err.contains("run the same command again"),
        "{err}"
    );
    no_temp_files(&d.join("ref"));
    let c = runner::reference::Checkpoint::read(&ck).unwrap().unwrap();
    let passes = c.header.passes;
    assert!(passes >= 2);
    // Continue to passes + 3 and compare with an uninterrupted run of that many.
    let target = (passes + 3).to_string();
    let o = grdf(
        &d,
        &[
            "reference",
            "cb.json",
            "--spp",
            &target,
            "--dir",
            "ref",
            "--threads",
            "1",
        ],
    )
    .output()
    .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = grdf(
        &d,
        &[
            "reference",
            "cb.json",
            "--spp",
            &target,
            "--dir",
            "once",
            "--threads",
            "2",
        ],
    )
    .output()
    .unwrap();
    assert!(o.status.success());
    let a = runner::reference::Checkpoint::read(&ck).unwrap().unwrap();
    let b = runner::reference::Checkpoint::read(&d.join("once/cb.checkpoint"))
        .unwrap()
        .unwrap();
    assert_eq!(
        (a.header.passes, a.header.runs, b.header.runs),
        (passes + 3, 2, 1)
    );
    assert_eq!(a.pixels, b.pixels);
    assert_eq!(a.splats, b.splats);
    assert_eq!(
        std::fs::read(d.join("ref/cb.exr")).unwrap(),
        std::fs::read(d.join("once/cb.exr")).unwrap()
    );
}

#[test]
fn ctrl_c_during_sweep_leaves_whole_lines_and_resumes() {
    let d = common::tmp("int-sweep");
    let c = common::tiny_scene(&d, "cornell-box", "cb", 24);
    let r = common::reference(&d, &c, 4);
    common::write_experiment(
        &d,
        "e",
        serde_json::json!({
            "scenes": [c],
            "schemes": ["path-tracing", "balance"],
            "budgets": {"spp": [2, 40]},
            "seeds": 6,
            "reference_dir": r
        }),
    );
    let results = d.join("out/results.jsonl");
    let child = grdf(&d, &["sweep", "e.json", "--out", "out", "--threads", "1"])
        .spawn()
        .unwrap();
    wait_for("the first result line", || {
        std::fs::read_to_string(&results).is_ok_and(|t| t.lines().count() >= 2)
    });
    let (code, err) = interrupt(child);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("resume"), "{err}");
    let text = std::fs::read_to_string(&results).unwrap();
    assert!(text.ends_with('\n'));
    let done = text.lines().count();
    assert!(
        done < 24,
        "the sweep finished before the interrupt ({done} lines)"
    );
    no_temp_files(&d.join("out"));
    assert!(d.join("out/aggregate.jsonl").exists());
    let o = grdf(&d, &["sweep", "e.json", "--out", "out", "--threads", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = grdf(&d, &["sweep", "e.json", "--out", "full", "--threads", "2"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let a = runner::results::read_results(&results, false)
        .unwrap()
        .records;
    let b = runner::results::read_results(&d.join("full/results.jsonl"), false)
        .unwrap()
        .records;
    assert_eq!(a.len(), 24);
    assert_eq!(common::numbers(&a), common::numbers(&b));
}
