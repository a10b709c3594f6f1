"""A canal as a multi-agent environment: PettingZoo's ``ParallelEnv`` (:class:`CanalEnv`) and a
single-vessel Gymnasium wrapper (:class:`SingleVesselEnv`), both on :class:`gracht.Simulation`.

**Agents** are the autonomous vessels of the scenario (``vessel_<id>``): ``vessels`` sampled in
the map's ``regions`` as ``gracht run`` samples them (the same ``seed`` gives the same starts,
goals and routes), or those of a scenario file. The scenario file's other vessels — replayed
tracks, skippers, stubborn boats — are part of the environment, not agents.

**Actions**: each agent's four thrusts, N (port surge, starboard surge, bow sway, stern sway),
a ``Box(-T, T, (4,))`` with ``T`` the vessel's thruster limit (the simulator clamps as well).

**Observations**: a ``Box`` of ``6 + 4 + 6·k + P²`` numbers (float32), in this order —

- own state ``x, y, heading, vx, vy, yaw_rate`` (map frame);
- the goal and the route's next waypoint relative to the vessel (``dx, dy`` each, map frame);
- the ``k = n_neighbours`` nearest other vessels in the scene (agents and traffic), nearest
  first, each ``dx, dy, dvx, dvy, heading, 1`` (relative position and velocity, map frame; all
  zeros for an empty slot);
- the clearance to the quays on a ``P × P`` grid of ``patch_size_m`` around the vessel, turned to
  its heading (:meth:`gracht.Map.clearance_patch`), m.

**Rewards** (per step, per agent): the decrease of the distance to the goal, m; −0.01 per step;
−1 per new rule violation (head-on or crossing, as the metrics count them); +10 on arrival;
−10 on a collision.

**Episode end**: an agent *terminates* when it arrives or collides (a collision ends the
episode for every agent, as in the simulator); every agent is *truncated* when the episode
times out or deadlocks (``outcome == "deadlock"``). ``infos`` carry ``status``,
``rule_violations``, ``closest_approach_m`` (the closest hull gap to any vessel so far),
``time_s`` and, once over, ``outcome``.

An :class:`gracht.Autopilot` can drive any agent (:meth:`CanalEnv.autopilot` and
:meth:`CanalEnv.autopilot_action`), so a learned policy and IA-MPPI sail in one loop.
"""

import functools

import numpy as np

import gracht

try:
    import gymnasium
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
except ImportError as e:  # pragma: no cover - the extra is documented
    raise ImportError(
        "gracht.env needs PettingZoo and Gymnasium: pip install 'gracht[env]'"
    ) from e

#: The reward's terms.
ARRIVAL_REWARD = 10.0
COLLISION_REWARD = -10.0
STEP_REWARD = -0.01
VIOLATION_REWARD = -1.0


class CanalEnv(ParallelEnv):
    """The canal as a PettingZoo ``ParallelEnv`` (see the module's documentation)."""

    metadata = {"name": "gracht_canal_v0", "render_modes": []}

    def __init__(
        self,
        map="prinsengracht",
        vessels=4,
        regions="high",
        scenario=None,
        seed=1,
        n_neighbours=3,
        patch_cells=16,
        patch_size_m=32.0,
    ):
        self.map = map if isinstance(map, gracht.Map) else gracht.Map(str(map))
        self.vessels = int(vessels)
        self.regions = regions
        self.scenario = None if scenario is None else str(scenario)
        self.n_neighbours = int(n_neighbours)
        self.patch_cells = int(patch_cells)
        self.patch_size_m = float(patch_size_m)
        self._seed = int(seed)
        self.sim = self._simulation(self._seed)
        auto = self.sim.autonomous
        self._ids = self.sim.ids
        self.possible_agents = [f"vessel_{i}" for i, a in zip(self._ids, auto) if a]
        self._index = {
            f"vessel_{i}": k for k, (i, a) in enumerate(zip(self._ids, auto)) if a
        }
        self.agents = []
        t = self.sim.max_thrust_n
        self._action_space = spaces.Box(-t, t, shape=(4,), dtype=np.float32)
        n = 10 + 6 * self.n_neighbours + self.patch_cells**2
        self._observation_space = spaces.Box(
            -np.inf, np.inf, shape=(n,), dtype=np.float32
        )

    def _simulation(self, seed):
        return gracht.Simulation(
            self.map,
            vessels=self.vessels,
            regions=self.regions,
            seed=seed,
            scenario=self.scenario,
        )

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return self._observation_space

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        return self._action_space

    @property
    def seed_used(self):
        """The seed of the episode sailing now (``gracht run --seed``)."""
        return self._seed

    def reset(self, seed=None, options=None):
        """A new episode: the scenario of ``seed`` (that of ``gracht run --seed SEED``; with no
        seed, the seed given at construction for the first episode, then the next ones)."""
        if seed is not None:
            self._seed = int(seed)
        elif self.agents or getattr(self, "_started", False):
            self._seed += 1
        self._started = True
        self.sim = self._simulation(self._seed)
        self.agents = list(self.possible_agents)
        self._goals = self.sim.goals()
        self._routes = self.sim.routes()
        self._waypoint = {a: 1 for a in self.agents}
        states = self.sim.states()
        self._distance = {
            a: float(np.hypot(*(self._goals[self._index[a]] - states[self._index[a], :2])))
            for a in self.agents
        }
        self._violations = {a: 0 for a in self.agents}
        obs = {a: self._observe(a, states) for a in self.agents}
        infos = {a: self._info(a) for a in self.agents}
        return obs, infos

    def step(self, actions):
        """Applies every agent's thrusts for one simulator step (0.1 s)."""
        n = len(self._ids)
        thrusts = np.zeros((n, 4))
        for a, u in actions.items():
            if a in self._index:
                thrusts[self._index[a]] = np.asarray(u, dtype=float).reshape(4)
        over = self.sim.step(thrusts)
        states = self.sim.states()
        statuses = self.sim.statuses()
        violations = self.sim.rule_violations()
        outcome = self.sim.outcome()
        obs, rewards, terms, truncs, infos = {}, {}, {}, {}, {}
        for a in self.agents:
            k = self._index[a]
            d = float(np.hypot(*(self._goals[k] - states[k, :2])))
            r = self._distance[a] - d + STEP_REWARD
            self._distance[a] = d
            new = violations[k] - self._violations[a]
            self._violations[a] = violations[k]
            r += VIOLATION_REWARD * new
            status = statuses[k]
            if status == "arrived":
                r += ARRIVAL_REWARD
            elif status == "collided":
                r += COLLISION_REWARD
            collided = outcome is not None and outcome["outcome"] == "collision"
            terms[a] = status in ("arrived", "collided") or collided
            truncs[a] = bool(over and not terms[a])
            rewards[a] = float(r)
            obs[a] = self._observe(a, states)
            infos[a] = self._info(a, outcome)
        self.agents = [a for a in self.agents if not (terms[a] or truncs[a])]
        return obs, rewards, terms, truncs, infos

    def _observe(self, agent, states):
        k = self._index[agent]
        q = states[k]
        goal = self._goals[k] - q[:2]
        route = self._routes[k]
        w = self._waypoint[agent]
        # The next waypoint: the first not yet within 2 m.
        while w < len(route) - 1 and np.hypot(*(route[w] - q[:2])) < 2.0:
            w += 1
        self._waypoint[agent] = w
        nxt = route[min(w, len(route) - 1)] - q[:2]
        sailing = [
            j
            for j, s in enumerate(self.sim.statuses())
            if j != k and s == "sailing"
        ]
        sailing.sort(key=lambda j: float(np.hypot(*(states[j, :2] - q[:2]))))
        neigh = np.zeros((self.n_neighbours, 6))
        for slot, j in enumerate(sailing[: self.n_neighbours]):
            o = states[j]
            neigh[slot] = [o[0] - q[0], o[1] - q[1], o[3] - q[3], o[4] - q[4], o[2], 1.0]
        patch = self.map.clearance_patch(
            q[0], q[1], q[2], self.patch_cells, self.patch_size_m
        )
        return np.concatenate(
            [q, goal, nxt, neigh.ravel(), patch.ravel()]
        ).astype(np.float32)

    def _info(self, agent, outcome=None):
        k = self._index[agent]
        info = {
            "status": self.sim.statuses()[k],
            "rule_violations": self.sim.rule_violations()[k],
            "closest_approach_m": self.sim.closest_approach()[k],
            "time_s": self.sim.time_s,
        }
        if outcome is not None:
            info["outcome"] = outcome
        return info

    def autopilot(self, agent, method="ia-mppi-lbm", **planner):
        """An :class:`gracht.Autopilot` for ``agent`` on its route, seeded as ``gracht run``
        seeds that vessel's planner (``planner``: ``n_samples``, ``n_steps``, ``n_threads``,
        ``model``)."""
        k = self._index[agent]
        pilot = gracht.Autopilot(
            self.map, method=method, own_id=self._ids[k], seed=self._seed, **planner
        )
        pilot.set_route(self._routes[k])
        return pilot

    def autopilot_action(self, agent, pilot):
        """The thrusts ``pilot`` plans for ``agent`` now, from the simulator's states (the
        neighbours: every other vessel still sailing)."""
        k = self._index[agent]
        states = self.sim.states()
        statuses = self.sim.statuses()
        others = [j for j, s in enumerate(statuses) if j != k and s == "sailing"]
        c = pilot.step(
            self.sim.time_s,
            states[k],
            states[others] if others else None,
            [self._ids[j] for j in others] if others else None,
        )
        return c["thrust"]

    def close(self):
        pass


class SingleVesselEnv(gymnasium.Env):
    """One agent of a :class:`CanalEnv` as a Gymnasium environment; every other agent sails with
    an :class:`gracht.Autopilot` (``others``: its method, and ``planner`` its settings)."""

    metadata = {"render_modes": []}

    def __init__(self, agent=0, others="ia-mppi-cvm", planner=None, **env_args):
        self.env = CanalEnv(**env_args)
        self.agent = self.env.possible_agents[agent]
        self.others_method = others
        self.planner = dict(planner or {"n_samples": 256, "n_steps": 40, "n_threads": 1})
        self.observation_space = self.env.observation_space(self.agent)
        self.action_space = self.env.action_space(self.agent)
        self._pilots = {}

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        obs, infos = self.env.reset(seed=seed, options=options)
        self._pilots = {
            a: self.env.autopilot(a, self.others_method, **self.planner)
            for a in self.env.agents
            if a != self.agent
        }
        return obs[self.agent], infos[self.agent]

    def step(self, action):
        actions = {self.agent: np.asarray(action, dtype=float)}
        for a, pilot in self._pilots.items():
            if a in self.env.agents:
                actions[a] = self.env.autopilot_action(a, pilot)
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        return (
            obs[self.agent],
            rewards[self.agent],
            terms[self.agent],
            truncs[self.agent],
            infos[self.agent],
        )
