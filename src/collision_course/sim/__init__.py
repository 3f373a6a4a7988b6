"""The engine: one control step of the world and the values that flow through it.

Owns the pymunk world (`world`, the only module that imports pymunk), static walls (`walls`),
the body table and observations (`state`), the shared step types (`types`: Command, Forecast,
Context, BuildContext) and pair geometry (`geometry`), sorted pair-key sets (`keysets`), the
`pairs:` filter (`pairs`), the states predictors and policies act on (`tracking`: measured,
estimated or Kalman-tracked), the `hold` / `confirm` warning filter (`hysteresis`), steering
toward goals, unicycle limits, and the loop itself (`simulation`: observe -> predict -> avoid
-> steer -> physics -> record).

A `Simulation` takes its predictor, policy and listeners at construction; plug-ins named in a
scenario are looked up in `registry.PREDICTORS` / `registry.POLICIES` and built with
`cls.build(options, BuildContext)`.

May import: `scenario` (what to build), `errors`, `registry`. Never `predictors`, `policies`,
`study`, `render`, `envs` or `cli`: plug-ins are reached only through the registries.
"""
