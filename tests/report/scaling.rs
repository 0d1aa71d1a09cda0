//! `coload scaling` end to end on a tiny configuration: the four files, one CSV row per method
//! and N, the skipped rows with their reason, the table agreeing with the CSV, a PNG that is
//! one (signature and header), and bad options refused naming the option.

use std::path::Path;

use super::common::{coload, out_dir};

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn tiny_scaling_writes_every_file_and_row() {
    let dir = out_dir("scaling_tiny").join("out");
    let o = coload()
        .args(["scaling", "--out", dir.to_str().unwrap(), "--methods", "unconstrained,paper,dual", "--arms", "3,4,13"])
        .args(["--samples", "3", "--seed", "5"])
        .env("CI", "1")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // No progress bar off a terminal (and with CI set), nothing else on stderr either.
    assert_eq!(stderr(&o), "");
    for f in ["scaling.csv", "scaling.md", "scaling.png", "scaling.svg"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }

    let csv = std::fs::read_to_string(dir.join("scaling.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("method,arms,samples,median_ns,p99_ns,min_ns,not_optimal,skipped"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.splitn(8, ',').collect()).collect();
    assert_eq!(rows.len(), 3 * 3, "{csv}");
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let md = std::fs::read_to_string(dir.join("scaling.md")).unwrap();
    for m in ["unconstrained", "paper", "dual"] {
        for n in ["3", "4", "13"] {
            let r = rows.iter().find(|r| r[0] == m && r[1] == n).unwrap_or_else(|| panic!("no row {m} {n}: {csv}"));
            if m == "paper" && n == "13" {
                assert_eq!(&r[2..7], ["0", "", "", "", "0"]);
                assert!(r[7].contains("past paper_max_arms = 12"), "{}", r[7]);
                continue;
            }
            assert_eq!(r[2], "3");
            let [med, p99, min]: [u64; 3] = [r[3], r[4], r[5]].map(|x| x.parse().unwrap());
            assert!(0 < min && min <= med && med <= p99, "{m} {n}: {min} {med} {p99}");
            assert_eq!(r[6], "0", "{m} {n}: the generator's problems are feasible");
            // The Markdown table (file and stdout) shows the same figures in microseconds.
            let cell = format!("{:.1} ({:.1})", med as f64 / 1e3, p99 as f64 / 1e3);
            let line = md.lines().find(|l| l.starts_with(&format!("| {n} |"))).unwrap();
            assert!(line.contains(&cell), "{cell} not in {line}");
            assert!(stdout.contains(&cell), "{cell} not in {stdout}");
        }
    }
    assert!(md.contains("- `paper`, N = 13: paper visits up to 2^N subsets"), "{md}");
    assert!(md.contains("![Solver time against N](scaling.png)"));

    // A PNG: the signature, then the IHDR chunk with the figure's size, 1000 x 700.
    let png = std::fs::read(dir.join("scaling.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&png[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes(b.try_into().unwrap());
    assert_eq!((be(&png[16..20]), be(&png[20..24])), (1000, 700));
    assert!(png.len() > 20_000, "{} bytes: an empty figure?", png.len());
    assert_eq!(&png[png.len() - 8..png.len() - 4], b"IEND");
    let svg = std::fs::read_to_string(dir.join("scaling.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    for text in ["number of arms N (log scale)", "solve time per problem (us, log scale)", "unconstrained", "dual", "paper: 2^N subsets"] {
        assert!(svg.contains(text), "the SVG lacks {text:?}");
    }
}

fn refused(args: &[&str], dir: &Path) -> String {
    let o = coload().args(["scaling", "--out", dir.to_str().unwrap()]).args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(!dir.exists(), "{args:?}: files written on bad input");
    stderr(&o)
}

#[test]
fn bad_options_are_refused_naming_the_option() {
    let dir = out_dir("scaling_bad").join("out");
    let e = refused(&["--arms", "3,0"], &dir);
    assert!(e.contains("`--arms` holds 0") && e.contains("at least 1"), "{e}");
    let e = refused(&["--arms", "4,8,4"], &dir);
    assert!(e.contains("`--arms` lists 4 twice"), "{e}");
    let e = refused(&["--samples", "0"], &dir);
    assert!(e.contains("`--samples` is 0"), "{e}");
    let e = refused(&["--methods", "dual,equal,dual"], &dir);
    assert!(e.contains("`--methods` names `dual` twice"), "{e}");
    let e = refused(&["--methods", "dual,nope"], &dir);
    assert!(e.contains("unknown method `nope`") && e.contains("valid methods"), "{e}");
}
