"""Learning environments over the engine: the Gymnasium env (one ego robot, gym_env) and the
PettingZoo ParallelEnv (every robot an agent, pettingzoo_env).

Optional extras: importing a module here imports its framework. The env builds an ordinary
`Simulation` each episode, with the ego's override as a `PolicyWrapper` around the scenario's
policy (composition, never a patch).

May import: `render` (for frames), `study`, `predictors`, `policies`, `sim`, `scenario`,
`errors`, `registry`; never `cli`.
"""
