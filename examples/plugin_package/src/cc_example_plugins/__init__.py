"""Example plug-ins for collision-course, found through this package's entry points.

- `tau` (predictors.py): TCAS's range tau, the time to contact if the pair keeps closing at
  today's range rate: a cruder test than the closest point of approach, since it ignores the
  bearing, so it warns of pairs that will pass clear.
- `yield_by_rank` (policies.py): in every warned pair the robot of lower priority (then the
  later one in the scenario) stops; a strict order, so two robots never wait for each other.
"""
