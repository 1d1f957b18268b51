"""``rolltrack sweep``: every long study as a resumable job of independent cells on Dask.

A sweep file (TOML, `sweep.sweepfile`) names a registered study (`sweep.studies`), the grid of
its configuration values, seeds and limits per cell. `sweep.runner` runs the cells as Dask
tasks (a ``LocalCluster`` by default, or an existing scheduler) and `sweep.store` appends each
finished cell to ``OUT/results.csv`` as it arrives, so a re-run skips what is done and Ctrl-C
leaves a complete file; `sweep.report` prints the table and draws the study's plot.
"""
