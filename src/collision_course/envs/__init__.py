"""Learning environments over the engine: the Gymnasium env (one ego robot, gym_env) and the
PettingZoo ParallelEnv (every robot an agent, pettingzoo_env).

Optional extras: importing a module here imports its framework. May import `sim`, `scenario`,
`render` (for frames) and the plug-in packages; never `cli`.
"""
