"""The engine: one control step of the world and the values that flow through it.

Owns the pymunk world (`world`, the only module that imports pymunk), static walls, the body
table and observations (`state`), the shared step types (`types`: Command, Forecast, Context)
and pair geometry (`geometry`), steering toward goals, unicycle limits, and the loop itself
(`simulation`: observe -> predict -> avoid -> steer -> physics -> record).

May import: `scenario` (what to build), `errors`, `registry`. Never `study`, `render` or `cli`;
predictors and policies are reached only through their registries.
"""
