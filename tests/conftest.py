import os

import matplotlib

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")

#: What the two test processes start with, in this order (pyproject.toml's addopts keep
#: xdist from re-sorting its work by the number of tests): the first entries go one to
#: each process, and the next ones to whichever frees first.  Why: a cold suite spends
#: 2-3 min compiling numba kernels, and two processes that start on the same kernels
#: compile them twice, in parallel, each before the other has written numba's disk
#: cache.  So one process starts with the steady kernels (the bulk ODEs' integrator,
#: the grain marches: test_grain_kernel), the other with the piston's and the gas's
#: (test_kernel, test_gas_kernel), and the runs that need both (prompt_runs, and the
#: CLI's run of test_output in a subprocess) come after, when they load from the cache.
#: Measured cold on 2 cores (2026-12-25): the two processes compiled for 135 s in all
#: instead of 189 s (the bulk integrator, the reacting march and the piston's step had
#: been compiled twice), the CLI run's test took 6 s instead of 58 s, prompt_runs 24 s
#: instead of 62-92 s, the suite 534 s instead of 577 s.  The longest units lead, so
#: that no long one is left for the end with one process idle.  Only the order moves:
#: every test still runs once, and a test that needed another's order would be a bug.
FIRST = ("group:test_grain_kernel", "tests/test_kernel.py", "tests/test_gas_kernel.py",
         "group:prompt_runs", "group:test_output", "tests/test_calibrate_piston.py")


def _rank(item) -> int:
    mark = item.get_closest_marker("xdist_group")
    keys = [item.nodeid.split("::")[0]]
    if mark is not None:
        keys.insert(0, "group:" + str(mark.args[0] if mark.args else
                                      mark.kwargs.get("name", "")))
    return min((FIRST.index(k) for k in keys if k in FIRST), default=len(FIRST))


def pytest_collection_modifyitems(config, items):
    items.sort(key=_rank)       # stable: the collection's order within each rank
