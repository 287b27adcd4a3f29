//! Are two sweep folders' results equal? Every file of `results/` and every point's files,
//! byte for byte, except the fields that measure the machine rather than the physics (wall
//! times, speeds: JSON keys and CSV columns whose name contains `wall` or ends in `_per_s`)
//! and the checksum files (which hash those). The folders' own paths (e.g. the pebble file a
//! point's summary names) are replaced by `OUT` first.

use std::path::Path;

use serde_json::Value;

use super::log::CheckError;

/// Whether a JSON key or CSV column measures the machine.
fn is_timing(name: &str) -> bool {
    name.contains("wall") || name.ends_with("_per_s")
}

fn strip_json(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|k, _| !is_timing(k));
            m.values_mut().for_each(strip_json);
        }
        Value::Array(a) => a.iter_mut().for_each(strip_json),
        _ => {}
    }
}

/// The CSV without its timing columns (plain comma split: the sweep's CSVs quote nothing).
fn strip_csv(text: &str) -> String {
    let mut lines = text.lines();
    let Some(head) = lines.next() else {
        return String::new();
    };
    let keep: Vec<bool> = head.split(',').map(|c| !is_timing(c)).collect();
    let pick = |l: &str| {
        l.split(',')
            .zip(keep.iter().chain(std::iter::repeat(&true)))
            .filter(|(_, k)| **k)
            .map(|(f, _)| f)
            .collect::<Vec<_>>()
            .join(",")
    };
    std::iter::once(head)
        .chain(lines)
        .map(pick)
        .collect::<Vec<_>>()
        .join("\n")
}

/// Compares one file of `a` (under sweep folder `ra`) with the same file of `b` (under `rb`).
fn same_file(a: &Path, ra: &Path, b: &Path, rb: &Path) -> Result<bool, CheckError> {
    let read = |p: &Path, root: &Path| {
        let bytes = std::fs::read(p)
            .map_err(|e| CheckError::Step(format!("reading {}: {e}", p.display())))?;
        Ok::<_, CheckError>(match String::from_utf8(bytes) {
            Ok(t) => t.replace(&root.display().to_string(), "OUT").into_bytes(),
            Err(e) => e.into_bytes(),
        })
    };
    let (x, y) = (read(a, ra)?, read(b, rb)?);
    let ext = a.extension().and_then(|e| e.to_str()).unwrap_or("");
    Ok(match ext {
        "json" => {
            let parse = |bytes: &[u8], p: &Path| {
                serde_json::from_slice::<Value>(bytes)
                    .map_err(|e| CheckError::Step(format!("{}: {e}", p.display())))
            };
            let (mut u, mut v) = (parse(&x, a)?, parse(&y, b)?);
            strip_json(&mut u);
            strip_json(&mut v);
            u == v
        }
        "csv" => strip_csv(&String::from_utf8_lossy(&x)) == strip_csv(&String::from_utf8_lossy(&y)),
        _ => x == y,
    })
}

/// Compares the results and points of sweep folders `local` and `cluster`; returns how many
/// files agree, or an error naming the first that differs or is missing.
pub(crate) fn same_results(local: &Path, cluster: &Path) -> Result<usize, CheckError> {
    let mut files = Vec::new();
    let list = |dir: &Path| -> Result<Vec<std::path::PathBuf>, CheckError> {
        let mut v: Vec<_> = std::fs::read_dir(dir)
            .map_err(|e| CheckError::Step(format!("reading {}: {e}", dir.display())))?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .collect();
        v.sort();
        Ok(v)
    };
    for f in list(&local.join("results"))? {
        files.push(f);
    }
    for point in list(&local.join("points"))? {
        if point.is_dir() {
            files.extend(list(&point)?.into_iter().filter(|f| f.is_file()));
        }
    }
    let mut n = 0;
    for f in files {
        let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name == "checksums.json" || name.ends_with(".svg") || name == "strip.png" {
            // Checksums hash the timing fields; the SVG figure is drawn from the same files;
            // the preview strip keeps its panels in memory, so a task resumed from a
            // checkpoint (the requeued one) draws them from the resume on: a preview, not a
            // result.
            continue;
        }
        let rel = f.strip_prefix(local).unwrap_or(&f);
        let other = cluster.join(rel);
        if !other.is_file() {
            return Err(CheckError::Step(format!(
                "{} is missing from the cluster run",
                other.display()
            )));
        }
        if !same_file(&f, local, &other, cluster)? {
            return Err(CheckError::Step(format!(
                "{} differs between the local and the cluster run ({} against {})",
                rel.display(),
                f.display(),
                other.display()
            )));
        }
        n += 1;
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Only the timing column goes; the physics columns stay, in order.
    #[test]
    fn csv_loses_its_timing_columns_only() {
        let t = "id,steps,wall_s\na,10,0.5\nb,20,0.7\n";
        assert_eq!(strip_csv(t), "id,steps\na,10\nb,20");
    }

    #[test]
    fn json_loses_timing_keys_at_any_depth() {
        let mut v: Value =
            serde_json::from_str(r#"{"a":1,"wall_s":2,"p":[{"monomer_steps_per_s":3,"n_con":4}]}"#)
                .unwrap();
        strip_json(&mut v);
        assert_eq!(v, serde_json::json!({"a":1,"p":[{"n_con":4}]}));
    }
}
