"""The thesis's experiments, runnable (docs/reproduction.md): `./asv experiment NAME`, or from Python
`asvctl.experiment.turning(...)`.

  runner.py        one asv_sim --metrics process per run, in parallel, the result cache, the progress bar
  cluster.py       the same runs on a Dask distributed cluster (--cluster ADDRESS), engine versions checked
  turning.py       the FTL turning envelope: grid, cells, bisection, tightest radii, failure summary
  envelope_dt.py   the envelope at dt 0.02, 0.01, 0.005 s: speed limit and heading limit apart
  wave_grid.py     the wave gait over a grid of commands for both period laws
  footholds.py     probes per metre in both gaits over the terrain courses (docs/terrain.md)
  model.py         the envelope model of docs/reproduction.md (no constant fitted to sweep results)
  recursion.py     its cycle-to-cycle foothold recursion in the plane (the listing's rules; no engine run)
  report.py        CSV, plots (matplotlib), report.md, stills rendered by the display
  experiments.py   the experiments as functions: turning(), envelope_dt(), wave_grid(), footholds() (what the command and the API call)
"""
