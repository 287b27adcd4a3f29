//! Per-run output folder: summary.json, connections.csv, contact_points.csv, fig3.svg,
//! strip.png and optional VTK snapshots (`snapshot_*.vtp` + `snapshots.pvd`); the movie's
//! frames (`movie/`) are written during the run (`movie.rs`).
//!
//! Everything is written into a hidden staging folder next to the target first. A new folder is
//! then renamed into place as a whole; in an existing folder (which may hold other files, e.g.
//! a sweep point's) only this crate's files are replaced, each by a rename, `summary.json` last.
//! `summary.json` marks a finished run: such a folder is left alone unless `force` is set.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::error::{CollisionError, Result};
use crate::measure::Label;
use crate::plot::fig3_svg;
use crate::run::CollisionOutput;

/// Name of the file that marks a finished run.
pub const SUMMARY_FILE: &str = "summary.json";
/// The PNG preview strip (`strip.rs`), written with the Fig. 3 SVG.
pub const STRIP_FILE: &str = "strip.png";

/// What to write and whether to overwrite a finished run.
#[derive(Debug, Clone)]
pub struct OutputOptions {
    /// Replace a folder that already holds a finished run.
    pub force: bool,
    /// Write the VTK snapshots (needs `CollisionParams::snapshots`).
    pub vtk: bool,
    /// Write the Fig. 3 SVG and the PNG preview strip.
    pub figure: bool,
}

impl Default for OutputOptions {
    fn default() -> Self {
        Self {
            force: false,
            vtk: true,
            figure: true,
        }
    }
}

/// The summary.json path of `dir` when `dir` holds a finished run.
pub fn finished_run(dir: &Path) -> Option<PathBuf> {
    let p = dir.join(SUMMARY_FILE);
    p.is_file().then_some(p)
}

/// Writes every output of `out` into `dir` (created with its parents), all or nothing.
pub fn write_outputs(out: &CollisionOutput, dir: &Path, opts: &OutputOptions) -> Result<()> {
    if finished_run(dir).is_some() && !opts.force {
        return Err(CollisionError::Finished(dir.to_path_buf()));
    }
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&parent).map_err(|e| CollisionError::io(&parent, e))?;
    let staging = tempfile::Builder::new()
        .prefix(".collision-sim-staging-")
        .tempdir_in(&parent)
        .map_err(|e| CollisionError::io(&parent, e))?;
    let st = staging.path();
    let write = |name: &str, bytes: &[u8]| {
        let p = st.join(name);
        std::fs::write(&p, bytes).map_err(|e| CollisionError::io(dir.join(name), e))
    };

    // connections.csv (paper Fig. 5 time series)
    write("connections.csv", &csv_bytes(&out.connections, dir)?)?;
    // contact_points.csv: the final contact points.
    let mut cp = String::from("i,j,x_cm,y_cm,z_cm\n");
    for c in &out.contact_points {
        let p = c.position_cm;
        let _ = writeln!(cp, "{},{},{:e},{:e},{:e}", c.i, c.j, p.x, p.y, p.z);
    }
    write("contact_points.csv", cp.as_bytes())?;
    // fig3.svg
    if opts.figure {
        let m = &out.result.measurements;
        let title = format!(
            "{} v0 = {} cm/s, N_p = {}, {}",
            out.result.inputs.material.name,
            out.result.inputs.params.v0_cm_s,
            out.result.inputs.monomers_per_pebble[0],
            out.result.outcome
        );
        let svg = fig3_svg(
            &out.final_positions_cm,
            &out.contact_points,
            m.r_p_cm,
            m.a_cm,
            &title,
        )
        .map_err(|reason| CollisionError::Plot {
            path: dir.join("fig3.svg"),
            reason,
        })?;
        write("fig3.svg", svg.as_bytes())?;
        let png = crate::strip::strip_png(&out.recording.strip, &title).map_err(|reason| {
            CollisionError::Plot {
                path: dir.join(STRIP_FILE),
                reason,
            }
        })?;
        write(STRIP_FILE, &png)?;
    }
    // VTK snapshots
    if opts.vtk {
        let dt = out.result.inputs.dt_s;
        let mut pvd = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
        );
        let s = &out.snapshots;
        let mut any = false;
        for (name, snap) in [
            ("first", &s.first),
            ("max_compression", &s.max_compression),
            ("last", &s.last),
        ] {
            if let Some((step, pos)) = snap {
                let file = format!("snapshot_{name}.vtp");
                let r0 = out.result.inputs.material.r0_cm;
                write(&file, vtp(pos, &out.labels, r0).as_bytes())?;
                let _ = writeln!(
                    pvd,
                    "<DataSet timestep=\"{:e}\" part=\"0\" file=\"{file}\"/>",
                    *step as f64 * dt
                );
                any = true;
            }
        }
        pvd.push_str("</Collection>\n</VTKFile>\n");
        if any {
            write("snapshots.pvd", pvd.as_bytes())?;
        }
    }
    // summary.json last: it marks the run as finished.
    let mut summary =
        serde_json::to_vec_pretty(&out.result).map_err(|e| CollisionError::io(dir, e.into()))?;
    summary.push(b'\n');
    write(SUMMARY_FILE, &summary)?;

    if !dir.exists() {
        // A new folder: rename the whole staging folder into place (atomic).
        let staged = staging.keep();
        if let Err(e) = std::fs::rename(&staged, dir) {
            let _ = std::fs::remove_dir_all(&staged);
            return Err(CollisionError::io(dir, e));
        }
        return Ok(());
    }
    // An existing folder (possibly holding other tools' files, e.g. a sweep point): replace
    // only this crate's files, each by an atomic rename, with summary.json removed first and
    // renamed in last, so the folder never looks finished with a mix of old and new files.
    let remove_if_there = |name: &str| match std::fs::remove_file(dir.join(name)) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(CollisionError::io(dir.join(name), e)),
    };
    remove_if_there(SUMMARY_FILE)?;
    if out.recording.movie_frames.is_empty() {
        // An earlier run's movie would not belong to this summary.
        crate::movie::remove_movie_files(&dir.join(crate::movie::MOVIE_DIR))?;
    }
    let staged: Vec<String> = std::fs::read_dir(st)
        .map_err(|e| CollisionError::io(st, e))?
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .collect();
    for name in OUR_FILES {
        if !staged.iter().any(|s| s == name) {
            remove_if_there(name)?;
        }
    }
    for name in staged.iter().filter(|n| *n != SUMMARY_FILE) {
        std::fs::rename(st.join(name), dir.join(name))
            .map_err(|e| CollisionError::io(dir.join(name), e))?;
    }
    std::fs::rename(st.join(SUMMARY_FILE), dir.join(SUMMARY_FILE))
        .map_err(|e| CollisionError::io(dir.join(SUMMARY_FILE), e))?;
    Ok(())
}

/// Every file this crate may write into a run folder.
const OUR_FILES: [&str; 9] = [
    SUMMARY_FILE,
    "connections.csv",
    "contact_points.csv",
    "fig3.svg",
    STRIP_FILE,
    "snapshot_first.vtp",
    "snapshot_max_compression.vtp",
    "snapshot_last.vtp",
    "snapshots.pvd",
];

fn csv_bytes<T: serde::Serialize>(rows: &[T], dir: &Path) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)
            .map_err(|e| CollisionError::io(dir.join("connections.csv"), e.into()))?;
    }
    w.into_inner()
        .map_err(|e| CollisionError::io(dir.join("connections.csv"), e.into_error()))
}

/// A VTK XML PolyData document (ASCII) with one vertex per monomer, its pebble label and radius.
pub fn vtp(positions_cm: &[DVec3], labels: &[Label], r0_cm: f64) -> String {
    let n = positions_cm.len();
    let mut s = String::with_capacity(64 * n + 512);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    let _ = writeln!(
        s,
        "<PolyData>\n<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    s.push_str("<PointData Scalars=\"pebble\">\n");
    s.push_str("<DataArray type=\"Int32\" Name=\"pebble\" format=\"ascii\">\n");
    for l in labels {
        let _ = write!(s, "{l} ");
    }
    s.push_str(
        "\n</DataArray>\n<DataArray type=\"Float64\" Name=\"radius_cm\" format=\"ascii\">\n",
    );
    for _ in 0..n {
        let _ = write!(s, "{r0_cm:e} ");
    }
    s.push_str("\n</DataArray>\n</PointData>\n");
    s.push_str(
        "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
    );
    for p in positions_cm {
        let _ = writeln!(s, "{:e} {:e} {:e}", p.x, p.y, p.z);
    }
    s.push_str("</DataArray>\n</Points>\n<Verts>\n");
    s.push_str("<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n");
    for k in 0..n {
        let _ = write!(s, "{k} ");
    }
    s.push_str("\n</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n");
    for k in 1..=n {
        let _ = write!(s, "{k} ");
    }
    s.push_str("\n</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::tests::FreeFlight;
    use crate::run::{CollisionParams, CollisionRun};
    use crate::scene::tests::compact_pebble;
    use crate::stopping::StopRule;

    fn output() -> CollisionOutput {
        let p = compact_pebble(30, 8);
        let mut params = CollisionParams::new(1000.0);
        params.stop = StopRule {
            check_every_tc: 1.0,
            separation_window_tc: 5.0,
            ..StopRule::default()
        };
        params.snapshots = true;
        let run = CollisionRun::new(&p, params).unwrap();
        let ff = FreeFlight::new(run.scene(), run.dt_s());
        run.run_with(ff, |_| {}, std::time::Instant::now()).unwrap()
    }

    #[test]
    fn writes_all_files_then_skips_or_forces() {
        let out = output();
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("runs").join("one");
        write_outputs(&out, &dir, &OutputOptions::default()).unwrap();
        for f in [
            "summary.json",
            "connections.csv",
            "contact_points.csv",
            "fig3.svg",
            "snapshot_first.vtp",
            "snapshot_max_compression.vtp",
            "snapshot_last.vtp",
            "snapshots.pvd",
        ] {
            assert!(dir.join(f).is_file(), "{f} missing");
        }
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
        for key in [
            "outcome",
            "a_cm",
            "r_p_cm",
            "a_over_rp",
            "n_con",
            "steps",
            "momentum_error",
            "energy_error",
            "wall_s",
            "code_version",
        ] {
            assert!(summary.get(key).is_some(), "summary lacks {key}");
        }
        let csv = std::fs::read_to_string(dir.join("connections.csv")).unwrap();
        assert!(csv.starts_with("step,time_s,n_connections,connections_rel,"));
        assert_eq!(csv.lines().count(), out.connections.len() + 1);
        // A finished run is not overwritten without force, and is left untouched.
        let before = std::fs::read(dir.join("summary.json")).unwrap();
        let e = write_outputs(&out, &dir, &OutputOptions::default()).unwrap_err();
        assert!(matches!(e, CollisionError::Finished(_)), "{e}");
        assert_eq!(std::fs::read(dir.join("summary.json")).unwrap(), before);
        // With force it is replaced, and no staging or old folders are left behind.
        let opts = OutputOptions {
            force: true,
            vtk: false,
            figure: false,
        };
        std::fs::write(dir.join("other-tool.txt"), b"keep me").unwrap();
        write_outputs(&out, &dir, &opts).unwrap();
        assert!(!dir.join("fig3.svg").exists() && dir.join("summary.json").is_file());
        assert!(!dir.join("snapshot_last.vtp").exists());
        assert_eq!(
            std::fs::read(dir.join("other-tool.txt")).unwrap(),
            b"keep me"
        );
        let names: Vec<String> = std::fs::read_dir(dir.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["one".to_string()]);
    }

    #[test]
    fn unwritable_target_leaves_nothing() {
        let out = output();
        let tmp = tempfile::tempdir().unwrap();
        let blocker = tmp.path().join("file");
        std::fs::write(&blocker, b"x").unwrap();
        let dir = blocker.join("run");
        assert!(write_outputs(&out, &dir, &OutputOptions::default()).is_err());
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
    }

    #[test]
    fn vtp_is_well_formed() {
        let s = vtp(&[DVec3::ZERO, DVec3::X], &[0, 1], 1e-5);
        assert!(
            s.contains("NumberOfPoints=\"2\"")
                && s.contains("<DataArray type=\"Int32\" Name=\"offsets\"")
        );
        assert!(s.trim_end().ends_with("</VTKFile>"));
    }
}
