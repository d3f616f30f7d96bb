"""pvpython script (not a test module): open a ``femhotspot piston`` series in ParaView.

Usage: ``pvpython pv_check_piston.py FOLDER`` prints one JSON line: the timesteps of
``piston_series.pvd`` and the point count and phi range of its last frame.
"""

import json
import sys

from paraview import servermanager as sm
from paraview.simple import PVDReader


def main(folder):
    s = PVDReader(FileName=f"{folder}/piston_series.pvd")
    times = list(s.TimestepValues)
    s.UpdatePipeline(times[-1])
    d = sm.Fetch(s)
    phi = s.PointData["phi"].GetRange()
    print(json.dumps({"n": len(times), "t1": times[-1], "points": d.GetNumberOfPoints(),
                      "phi": list(phi)}))


if __name__ == "__main__":
    main(sys.argv[1])
