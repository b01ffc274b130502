//! Output sets are replaced as a whole (issue 10): `qsr_sched::cli::OutputSet` stages a run's
//! files beside the target directory and swaps them in one step, keeping the files it does not
//! write; `robot --out` and `paper-checks --out` killed at random moments leave the previous
//! set or the new one, never a part or a mixture.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use qsr_sched::cli::OutputSet;
use rand::{Rng, SeedableRng};

const BIN: &str = env!("CARGO_BIN_EXE_qsr-sched");

/// The four figures `robot --out` writes.
const FIGURES: [&str; 4] = [
    "signals.svg",
    "trajectory_comparison.svg",
    "error_comparison.svg",
    "torques_comparison.svg",
];

/// Content of the stand-in "previous set": complete files another run would not write.
const OLD: &str = "<svg>previous set</svg>\n";

fn temp_dir(tag: &str) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let d = std::env::temp_dir().join(format!(
        "qsr-atomic-{tag}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read(p: &Path) -> Option<String> {
    std::fs::read_to_string(p).ok()
}

/// Names in `dir` (sorted).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// A first run creates the directory in one step: absent until the commit, complete after it,
/// and nothing of the staging left beside it.
#[test]
fn a_first_set_appears_whole_at_the_commit() {
    let root = temp_dir("first");
    let dir = root.join("out");
    let set = OutputSet::begin(&dir).unwrap();
    std::fs::write(set.path().join("a.svg"), "a").unwrap();
    std::fs::create_dir(set.path().join("figures")).unwrap();
    std::fs::write(set.path().join("figures/b.svg"), "b").unwrap();
    assert!(!dir.exists(), "the target appeared before the commit");
    set.commit().unwrap();
    assert_eq!(read(&dir.join("a.svg")).as_deref(), Some("a"));
    assert_eq!(read(&dir.join("figures/b.svg")).as_deref(), Some("b"));
    assert_eq!(names(&root), vec!["out".to_string()], "staging left behind");
    let _ = std::fs::remove_dir_all(root);
}

/// Files the run does not write survive the swap (also one created during the run), the
/// written ones replace theirs, and the target is untouched until the commit.
#[test]
fn a_new_set_replaces_its_files_and_keeps_the_others() {
    let root = temp_dir("keep");
    let dir = root.join("out");
    std::fs::create_dir_all(dir.join("keep")).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    std::fs::write(dir.join("keep/a.txt"), "also mine").unwrap();
    std::fs::write(dir.join("a.svg"), OLD).unwrap();
    let set = OutputSet::begin(&dir).unwrap();
    // A file of the previous set is readable from the staging directory (inputs such as
    // campaign.json are read from the target, but nothing breaks if read from the staging).
    assert_eq!(read(&set.path().join("notes.txt")).as_deref(), Some("mine"));
    // Written the way the library writes: a temporary then a rename (never in place).
    std::fs::write(set.path().join(".a.tmp"), "new a").unwrap();
    std::fs::rename(set.path().join(".a.tmp"), set.path().join("a.svg")).unwrap();
    std::fs::write(set.path().join("b.svg"), "new b").unwrap();
    std::fs::write(dir.join("late.txt"), "written during the run").unwrap();
    assert_eq!(read(&dir.join("a.svg")).as_deref(), Some(OLD));
    assert!(!dir.join("b.svg").exists());
    set.commit().unwrap();
    assert_eq!(read(&dir.join("a.svg")).as_deref(), Some("new a"));
    assert_eq!(read(&dir.join("b.svg")).as_deref(), Some("new b"));
    assert_eq!(read(&dir.join("notes.txt")).as_deref(), Some("mine"));
    assert_eq!(read(&dir.join("keep/a.txt")).as_deref(), Some("also mine"));
    assert_eq!(
        read(&dir.join("late.txt")).as_deref(),
        Some("written during the run")
    );
    assert_eq!(names(&root), vec!["out".to_string()], "staging left behind");
    let _ = std::fs::remove_dir_all(root);
}

/// A set dropped without a commit (a failed run) changes nothing and leaves no staging.
#[test]
fn a_failed_run_changes_nothing() {
    let root = temp_dir("drop");
    let dir = root.join("out");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("a.svg"), OLD).unwrap();
    {
        let set = OutputSet::begin(&dir).unwrap();
        std::fs::write(set.path().join("b.svg"), "new").unwrap();
    }
    assert_eq!(names(&dir), vec!["a.svg".to_string()]);
    assert_eq!(read(&dir.join("a.svg")).as_deref(), Some(OLD));
    assert_eq!(names(&root), vec!["out".to_string()], "staging left behind");
    let _ = std::fs::remove_dir_all(root);
}

/// The staging directory of a killed run (its process gone) is removed by the next run.
#[test]
fn stagings_of_killed_runs_are_cleaned_up() {
    let root = temp_dir("stale");
    let dir = root.join("out");
    // No process has this id (above Linux's largest pid_max, 2²²).
    let stale = root.join(".out.qsr-staging.4999999.0.tmp");
    std::fs::create_dir_all(stale.join("figures")).unwrap();
    std::fs::write(stale.join("figures/x.svg"), "partial").unwrap();
    let set = OutputSet::begin(&dir).unwrap();
    if cfg!(target_os = "linux") {
        assert!(!stale.exists(), "stale staging kept");
    }
    drop(set);
    let _ = std::fs::remove_dir_all(root);
}

/// The state of a figure directory after a kill: every figure from the previous set, or every
/// one complete and new. Panics (naming the files) on a part or a mixture.
fn classify(dir: &Path) -> &'static str {
    let contents: Vec<Option<String>> = FIGURES.iter().map(|f| read(&dir.join(f))).collect();
    let old = contents.iter().all(|c| c.as_deref() == Some(OLD));
    let new = contents.iter().all(|c| {
        c.as_deref()
            .is_some_and(|s| s != OLD && s.trim_end().ends_with("</svg>"))
    });
    let lens: Vec<Option<usize>> = contents
        .iter()
        .map(|c| c.as_ref().map(|s| s.len()))
        .collect();
    assert!(
        old || new,
        "a part or a mixture of two sets: {lens:?} in {}",
        dir.display()
    );
    if old {
        "previous"
    } else {
        "new"
    }
}

/// Put the stand-in previous set (and a file of the user) into `dir`.
fn previous_set(dir: &Path, sub: &str) {
    let figs = dir.join(sub);
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(&figs).unwrap();
    for f in FIGURES {
        std::fs::write(figs.join(f), OLD).unwrap();
    }
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
}

/// Run `args` and kill it (SIGKILL) after `after`; true when it had already finished.
fn run_and_kill(args: &[&str], after: Duration) -> bool {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while start.elapsed() < after {
        if child.try_wait().unwrap().is_some() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill();
    let _ = child.wait();
    false
}

/// Kill `args` (writing its set into `dir/sub`) at seeded random moments over its whole run,
/// more densely near the end where the set is written; check each outcome.
fn kill_at_random_moments(args: &[&str], dir: &Path, sub: &str, kills: usize, seed: u64) {
    previous_set(dir, sub);
    let t0 = Instant::now();
    assert!(
        run_and_kill(args, Duration::from_secs(600)),
        "{args:?} did not finish"
    );
    let full = t0.elapsed();
    assert_eq!(
        classify(&dir.join(sub)),
        "new",
        "a complete run left the previous set"
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut seen = Vec::new();
    for k in 0..kills {
        previous_set(dir, sub);
        // Half anywhere in the run, half in its last fifth (figure writing and the swap).
        let frac = if k % 2 == 0 {
            rng.gen_range(0.0..1.0)
        } else {
            rng.gen_range(0.8..1.1)
        };
        let finished = run_and_kill(args, full.mul_f64(frac));
        let state = classify(&dir.join(sub));
        assert_eq!(read(&dir.join("notes.txt")).as_deref(), Some("mine"));
        if finished {
            assert_eq!(state, "new", "a finished run left the previous set");
        }
        seen.push((frac, finished, state));
    }
    eprintln!("{args:?}: full run {full:?}; kills (fraction, finished, state): {seen:?}");
}

/// `robot --out` killed at random moments (including while the figures are written) leaves
/// either the previous four figures or four complete new ones, and keeps the user's files.
#[test]
fn robot_out_killed_at_random_moments_leaves_one_whole_set() {
    let root = temp_dir("robot-kill");
    let dir = root.join("figs");
    let d = dir.to_str().unwrap().to_string();
    kill_at_random_moments(&["robot", "--out", &d], &dir, "", 8, 20261214);
    let _ = std::fs::remove_dir_all(root);
}

/// `paper-checks --out` killed at random moments leaves the previous report and figures or the
/// complete new ones, and keeps the files beside them.
#[test]
fn paper_checks_out_killed_at_random_moments_leaves_one_whole_set() {
    let root = temp_dir("pc-kill");
    let dir = root.join("pc");
    let d = dir.to_str().unwrap().to_string();
    kill_at_random_moments(
        &["paper-checks", "--cases", "1", "--out", &d],
        &dir,
        "figures",
        4,
        20261215,
    );
    let _ = std::fs::remove_dir_all(root);
}

/// `write_set_atomic`: concurrent writers into one directory each leave complete files (unique
/// temporary names), and a failed set replaces nothing and leaves no temporary.
#[test]
fn atomic_sets_leave_complete_files_or_none_and_unique_temporaries() {
    let dir = temp_dir("files");
    // Concurrent writers into one directory (fixed temporary names made one of them fail).
    let handles: Vec<_> = (0..4)
        .map(|i| {
            let d = dir.clone();
            std::thread::spawn(move || {
                let body = format!("writer {i}").repeat(10_000);
                qsr_sched::cli::write_set_atomic(
                    &d,
                    &[("a.svg", body.as_bytes()), ("b.svg", body.as_bytes())],
                )
                .map(|_| body)
            })
        })
        .collect();
    let bodies: Vec<String> = handles
        .into_iter()
        .map(|h| h.join().unwrap().unwrap())
        .collect();
    let a = std::fs::read_to_string(dir.join("a.svg")).unwrap();
    assert!(
        bodies.contains(&a),
        "a.svg is not one writer's complete content"
    );
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "temporary files left: {names:?}");
    // A failed set replaces nothing and leaves no temporary.
    let missing = dir.join("missing");
    assert!(qsr_sched::cli::write_set_atomic(&missing, &[("a.svg", b"x")]).is_err());
    assert_eq!(std::fs::read_to_string(dir.join("a.svg")).unwrap(), a);
    let _ = std::fs::remove_dir_all(dir);
}

/// `robot --out DIR` names the figures where they end up (in `DIR`, not in the staging
/// directory they were written to).
#[test]
fn robot_reports_the_final_figure_paths() {
    let root = temp_dir("paths");
    let dir = root.join("figs");
    let out = Command::new(BIN)
        .args(["robot", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let figs: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("figure: "))
        .collect();
    assert_eq!(figs.len(), FIGURES.len(), "{text}");
    for f in figs {
        assert!(
            Path::new(f).starts_with(&dir) && Path::new(f).is_file(),
            "{f}"
        );
    }
    let _ = std::fs::remove_dir_all(root);
}
