"""./asv reliability (commands/reliability.py) in four parts (docs/fault_tolerance.md, docs/reliability.md):

matrix      the kinds, gaits and phases of the fault matrix and its scenarios
evaluation  the metrics of one run's LCM log and the goals it met
runner      the runs: in process (asv_sim), realtime (./asv up) and the hostile-input run
report      aggregates, the goal table and the Markdown report
"""
