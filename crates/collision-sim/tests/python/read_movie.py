"""Reads a collision movie back with VTK's own readers (PyPI `vtk`), as ParaView does.

Usage: python3 read_movie.py RUN_DIR
Prints one JSON object: the frame count and timesteps of movie/collision.pvd and, per frame,
the point and line counts and the sums of the integer point-data arrays. Exit status 3 when
the `vtk` module is missing (the Rust test decides whether that skips or fails).
"""

import json
import os
import sys
import xml.etree.ElementTree as ET

try:
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
except ImportError as e:  # the caller maps this to skip (local) or failure (CI)
    print(f"missing python module: {e}", file=sys.stderr)
    sys.exit(3)


def main(run_dir):
    movie = os.path.join(run_dir, "movie")
    pvd = ET.parse(os.path.join(movie, "collision.pvd")).getroot()
    assert pvd.get("type") == "Collection", pvd.get("type")
    datasets = pvd.find("Collection").findall("DataSet")
    frames = []
    for ds in datasets:
        r = vtkXMLPolyDataReader()
        r.SetFileName(os.path.join(movie, ds.get("file")))
        r.Update()
        if r.GetErrorCode() != 0:
            raise SystemExit(f"{ds.get('file')}: VTK error code {r.GetErrorCode()}")
        o = r.GetOutput()
        pd = o.GetPointData()
        vel = vtk_to_numpy(pd.GetArray("velocity_cm_s"))
        lines = vtk_to_numpy(o.GetLines().GetConnectivityArray()).reshape(-1, 2)
        pebble = vtk_to_numpy(pd.GetArray("pebble"))
        frames.append(
            {
                "points": o.GetNumberOfPoints(),
                "verts": o.GetNumberOfVerts(),
                "lines": o.GetNumberOfLines(),
                "velocity_components": vel.shape[1],
                "pebble_b": int(pebble.sum()),
                "coordination_sum": int(vtk_to_numpy(pd.GetArray("coordination")).sum()),
                "contact_point_flags": int(vtk_to_numpy(pd.GetArray("is_contact_point")).sum()),
                "lines_cross_pebbles": bool(all(pebble[i] != pebble[j] for i, j in lines)),
                "ids_in_order": bool((vtk_to_numpy(pd.GetArray("id")) == range(len(pebble))).all()),
            }
        )
    json.dump(
        {"timesteps_s": [float(ds.get("timestep")) for ds in datasets], "frames": frames},
        sys.stdout,
    )


if __name__ == "__main__":
    main(sys.argv[1])
