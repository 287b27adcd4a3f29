//! Snapshot export as VTK XML PolyData (`.vtp`, ASCII), which ParaView and VisIt open:
//! points = monomer centres (cm), point data `radius_cm` and `id`, contacts as lines.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use jkr_contact::io::write_atomically;

use crate::error::Result;
use crate::format::Aggregate;

/// One point-data array of a [`polydata_string`] document (one value or vector per point).
#[derive(Debug, Clone, Copy)]
pub enum PointArray<'a> {
    /// `Float64` scalars, written with `{:e}` (shortest round-trip form).
    F64(&'a str, &'a [f64]),
    /// `Float64` 3-vectors.
    Vec3(&'a str, &'a [DVec3]),
    /// `Int64` scalars.
    I64(&'a str, &'a [i64]),
}

impl PointArray<'_> {
    fn len(&self) -> usize {
        match self {
            Self::F64(_, v) => v.len(),
            Self::Vec3(_, v) => v.len(),
            Self::I64(_, v) => v.len(),
        }
    }
}

/// Renders a VTK XML PolyData document (ASCII): `points_cm` as points, one vertex cell per
/// point (so the points render without a Glyph filter), `arrays` as point data with `scalars`
/// the active one, and `lines` as two-point line cells. The one `.vtp` writer of the
/// workspace (aggregates here, collision movie frames in collision-sim; `docs/formats.md`).
///
/// # Panics
/// When an array's length differs from the point count or a line names a missing point (a
/// programming error: callers build both from the same state).
pub fn polydata_string(
    points_cm: &[DVec3],
    arrays: &[PointArray<'_>],
    scalars: Option<&str>,
    lines: &[(usize, usize)],
) -> String {
    let n = points_cm.len();
    assert!(
        arrays.iter().all(|a| a.len() == n),
        "point array length != point count"
    );
    assert!(
        lines.iter().all(|&(i, j)| i < n && j < n),
        "line names a missing point"
    );
    let mut s = String::with_capacity(80 * n * (1 + arrays.len()) + 40 * lines.len() + 1024);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    s.push_str("  <PolyData>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">",
        lines.len()
    );
    match scalars {
        Some(name) => {
            let _ = writeln!(s, "      <PointData Scalars=\"{name}\">");
        }
        None => s.push_str("      <PointData>\n"),
    }
    for a in arrays {
        match a {
            PointArray::F64(name, v) => {
                let _ = writeln!(
                    s,
                    "        <DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
                );
                for x in *v {
                    let _ = writeln!(s, "          {x:e}");
                }
            }
            PointArray::Vec3(name, v) => {
                let _ = writeln!(s, "        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">");
                for x in *v {
                    let _ = writeln!(s, "          {:e} {:e} {:e}", x.x, x.y, x.z);
                }
            }
            PointArray::I64(name, v) => {
                let _ = writeln!(
                    s,
                    "        <DataArray type=\"Int64\" Name=\"{name}\" format=\"ascii\">"
                );
                for x in *v {
                    let _ = writeln!(s, "          {x}");
                }
            }
        }
        s.push_str("        </DataArray>\n");
    }
    s.push_str("      </PointData>\n");
    s.push_str("      <Points>\n");
    s.push_str("        <DataArray type=\"Float64\" Name=\"position_cm\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for x in points_cm {
        let _ = writeln!(s, "          {:e} {:e} {:e}", x.x, x.y, x.z);
    }
    s.push_str("        </DataArray>\n");
    s.push_str("      </Points>\n");
    write_cells(&mut s, "Verts", (0..n).map(|k| vec![k]));
    write_cells(&mut s, "Lines", lines.iter().map(|&(i, j)| vec![i, j]));
    s.push_str("    </Piece>\n");
    s.push_str("  </PolyData>\n");
    s.push_str("</VTKFile>\n");
    s
}

/// Renders the `.vtp` document of an aggregate: point data `radius_cm`, `id`,
/// `velocity_cm_s`. Contacts that cross the periodic boundary (non-zero shift) are left out,
/// since a line between the two wrapped centres would span the box.
pub fn vtp_string(agg: &Aggregate, with_contacts: bool) -> String {
    let n = agg.monomers();
    let lines: Vec<(usize, usize)> = if with_contacts {
        agg.state
            .contacts
            .iter()
            .filter(|c| c.shift == [0, 0, 0])
            .map(|c| (c.i, c.j))
            .collect()
    } else {
        Vec::new()
    };
    let radius = vec![agg.material.r0_cm; n];
    let ids: Vec<i64> = (0..n as i64).collect();
    polydata_string(
        &agg.state.positions_cm,
        &[
            PointArray::F64("radius_cm", &radius),
            PointArray::I64("id", &ids),
            PointArray::Vec3("velocity_cm_s", &agg.state.velocities_cm_s),
        ],
        Some("radius_cm"),
        &lines,
    )
}

fn write_cells(s: &mut String, tag: &str, cells: impl Iterator<Item = Vec<usize>>) {
    let mut conn = String::new();
    let mut offs = String::new();
    let mut offset = 0usize;
    for cell in cells {
        conn.push_str("          ");
        for (k, p) in cell.iter().enumerate() {
            if k > 0 {
                conn.push(' ');
            }
            let _ = write!(conn, "{p}");
        }
        conn.push('\n');
        offset += cell.len();
        let _ = writeln!(offs, "          {offset}");
    }
    let _ = writeln!(s, "      <{tag}>");
    let _ = writeln!(
        s,
        "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n{conn}        </DataArray>"
    );
    let _ = writeln!(
        s,
        "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n{offs}        </DataArray>"
    );
    let _ = writeln!(s, "      </{tag}>");
}

/// Writes the `.vtp` file atomically.
pub fn write_vtp(agg: &Aggregate, path: &Path, with_contacts: bool) -> Result<()> {
    write_atomically(path, vtp_string(agg, with_contacts).as_bytes()).map_err(Into::into)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bcca::bcca;
    use jkr_contact::Material;

    #[test]
    fn counts_and_structure() {
        let agg = bcca(8, 1, &Material::ice()).unwrap();
        let s = vtp_string(&agg, true);
        assert!(s.contains("NumberOfPoints=\"8\"") && s.contains("NumberOfLines=\"7\""));
        assert_eq!(
            s.matches("<DataArray").count(),
            s.matches("</DataArray>").count()
        );
        assert!(s.ends_with("</VTKFile>\n"));
    }

    /// Whether the external tools must be present: under CI (`CI` set and not "false" or
    /// "0") or with `PEBBLE_REQUIRE_TOOLS=1` a missing tool fails the test instead of
    /// skipping it.
    fn tools_required() -> bool {
        let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0");
        ci || std::env::var("PEBBLE_REQUIRE_TOOLS").is_ok_and(|v| v == "1")
    }

    /// Reads the file back with PyPI's `vtk` (python3 with `pip install vtk`): proves that
    /// VTK 9, hence ParaView and VisIt, opens it. Skips where vtk is missing, except under CI
    /// or `PEBBLE_REQUIRE_TOOLS=1` ([`tools_required`]), where it fails.
    #[test]
    fn vtk_python_reads_it_back_if_available() {
        let probe = std::process::Command::new("python3")
            .args(["-c", "import vtk"])
            .output();
        if !probe.is_ok_and(|o| o.status.success()) {
            assert!(
                !tools_required(),
                "python3 with the vtk module is required under CI or PEBBLE_REQUIRE_TOOLS=1: \
                 install it with `pip install vtk`"
            );
            eprintln!("skipped: python3 with the vtk module is not available (pip install vtk)");
            return;
        }
        let agg = bcca(32, 4, &Material::ice()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.vtp");
        write_vtp(&agg, &p, true).unwrap();
        let script = format!(
            "import vtk\nr = vtk.vtkXMLPolyDataReader()\nr.SetFileName({:?})\nr.Update()\n\
             o = r.GetOutput()\n\
             print(o.GetNumberOfPoints(), o.GetNumberOfLines(), o.GetPointData().GetArray('radius_cm').GetValue(0))",
            p.display().to_string()
        );
        let out = std::process::Command::new("python3")
            .args(["-c", &script])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let fields: Vec<&str> = text.split_whitespace().collect();
        assert_eq!(fields[0], "32");
        assert_eq!(fields[1], "31");
        assert_eq!(fields[2].parse::<f64>().unwrap(), 1e-5);
    }
}
