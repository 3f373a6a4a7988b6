"""Studies built on the engine: run outputs, metrics, scoring, measure, compare and sweeps.

`runner` and `recording` write a run's folder; `metrics`, `scoring` and `avoidance_metrics` are
listeners that total a run; `measure`, `compare` and `sweep` run many simulations and write
their reports (`*_report`). A new metric is one listener module here.

May import: `sim`, `predictors`, `policies`, `scenario`, `errors`, `registry`. Never `render`
or `cli`.
"""
