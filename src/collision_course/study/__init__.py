"""Studies built on the engine: run outputs, metrics, scoring, measure, compare and sweeps.

`runner` and `recording` write a run's folder; `metrics` totals a run and composes the metric
listeners in `metrics.DEFAULT_EXTENSIONS` (`scoring`: prediction against contacts,
`avoidance_metrics`: paths, arrivals, deadlocks); `intervals` is the one confidence interval;
`measure`, `compare` and `sweep` run many simulations and write their reports (`*_report`).
A new metric is one listener module here (on_step, on_finish, metrics(sim) -> dict) and one
entry in `DEFAULT_EXTENSIONS`.

May import: `predictors`, `policies`, `sim`, `scenario`, `errors`, `registry`. Never `render`,
`envs` or `cli`. Plots use `matplotlib.figure.Figure` (no pyplot, no global backend).
"""
