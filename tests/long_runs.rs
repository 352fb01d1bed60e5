//! Long runs that survive. Killed, interrupted and disk-full runs resume from their
//! checkpoints to outputs bitwise identical with an uninterrupted run; damaged checkpoints
//! are reported and the older one used; diverging runs stop with a diagnosis.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::sync::OnceLock;
use std::time::Duration;

/// Heat, a discretized substrate, solidification with rigid contacts, all four
/// non-pressure models: every piece of state a checkpoint must carry.
const CASE: &str = "cases/paper/preheated_300K.toml";

fn splat() -> Command {
    Command::new(env!("CARGO_BIN_EXE_splat"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("splat-long-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_args(out: &Path) -> Command {
    let mut c = splat();
    c.args(["run", CASE, "--level", "smoke", "--out"]).arg(out);
    c
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// The uninterrupted run (two threads, no checkpoints), shared by the tests.
fn reference() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = scratch("reference");
        ok(run_args(&d)
            .args(["--threads", "2", "--no-checkpoints"])
            .output()
            .unwrap());
        d
    })
}

/// Every output of `dir` byte for byte equal to the reference's, metrics.json apart from
/// the keys that time the machine; and no checkpoint or temporary file left behind.
fn assert_same_as_reference(dir: &Path) {
    let r = reference();
    let mut files = 0;
    for sub in ["", "frames", "substrate"] {
        for e in std::fs::read_dir(r.join(sub)).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() || p.file_name().unwrap() == "metrics.json" {
                continue;
            }
            let name = p.strip_prefix(r).unwrap();
            let got = std::fs::read(dir.join(name))
                .unwrap_or_else(|e| panic!("{}: {e}", dir.join(name).display()));
            assert!(
                got == std::fs::read(&p).unwrap(),
                "{} differs",
                name.display()
            );
            files += 1;
        }
        for e in std::fs::read_dir(dir.join(sub)).unwrap() {
            let name = e.unwrap().file_name().into_string().unwrap();
            assert!(!name.contains(".tmp-"), "temporary file {name} left");
        }
    }
    assert!(files > 20, "only {files} files compared");
    let physics = |d: &Path| -> Vec<(String, serde_json::Value)> {
        let text = std::fs::read_to_string(d.join("metrics.json")).unwrap();
        let m: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text).unwrap();
        m.into_iter()
            .filter(|(k, _)| !splat::run::is_timing_key(k))
            .collect()
    };
    assert_eq!(physics(dir), physics(r));
    assert!(
        !dir.join("checkpoints").exists(),
        "a finished run removes its checkpoints"
    );
}

fn checkpoints(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("checkpoints"))
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "bin"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Waits until `ready` holds, failing if the child exits first.
fn wait_for(child: &mut Child, what: &str, ready: impl Fn() -> bool) {
    while !ready() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before {what}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The process is killed (SIGKILL) after its second checkpoint; the newest checkpoint is
/// then truncated, so the resumed run (on one thread) must report it and use the older,
/// and a temporary file of a write cut short is removed.
#[test]
fn killed_run_resumes_bitwise_identically_from_the_older_checkpoint() {
    reference();
    let d = scratch("killed");
    let mut child = run_args(&d)
        .args(["--threads", "2", "--checkpoint-every", "0.2"])
        .spawn()
        .unwrap();
    wait_for(&mut child, "two checkpoints", || checkpoints(&d).len() >= 2);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!d.join("metrics.json").exists());
    let files = checkpoints(&d);
    let newest = files.last().unwrap();
    let bytes = std::fs::read(newest).unwrap();
    std::fs::write(newest, &bytes[..bytes.len() / 2]).unwrap();
    // What a kill during an atomic write leaves (whether or not this kill did): the
    // resume removes it.
    std::fs::write(d.join(".series.csv.tmp-99999-0"), "t,steps\n1").unwrap();

    let o = ok(run_args(&d)
        .args(["--threads", "1", "--resume"])
        .output()
        .unwrap());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&newest.display().to_string()) && err.contains("trying the one before"),
        "{err}"
    );
    assert_same_as_reference(&d);
}

/// Ctrl-C (SIGINT): a checkpoint, exit 130 and a message pointing at --resume; resumed, the
/// run ends as if never stopped. The same signal delivered twice at once (as GNU `timeout`
/// does) counts once: a checkpoint still. The kernel may merge two signals sent at once,
/// so this part can pass without the window; the unit test
/// `only_a_later_second_signal_exits_at_once` pins the window itself (a later second
/// signal exits at once).
#[test]
fn interrupt_checkpoints_exits_130_and_resumes() {
    reference();
    let d = scratch("interrupted");
    let mut child = run_args(&d)
        .args(["--no-checkpoints"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(&mut child, "its third frame", || {
        d.join("frames/00002.vtu").exists()
    });
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted at step") && err.contains("--resume"),
        "{err}"
    );
    assert_eq!(checkpoints(&d).len(), 1);
    ok(run_args(&d).arg("--resume").output().unwrap());
    assert_same_as_reference(&d);

    let d2 = scratch("interrupted-twice");
    let mut child = run_args(&d2)
        .arg("--no-checkpoints")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(&mut child, "its second frame", || {
        d2.join("frames/00001.vtu").exists()
    });
    for _ in 0..2 {
        unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    }
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted at step"), "{err}");
    assert_eq!(
        checkpoints(&d2).len(),
        1,
        "a duplicate signal skipped the checkpoint: {err}"
    );
}

/// A disk that fills during a checkpoint: exit 2 naming the file and the disk, no
/// temporary or half-written file, every frame complete; with space again, --resume ends
/// as the uninterrupted run. The limit is the SPLAT_DISK_LIMIT test hook (bytes this
/// process may write), so the failure falls at the same write every time.
#[test]
fn disk_full_keeps_complete_files_and_resumes() {
    reference();
    let d = scratch("disk-full");
    let o = run_args(&d)
        .args(["--checkpoint-every", "0"])
        .env("SPLAT_DISK_LIMIT", "12000000")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("No space left on device") && err.contains("disk full"),
        "{err}"
    );
    assert!(!d.join("metrics.json").exists());
    assert!(!checkpoints(&d).is_empty(), "{err}");
    for sub in ["frames", "substrate", "checkpoints"] {
        for e in std::fs::read_dir(d.join(sub)).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            assert!(!name.contains(".tmp-"), "temporary {name} left");
            if name.ends_with(".vtu") {
                let text = std::fs::read(&p).unwrap();
                assert!(text.ends_with(b"</VTKFile>\n"), "{name} is incomplete");
            }
        }
    }
    ok(run_args(&d).arg("--resume").output().unwrap());
    assert_same_as_reference(&d);
}

/// Resuming needs a checkpoint of the same case and level; a used folder with only
/// checkpoints in it is still refused without --resume or --force.
#[test]
fn resume_refuses_a_missing_or_foreign_checkpoint() {
    let d = scratch("foreign");
    let o = run_args(&d).arg("--resume").output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no checkpoint to resume from"), "{err}");

    let mut child = run_args(&d)
        .args(["--checkpoint-every", "0", "--no-frames"])
        .spawn()
        .unwrap();
    wait_for(&mut child, "a checkpoint", || !checkpoints(&d).is_empty());
    child.kill().unwrap();
    child.wait().unwrap();
    let o = splat()
        .args([
            "run",
            "cases/paper/preheated_900K.toml",
            "--level",
            "smoke",
            "--resume",
            "--out",
        ])
        .arg(&d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another case or level"), "{err}");
    let o = run_args(&d).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("checkpoints") && err.contains("--force"),
        "{err}"
    );
}

/// Every one of `parts` appears in the message `err`.
fn assert_mentions(err: &str, parts: &[&str]) {
    for part in parts {
        assert!(err.contains(part), "{part:?} not in {err}");
    }
}

/// Runs the smoke case with `from` replaced by `to`; returns (exit code, stderr, out dir).
fn run_with(from: &str, to: &str, tag: &str) -> (Option<i32>, String, PathBuf) {
    let d = scratch(tag);
    std::fs::create_dir_all(&d).unwrap();
    let text = std::fs::read_to_string(CASE).unwrap();
    assert!(text.contains(from));
    // Files the case names relative to itself, made absolute for its copy.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/");
    let text = text
        .replacen(from, to, 1)
        .replace("\"../../", &format!("\"{root}"));
    std::fs::write(d.join("case.toml"), text).unwrap();
    let out = d.join("out");
    let o = splat()
        .args(["run", "--level", "smoke", "--no-frames", "--out"])
        .arg(&out)
        .arg(d.join("case.toml"))
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into(),
        out,
    )
}

/// A density solve capped at one iteration never converges on the impact: the run stops
/// after `solver.max_unconverged_steps` such steps in a row, exit 3, with the step, time,
/// solver and a hint; the series so far is kept and no metrics.json written.
#[test]
fn a_solver_stuck_at_its_cap_stops_the_run() {
    let (code, err, out) = run_with(
        "[solver]\n",
        "[solver]\nmax_iterations = 1\nmin_density_iterations = 1\nmax_unconverged_steps = 3\n",
        "stuck",
    );
    assert_eq!(code, Some(3), "{err}");
    assert_mentions(
        &err,
        &[
            "not converging at step",
            "t = ",
            "density solve",
            "3 steps in a row",
            "hint",
        ],
    );
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    assert!(series.lines().count() >= 2, "{series}");
    assert!(!out.join("metrics.json").exists());
}

/// More fluid leaving the domain than `solver.max_escaped_fraction` stops the run (exit 3)
/// naming the count, the fraction and a particle.
#[test]
fn fluid_leaving_the_domain_beyond_the_limit_stops_the_run() {
    let (code, err, _) = run_with(
        "[solver]\n",
        "[solver]\nmax_escaped_fraction = 0.001\n",
        "escape",
    );
    assert_eq!(code, Some(3), "{err}");
    assert_mentions(
        &err,
        &[
            "particles leaving the domain at step",
            "fluid particles",
            "e.g. particle",
            "solver.max_escaped_fraction = 0.001",
        ],
    );
}

/// `splat reproduce --resume` resumes a case that has checkpoints (to the uninterrupted
/// run's series) and keeps a finished case without running it again.
#[test]
fn reproduce_resume_continues_checkpointed_cases_and_keeps_finished_ones() {
    reference();
    let d = scratch("reproduce");
    let case_dir = d.join("preheated_300K");
    let mut child = run_args(&case_dir)
        .args(["--checkpoint-every", "0.2"])
        .spawn()
        .unwrap();
    wait_for(&mut child, "a checkpoint", || {
        !checkpoints(&case_dir).is_empty()
    });
    child.kill().unwrap();
    child.wait().unwrap();
    let reproduce = || {
        splat()
            .args([
                "reproduce",
                "--level",
                "smoke",
                "--only",
                "preheated_300K",
                "--no-verification",
                "--resume",
                "--out",
            ])
            .arg(&d)
            .output()
            .unwrap()
    };
    let o = reproduce();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("resuming from"), "{err}");
    assert_eq!(
        std::fs::read(case_dir.join("series.csv")).unwrap(),
        std::fs::read(reference().join("series.csv")).unwrap()
    );
    let before = std::fs::read(case_dir.join("metrics.json")).unwrap();
    let o = reproduce();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("finished earlier, kept"), "{err}");
    assert_eq!(
        std::fs::read(case_dir.join("metrics.json")).unwrap(),
        before
    );
}

/// Ctrl-C during `splat reproduce`: the running case checkpoints, the reproduction stops
/// with exit 130 pointing at `reproduce --resume`, which then finishes that case.
#[test]
fn interrupted_reproduce_stops_and_resumes() {
    let d = scratch("reproduce-interrupted");
    let args = |resume: bool| {
        let mut c = splat();
        c.args([
            "reproduce",
            "--level",
            "smoke",
            "--only",
            "preheated_300K",
            "--no-verification",
            "--out",
        ])
        .arg(&d);
        if resume {
            c.arg("--resume");
        }
        c
    };
    let mut child = args(false)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(&mut child, "its second frame", || {
        d.join("preheated_300K/frames/00001.vtu").exists()
    });
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("reproduce --resume"), "{err}");
    assert!(!checkpoints(&d.join("preheated_300K")).is_empty());
    let o = args(true).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("resuming from"), "{err}");
    assert!(d.join("preheated_300K/metrics.json").exists(), "{err}");
}
