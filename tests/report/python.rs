//! `results.csv` and `results.jsonl` as they are, read by pandas (pinned in
//! `scripts/install_pytools.sh`, which `python()` runs): the same rows and columns, the
//! numbers the same `f64`s.

use super::common::*;
use super::complete::reported;

const READ: &str = r#"
import sys, json
out = sys.argv[1]
import pandas as pd
reader = "pandas " + pd.__version__
df = pd.read_csv(out + "/results.csv")
dj = pd.read_json(out + "/results.jsonl", lines=True)
rows, cols = df.shape
assert list(df.columns) == list(dj.columns), "csv and jsonl columns differ"
assert df["total_energy"].dtype.kind == "f" and df["solver_median_ns"].dtype.kind in "if"
energy = [float(x) for x in df["total_energy"]]
assert energy == [float(x) for x in dj["total_energy"]]
points = list(df["point"])
print(json.dumps({"reader": reader, "rows": rows, "cols": cols, "energy": energy, "points": points}))
"#;

#[test]
fn python_reads_the_results_as_they_are() {
    let out = reported();
    let py = python();
    let o = std::process::Command::new(py).arg("-c").arg(READ).arg(out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    eprintln!("results read by {}", v["reader"]);
    let (head, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(v["rows"], rows.len());
    assert_eq!(v["cols"], head.len());
    for (k, r) in rows.iter().enumerate() {
        let id = &r[0];
        assert_eq!(v["points"][k], id.as_str());
        assert_eq!(v["energy"][k].as_f64().unwrap(), summary(study(), id)["total"]["energy"].as_f64().unwrap(), "{id}: the same f64");
    }
}
