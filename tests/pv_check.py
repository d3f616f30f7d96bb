"""pvpython script (not a test module): open femhotspot outputs with ParaView's readers.

Usage: ``pvpython pv_check.py FOLDER`` prints one JSON line with what ParaView read:
point and cell counts, cell type and the range of every point array of ``bulk.vtu`` and
``grain.vtu``, and the timesteps and last frame of ``grain_series.pvd``.
"""

import json
import sys

from paraview import servermanager as sm
from paraview.simple import PVDReader, XMLUnstructuredGridReader


def arrays(src):
    pd = src.PointData
    return {pd.GetArray(i).GetName(): list(pd.GetArray(i).GetRange()) for i in range(len(pd))}


def main(folder):
    out = {}
    for name in ("bulk", "grain"):
        r = XMLUnstructuredGridReader(FileName=[f"{folder}/{name}.vtu"])
        r.UpdatePipeline()
        d = sm.Fetch(r)
        out[name] = {"points": d.GetNumberOfPoints(), "cells": d.GetNumberOfCells(),
                     "celltype": d.GetCellType(0), "arrays": arrays(r)}
    s = PVDReader(FileName=f"{folder}/grain_series.pvd")
    times = list(s.TimestepValues)
    s.UpdatePipeline(times[-1])
    d = sm.Fetch(s)
    out["series"] = {"n": len(times), "t0": times[0], "t1": times[-1],
                     "points": d.GetNumberOfPoints(), "arrays": arrays(s)}
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
