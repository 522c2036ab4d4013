//! `--shard I/N` and `merge`: the shards of a run, merged, are the unsharded run's files, byte
//! for byte; and `merge` refuses what is not the complete set of one run's shards.

mod common;

use common::freqstudy;
use std::path::{Path, PathBuf};

/// Every file under `dir` with its bytes, by path relative to `dir`.
fn tree(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(PathBuf, Vec<u8>)>) {
        for e in std::fs::read_dir(dir).expect("directory").flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).expect("under root").to_path_buf();
                out.push((rel, std::fs::read(&p).expect("file")));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

fn ok(args: &[&str]) -> String {
    let o = freqstudy(args);
    assert!(o.status.success(), "freqstudy {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn path(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// `command FILE` unsharded into `full`, then as 3 shards (given to `merge` out of order)
/// merged into `merged`: both trees are the same files with the same bytes.
fn assert_merge_is_identity(command: &str, file: &str, expected: &[&str]) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let full = tmp.path().join("full");
    ok(&[command, file, "-o", &path(&full)]);
    let shards: Vec<PathBuf> = (1..=3).map(|i| tmp.path().join(format!("shard{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        let out = ok(&[command, file, "-o", &path(dir), "--shard", &format!("{}/3", i + 1)]);
        assert!(!out.contains("expect "), "a shard checks no expect (they may compare cases of other shards)");
    }
    let merged = tmp.path().join("merged");
    let (a, b, c) = (path(&shards[2]), path(&shards[0]), path(&shards[1]));
    let said = ok(&["merge", &path(&merged), &a, &b, &c]);
    assert!(said.contains("merged 3 shards"), "{said}");
    let (want, got) = (tree(&full), tree(&merged));
    let names = |t: &[(PathBuf, Vec<u8>)]| t.iter().map(|(p, _)| path(p)).collect::<Vec<_>>();
    assert_eq!(names(&got), names(&want), "the merged directory holds other files than the unsharded run's");
    for ((p, w), (_, g)) in want.iter().zip(&got) {
        assert!(w == g, "{} differs between the unsharded run and the merged shards", p.display());
    }
    for name in expected {
        assert!(want.iter().any(|(p, _)| p.ends_with(name)), "the run wrote no {name}: {:?}", names(&want));
    }
    // Each shard holds its slice only, and its manifest.
    let rows = |d: &Path| {
        let csv = tree(d).into_iter().filter(|(p, _)| p.extension().is_some_and(|x| x == "csv"));
        csv.map(|(_, b)| b.iter().filter(|&&c| c == b'\n').count()).sum::<usize>()
    };
    assert!(shards.iter().all(|d| rows(d) < rows(&full)), "a shard ran everything");
    assert!(shards.iter().all(|d| tree(d).iter().any(|(p, _)| p.ends_with("shard.json"))));
}

#[test]
fn a_multi_case_study_merged_from_three_shards_is_the_unsharded_run() {
    // Six cases, two plots over all of them, expects that compare cases of different shards,
    // an included file (source.study, the expects' file and line).
    assert_merge_is_identity(
        "run",
        "scenarios/hygov/fig13.study",
        &["fig13/fig13_speed.svg", "fig13/expects.csv", "fig13/summary.csv", "fig13/log.csv", "fig13/source.study"],
    );
}

#[test]
fn a_network_study_with_protections_merged_from_three_shards_is_the_unsharded_run() {
    // Relays (`<case>.events.csv`), the operating point (`flow_buses.csv`).
    assert_merge_is_identity(
        "run",
        "tests/network/ufls.study",
        &["gen_trip/with_shedding.events.csv", "gen_trip/flow_buses.csv", "gen_trip/expects.csv"],
    );
}

#[test]
fn a_sweep_merged_from_three_shards_is_the_unsharded_sweep() {
    // 14 454 points, a contour plot of the whole grid.
    assert_merge_is_identity("sweep", "scenarios/linear/fig9.study", &["fig9/sweep.csv", "fig9/fig9.svg"]);
}

#[test]
fn a_tune_merged_from_three_shards_is_the_unsharded_tune() {
    assert_merge_is_identity("tune", "scenarios/hygov/tune_table6.study", &["table6_itae/tune.csv"]);
}

fn refused(args: &[&str]) -> String {
    let o = freqstudy(args);
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "freqstudy {args:?} was not refused: {stderr}");
    assert!(stderr.contains("freqstudy::merge") && stderr.contains("help:"), "{stderr}");
    stderr
}

#[test]
fn merge_refuses_missing_duplicated_and_foreign_shards_and_writes_nothing() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = |name: &str| path(&tmp.path().join(name));
    let fig13 = "scenarios/hygov/fig13.study";
    for i in 1..=3 {
        ok(&["run", fig13, "-o", &dir(&format!("s{i}")), "--shard", &format!("{i}/3")]);
    }
    ok(&["run", "tests/network/ufls.study", "-o", &dir("other"), "--shard", "2/3"]);
    ok(&["run", fig13, "-o", &dir("two"), "--shard", "2/2"]);
    let out = dir("out");

    let missing = refused(&["merge", &out, &dir("s1"), &dir("s3")]);
    assert!(missing.contains("missing shard 2 of 3"), "{missing}");
    let twice = refused(&["merge", &out, &dir("s1"), &dir("s2"), &dir("s2"), &dir("s3")]);
    assert!(twice.contains("shard 2/3 of study `fig13` is given twice"), "{twice}");
    let foreign = refused(&["merge", &out, &dir("s1"), &dir("s2"), &dir("s3"), &dir("other")]);
    assert!(foreign.contains("different sources"), "{foreign}");
    let counts = refused(&["merge", &out, &dir("s1"), &dir("two"), &dir("s3")]);
    assert!(counts.contains("different runs"), "{counts}");
    let empty = refused(&["merge", &out, &dir("s1"), &path(Path::new("scenarios"))]);
    assert!(empty.contains("holds no shard"), "{empty}");
    let into_shard = refused(&["merge", &dir("s1"), &dir("s1"), &dir("s2"), &dir("s3")]);
    assert!(into_shard.contains("is one of the shards' directories"), "{into_shard}");

    // A manifest that names a file outside its shard's directory.
    let manifest = tmp.path().join("s1/fig13/shard.json");
    let text = std::fs::read_to_string(&manifest).expect("manifest");
    assert!(text.contains("\"rt085_tr11.csv\""), "{text}");
    std::fs::write(&manifest, text.replace("\"rt085_tr11.csv\"", "\"../../s2/fig13/rt060_tr12.csv\"")).expect("write");
    let outside = refused(&["merge", &out, &dir("s1"), &dir("s2"), &dir("s3")]);
    assert!(outside.contains("rt060_tr12.csv` is missing or not as"), "{outside}");
    std::fs::write(&manifest, text).expect("write");

    // A shard's file that is gone, or not as written.
    std::fs::remove_file(tmp.path().join("s2/fig13/summary.csv")).expect("remove");
    let gone = refused(&["merge", &out, &dir("s1"), &dir("s2"), &dir("s3")]);
    assert!(gone.contains("summary.csv` is missing or not as"), "{gone}");
    std::fs::write(tmp.path().join("s3/fig13/shard.json"), "{}").expect("write");
    let garbled = refused(&["merge", &out, &dir("s1"), &dir("s3")]);
    assert!(garbled.contains("is not a shard manifest"), "{garbled}");
    assert!(!Path::new(&out).exists(), "a refused merge wrote {:?}", tree(Path::new(&out)));
}

#[test]
fn a_shard_number_outside_one_to_n_is_a_usage_error() {
    for bad in ["0/3", "4/3", "1/0", "two/3", "3"] {
        for command in ["run", "sweep", "tune"] {
            let o = freqstudy(&[command, "scenarios/hygov/fig13.study", "--shard", bad, "-o", "/nonexistent"]);
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert!(!o.status.success(), "{command} --shard {bad} accepted");
            assert!(stderr.contains("--shard") && stderr.contains(bad), "{command} --shard {bad}: {stderr}");
        }
    }
}

#[test]
fn test_runs_its_slice_of_the_scenario_files() {
    let counted = |out: &str| {
        let last = out.lines().last().unwrap_or_default().to_string();
        last.split(' ').next().and_then(|n| n.parse::<usize>().ok()).unwrap_or(usize::MAX)
    };
    let test = |shard: &[&str]| ok(&[&["test", "scenarios/hygov", "--golden", "tests/golden/hygov"], shard].concat());
    let whole = test(&[]);
    let parts: Vec<String> = (1..=2).map(|i| test(&["--shard", &format!("{i}/2")])).collect();
    assert_eq!(counted(&parts[0]) + counted(&parts[1]), counted(&whole), "{parts:?} vs {whole}");
    assert!(counted(&parts[0]) > 0 && counted(&parts[1]) > 0);
}
