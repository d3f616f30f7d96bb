"""pvpython script (not a test module): open a ``femhotspot piston`` series in ParaView.

Usage: ``pvpython pv_check_piston.py FOLDER`` prints one JSON line: the timesteps of
``piston_series.pvd`` and the point count and phi range of its last frame; and, where
the folder has ``piston.nc``, what ParaView's NetCDF (CF) reader makes of it with the
dimensions (t, m): the point arrays and the image's extent (cells by snapshots).
"""

import json
import os
import sys

from paraview import servermanager as sm
from paraview.simple import NetCDFReader, PVDReader


def main(folder):
    s = PVDReader(FileName=f"{folder}/piston_series.pvd")
    times = list(s.TimestepValues)
    s.UpdatePipeline(times[-1])
    d = sm.Fetch(s)
    phi = s.PointData["phi"].GetRange()
    out = {"n": len(times), "t1": times[-1], "points": d.GetNumberOfPoints(),
           "phi": list(phi)}
    nc = f"{folder}/piston.nc"
    if os.path.exists(nc):
        r = NetCDFReader(FileName=[nc])
        r.Dimensions = "(t, m)"
        r.SphericalCoordinates = 0
        r.UpdatePipeline()
        img = sm.Fetch(r)
        pd = img.GetPointData()
        out["nc_arrays"] = sorted(pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays()))
        out["nc_dims"] = list(img.GetDimensions())[:2]
        out["nc_phi"] = list(pd.GetArray("phi").GetRange()) if pd.GetArray("phi") else None
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
