"""Benchmark sensitivity studies (issue 20 items 2 and 4): not a test.

A Sobol study of the coupled reacting steady wave (Henson, FE P1 nr 50, 300 m/s) over
sigma0 and muc: n (d + 2) runs for the base sample n; target for ~1000 runs (n = 256):
< 10 min on 2 cores, and the wall time of 1 against 2 workers (near 1/workers).  Runs
are sweep cases kept in memory (no folder), so the study's memory is its rows.

Run:  python benchmarks/bench_sensitivity.py [--n 256] [--workers 1,2] [--dask]

``--dask`` runs each worker count on a local Dask cluster (one single-threaded worker
process each, the scheduler on loopback) through the client's executor: the code path
of ``femhotspot sensitivity --scheduler tcp://...`` on a remote cluster.
"""

from __future__ import annotations

import argparse
import time

from femhotspot.config import load_config
from femhotspot.studies.sensitivity import sensitivity


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--workers", default="2")
    ap.add_argument("--dask", action="store_true", help="a local Dask cluster per count")
    args = ap.parse_args()
    base = load_config(None, ["wave.up=300.0", "hotspot.nr=50", "kinetics.preset=henson"])
    dists = {"compaction.sigma0": ("uniform", 3e6, 8e6),
             "compaction.muc": ("lognormal", 100.0, 0.3)}
    for w in (int(x) for x in args.workers.split(",")):
        cluster = client = None
        executor = w if w > 1 else None
        if args.dask:
            from dask.distributed import Client, LocalCluster

            cluster = LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None)
            client = Client(cluster)
            executor = client.get_executor()
        t = time.perf_counter()
        try:
            r = sensitivity(base, dists, "T_peak,ignited", n=args.n, executor=executor)
        finally:
            dt = time.perf_counter() - t
            if client is not None:
                client.close()
                cluster.close()
        runs = r.X.shape[0]
        st = r.indices["T_peak"]["ST"]
        where = "Dask worker(s)" if args.dask else "worker(s)"
        print(f"Sobol, {runs} reacting coupled waves (nr 50), {w} {where}: {dt:.1f} s "
              f"({dt / runs:.3f} s a run); ST(T_peak): "
              + ", ".join(f"{k} {v:.3f}" for k, v in st.items())
              + f"; target 600 s for ~1000 runs: {'met' if dt * 1000 / runs < 600 else 'NOT met'}")


if __name__ == "__main__":
    main()
