"""Studies built on the solvers: many runs, fits and comparisons.

:mod:`.sweep` (parameter sweeps on process pools or Dask, resumable), :mod:`.threshold`
(the ignition threshold piston speed, by bisection over steady waves),
:mod:`.compare` (finite elements against finite differences), :mod:`.quasistatic`
(the thesis' Chapter 2 quasi-static compaction relations and Table 2.1) and
:mod:`.calibrate` (parameters fitted to a user's measurements, with error bars).

The package itself imports nothing, so that each module loads only what it needs.
"""
