//! `experiments/slurm/sweep.sbatch` run by bash with the Slurm array variables set by hand
//! (and a stand-in `sbatch` that records its arguments): the submit step queues an array of N
//! shard tasks and a merge that depends on them; the N shard tasks and the merge give the same
//! results as an unsharded sweep. Also: the `grdf` binary's exit status and messages.

mod common;

use runner::results;
use serde_json::json;
use std::path::Path;
use std::process::Command;

fn script() -> std::path::PathBuf {
    common::root().join("experiments/slurm/sweep.sbatch")
}

fn bash(dir: &Path, args: &[&str], env: &[(&str, String)]) -> std::process::Output {
    let path = format!(
        "{}:{}",
        dir.join("bin").display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut c = Command::new("bash");
    c.arg(script())
        .args(args)
        .current_dir(dir)
        .env("GRDF", env!("CARGO_BIN_EXE_grdf"))
        .env("PATH", path);
    for k in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_SUBMIT_DIR",
        "SLURM_CPUS_PER_TASK",
        "OUT",
        "SHARDS",
    ] {
        c.env_remove(k);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "bash {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

#[test]
fn sbatch_script_shards_and_merges_like_an_unsharded_sweep() {
    let d = common::tmp("slurm");
    let (f, c, r) = common::tiny_setup(&d);
    common::write_experiment(
        &d,
        "tiny",
        json!({
            "scenes": [f, c],
            "schemes": ["path-tracing", "specularity", "balance"],
            "budgets": {"spp": [1, 2], "rays": [800]},
            "seeds": 2,
            "reference_dir": r
        }),
    );
    // A stand-in sbatch: records its arguments, answers like `sbatch --parsable`.
    std::fs::create_dir_all(d.join("bin")).unwrap();
    let fake = d.join("bin/sbatch");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/bash\necho \"$*\" >> {}\necho 4242\n",
            d.join("sbatch.log").display()
        ),
    )
    .unwrap();
    Command::new("chmod").arg("+x").arg(&fake).status().unwrap();

    let out = d.join("out").display().to_string();
    let o = bash(&d, &["submit", "tiny.json", "3"], &[("OUT", out.clone())]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("job array 4242 (3 tasks)"));
    let log = std::fs::read_to_string(d.join("sbatch.log")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    assert_eq!(lines.len(), 2, "{log}");
    assert!(
        lines[0].contains("--array=0-2") && lines[0].ends_with(&format!("shard tiny.json {out}")),
        "{}",
        lines[0]
    );
    assert!(
        lines[1].contains("--dependency=afterok:4242")
            && lines[1].ends_with(&format!("merge tiny.json {out}")),
        "{}",
        lines[1]
    );

    // The three array tasks, as Slurm would start them (from another directory).
    for task in 0..3 {
        bash(
            &d.join("bin"),
            &["shard", "tiny.json", &out],
            &[
                ("SLURM_ARRAY_TASK_ID", task.to_string()),
                ("SLURM_ARRAY_TASK_COUNT", "3".into()),
                ("SLURM_ARRAY_TASK_MIN", "0".into()),
                ("SLURM_CPUS_PER_TASK", "1".into()),
                ("SLURM_SUBMIT_DIR", d.display().to_string()),
            ],
        );
    }
    for k in 1..=3 {
        assert!(d.join(format!("out/shard-{k}/results.jsonl")).exists());
    }
    bash(
        &d,
        &["merge", "tiny.json", &out],
        &[("SLURM_SUBMIT_DIR", d.display().to_string())],
    );
    let merged = results::read_results(&d.join("out/results.jsonl"), false)
        .unwrap()
        .records;
    assert!(d.join("out/aggregate.jsonl").exists());
    assert!(d.join("out/plots/cornell12-relmse-vs-rays.png").exists());

    // The same experiment unsharded, through the binary.
    let st = Command::new(env!("CARGO_BIN_EXE_grdf"))
        .args(["sweep", "tiny.json", "--out", "full", "--threads", "1"])
        .current_dir(&d)
        .status()
        .unwrap();
    assert!(st.success());
    let full = results::read_results(&d.join("full/results.jsonl"), false)
        .unwrap()
        .records;
    assert_eq!(full.len(), 2 * 3 * 3 * 2);
    assert_eq!(common::numbers(&merged), common::numbers(&full));
}

#[test]
fn binary_reports_errors_with_exit_status_1() {
    let d = common::tmp("cli-errors");
    std::fs::write(
        d.join("bad.json"),
        r#"{"scenes": ["nope.json"], "schemes": ["balance"], "budgets": {"spp": [1]}, "seeds": 1}"#,
    )
    .unwrap();
    let run = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_grdf"))
            .args(args)
            .current_dir(&d)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, err) = run(&["sweep", "bad.json"]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("error: bad.json: scenes[0]") && err.contains("nope.json"),
        "{err}"
    );
    let (code, err) = run(&["sweep", "bad.json", "--shard", "3/2"]);
    assert_eq!(code, Some(1), "{err}");
    let (code, err) = run(&["reference", "nope.json"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("nope.json"), "{err}");
    let (code, err) = run(&["merge", "missing.jsonl", "--out", "m.jsonl"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("missing.jsonl"), "{err}");
    let (code, _) = run(&["plot", "missing.jsonl", "--out", "p"]);
    assert_eq!(code, Some(1));
}
