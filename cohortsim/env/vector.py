"""Many worlds at once: the Gymnasium env behind Gymnasium's vector API, and the PettingZoo env
as a SuperSuit vector env (the form Stable-Baselines3 trains on).

Each world is its own simulation; the worlds are spread in blocks over this process and
worker processes (``asynchronous=True``, :class:`FleetVectorEnv`) or all run in this one
(``False``, Gymnasium's ``SyncVectorEnv``, for debugging). ``reset(seed=s)`` seeds world i
with ``s + i`` (Gymnasium's rule), so world i is the same episode as
``FleetEnv(...).reset(seed=s + i)``; later episodes draw their seeds from each world's own
generator, as a single env does.

Ctrl-C: the workers ignore SIGINT, so the interrupt reaches only the training loop, which
stops at its next step; ``close()`` then ends the workers cleanly, with no traceback from any
of them (``contextlib.closing(vector_env(...))`` closes it on the way out of a ``with``).
"""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np

from cohortsim.config.scenario import Scenario
from cohortsim.core.workers import ctrl_c_held
from cohortsim.env.gym_env import FleetEnv
from cohortsim.env.parallel import FleetParallelEnv
from cohortsim.env.vector_block import STEP_FIELDS, WorldBlock, unpack_step

WORLDS_PER_PROCESS = 4
"""The default's worlds per process. Measured on 2 cores (``benchmarks/bench_env.py``), a
world's step is about 0.1 ms and a round trip to a worker 0.05-0.07 ms plus the packing: 2
worlds in 2 processes ran at 0.67x one world (1.20x in one process), 4 in 2 at 1.21-1.31x
(1.33x in one), 8 in 2 at 1.24-1.74x and 16 in 2 at 1.50-1.88x (medians of rounds)."""


def _quiet_worker() -> None:
    """In a worker process, leave Ctrl-C to the parent: it stops the loop and closes us."""
    if multiprocessing.parent_process() is not None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _maker(make: Callable[..., Any], scenario: str | Scenario | None, kwargs: dict[str, Any],
           in_worker: bool = True) -> Callable[[], Any]:
    def build() -> Any:  # noqa: ANN401 - a FleetEnv or a FleetParallelEnv
        if in_worker:  # built in this process (synchronous), the caller's Ctrl-C stays as it is
            _quiet_worker()
        return make(scenario, **kwargs)
    return build


class FleetVectorEnv(gymnasium.vector.VectorEnv):
    """``n`` :class:`FleetEnv` worlds stepped by ``workers`` processes, this one included,
    behind Gymnasium's vector API.

    The worlds are cut into ``workers`` contiguous blocks (world i in block ``i * workers // n``),
    each stepped whole per message (``vector_block.WorldBlock``), so one step of the vector is
    one round trip per worker, not one per world. Block 0 is stepped here, while the worker
    processes step theirs: the caller would otherwise sit idle through every step and then
    pack and unpack alone while the workers wait, and on 2 cores that serial part cost a
    third of a round. (Gymnasium's own ``AsyncVectorEnv`` has a process per world: at a step
    of about 0.3 ms its round trip cost as much as the step, and two worlds in two processes
    ran slower than one.) Results are ``SyncVectorEnv``'s over the same worlds, whatever the
    number of workers: next-step autoreset, and infos with their ``_key`` masks.

    Each exchange (the message out to every worker, this block's step, every answer back) is
    held whole against Ctrl-C, which is raised when it ends; the workers ignore SIGINT, so
    ``close()`` always finds them waiting. An error in a world is raised here, after the
    workers are closed.
    """

    def __init__(self, n: int, scenario: str | Scenario | None, env_kwargs: dict[str, Any],
                 workers: int, context: str | None = None) -> None:
        self.num_envs = n
        bounds = [i * n // workers for i in range(workers + 1)]
        self._blocks = list(zip(bounds, bounds[1:], strict=False))
        ctx = multiprocessing.get_context(context)
        self._conns: list[Any] = [None]  # block b's pipe; block 0 is this process's own
        self._procs: list[Any] = []
        self._layouts: list[np.dtype | None] = [None] * workers  # each block's packed-step dtype
        self._one_layout = False  # every block's the same: their rows read as one array
        self._local: WorldBlock | None = None
        self.closed = False
        for lo, hi in self._blocks[1:]:  # started first, so they build their worlds while this one does
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_serve, args=(child, scenario, env_kwargs, hi - lo), daemon=True)
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        try:
            lo, hi = self._blocks[0]
            self._local = WorldBlock(_maker(FleetEnv, scenario, env_kwargs, in_worker=False), hi - lo)
        except BaseException:
            self.close()
            raise
        self._exchange({})  # every worker's unasked first answer: its worlds are built
        local = self._local
        obs_space, act_space = local.single_observation_space, local.single_action_space
        self.metadata = dict(local.metadata, autoreset_mode=gymnasium.vector.AutoresetMode.NEXT_STEP)
        self.render_mode = local.render_mode
        self.single_observation_space, self.single_action_space = obs_space, act_space
        self.observation_space = gymnasium.vector.utils.batch_space(obs_space, n)
        self.action_space = gymnasium.vector.utils.batch_space(act_space, n)
        self._obs = gymnasium.vector.utils.create_empty_array(obs_space, n)

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Gymnasium's seeding: ``None`` for fresh seeds, ``s`` for s, s + 1, ..., or a list;
        ``options["reset_mask"]`` resets only the worlds it marks."""
        seeds = [None] * self.num_envs if seed is None else (
            [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed))
        if len(seeds) != self.num_envs:
            raise ValueError(f"reset: {len(seeds)} seeds for {self.num_envs} worlds")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        asked = {w: ("reset", (seeds[lo:hi], options or None, None if mask is None else mask[lo:hi]))
                 for w, (lo, hi) in enumerate(self._blocks) if mask is None or np.any(mask[lo:hi])}
        infos: dict[str, Any] = {}
        for w, (obs, world_infos) in zip(asked, self._exchange(asked), strict=True):
            lo, _ = self._blocks[w]
            self._obs[lo:lo + len(obs)] = obs  # the worlds not reset keep their last observation
            for j, info in world_infos:
                infos = self._add_info(infos, info, lo + j)
        return self._obs.copy(), infos

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        actions = np.asarray(actions)
        kind = (actions.dtype.str, actions.shape[1:])  # the rows go as raw bytes: cheaper to pickle
        answers = self._exchange({w: ("step", (actions[lo:hi].tobytes(), *kind))
                                  for w, (lo, hi) in enumerate(self._blocks)})
        layouts = self._layouts
        if self._one_layout and all(type(a) is bytes for a in answers):
            # the rows of every block, back to back: one writable buffer read as the packed step
            out = unpack_step([np.frombuffer(bytearray(b"".join(answers)), dtype=layouts[0])])
        else:  # some block's infos could not be packed: merged world by world
            out = self._merge([a if isinstance(a, tuple) else _unpacked(np.frombuffer(a, dtype=layouts[w]))
                               for w, a in enumerate(answers)])
        self._obs = out[0]
        return out[0].copy(), *out[1:]

    def _merge(self, parts: list[tuple]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """The blocks' plain answers as one step tuple, infos merged as ``SyncVectorEnv`` does."""
        infos: dict[str, Any] = {}
        for (lo, _), part in zip(self._blocks, parts, strict=True):
            for j, info in enumerate(part[4]):
                infos = self._add_info(infos, info, lo + j)
        return (*(np.concatenate([p[i] for p in parts]) for i in range(4)), infos)

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call ``name`` on every world (an attribute's value if it is not callable), in order."""
        answers = self._exchange({w: ("call", (name, args, kwargs)) for w in range(len(self._blocks))})
        return tuple(v for block in answers for v in block)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        return self.call(name)

    def _exchange(self, messages: dict[int, tuple[str, Any]]) -> list[Any]:
        """Send each worker its message, answer block 0's here, then read the answer of each
        worker, in block order: the whole exchange held against Ctrl-C, so no message is left
        half-written and no answer unread. With no messages, every worker's unasked first
        answer (its worlds are built) is read, and nothing is returned. A world's error is
        raised after the workers are closed."""
        answers, error = [], None
        with ctrl_c_held():
            for w, message in messages.items():
                if w:
                    self._conns[w].send(message)
            for w in messages or range(1, len(self._blocks)):
                if w == 0:
                    ok, value = self._answer_here(messages[0])
                else:
                    ok, value = self._receive(w)
                if not ok and error is None:
                    error = value
                answers.append(value)
        if error is not None:
            self.close()
            raise error
        return answers if messages else []

    def _answer_here(self, message: tuple[str, Any]) -> tuple[bool, Any]:
        """Block 0's answer, as a worker would have sent it (a packed step as its raw rows)."""
        assert self._local is not None
        try:
            value = _answer(self._local, *message)
        except Exception as exc:  # noqa: BLE001 - raised by _exchange once every worker answered
            return False, exc
        if isinstance(value, np.ndarray):
            self._set_layout(0, value.dtype)
            value = value.tobytes()
        return True, value

    def _receive(self, w: int) -> tuple[bool, Any]:
        """Worker w's next answer: (ok, value), with a change of its packed layout taken in."""
        try:
            ok, value = self._conns[w].recv()
            if type(value) is _Layout:  # the block's packed steps change layout: the next answer is one
                self._set_layout(w, value.dtype)
                ok, value = self._conns[w].recv()
        except EOFError:
            ok, value = False, RuntimeError(f"vector_env: worker {w} ended "
                                            f"(exit code {self._procs[w - 1].exitcode})")
        return ok, value

    def _set_layout(self, w: int, dtype: np.dtype) -> None:
        if self._layouts[w] != dtype:
            self._layouts[w] = dtype
            self._one_layout = all(d == dtype for d in self._layouts)

    def close_extras(self, **kwargs: Any) -> None:
        """End the workers: each closes its worlds and exits; one that does not is stopped.
        This process's own worlds are closed too."""
        for conn in self._conns[1:]:
            try:
                conn.send(("close", None))
            except (BrokenPipeError, OSError):
                pass
        if self._local is not None:
            self._local.close()
        for conn, proc in zip(self._conns[1:], self._procs, strict=True):
            proc.join(timeout=10)
            if proc.is_alive():
                proc.terminate()
                proc.join()
            conn.close()


def _unpacked(rec: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """A block's packed step as its plain answer, each info value of its world's own kind."""
    keys = rec.dtype.names[len(STEP_FIELDS):]
    return (rec["_obs_"].copy(), rec["_reward_"].copy(), rec["_terminated_"].copy(), rec["_truncated_"].copy(),
            [{k: _plain(row[k]) for k in keys} for row in rec])


def _plain(value: Any) -> Any:  # noqa: ANN401 - a packed info value
    """A packed info value batched again as the world's own would be: a NumPy number keeps
    its type, a bool is a Python bool again (NumPy's is not a number to Gymnasium)."""
    if isinstance(value, np.bool_):
        return bool(value)
    return value if value.ndim == 0 else value.copy()


class _Layout:
    """A worker's message: its packed steps have this dtype from now on (sent once, not with
    every step: unpickling a 33-field dtype cost more than the rows themselves)."""

    def __init__(self, dtype: np.dtype) -> None:
        self.dtype = dtype


def _answer(block: WorldBlock, cmd: str, data: Any) -> Any:  # noqa: ANN401 - a message's data and answer
    """A block's answer to one message: "step" (the actions' raw bytes, dtype and row shape),
    "reset" or "call"; a step's answer is its packed rows when its infos could be packed."""
    if cmd == "step":
        raw, dtype, shape = data
        return block.step(np.frombuffer(raw, dtype=dtype).reshape(-1, *shape))
    if cmd == "reset":
        return block.reset(*data)
    return block.call(*data)


def _serve(conn: Any, scenario: str | Scenario | None, env_kwargs: dict[str, Any], count: int) -> None:  # noqa: ANN401
    """A worker: ``count`` worlds in a :class:`WorldBlock`, answering (ok, value) per message;
    its first, unasked, says its worlds are built (or why they could not be)."""
    _quiet_worker()
    try:
        block = WorldBlock(_maker(FleetEnv, scenario, env_kwargs, in_worker=False), count)
        conn.send((True, None))
    except Exception as exc:  # noqa: BLE001 - sent to the parent, which raises it
        conn.send((False, exc))
        return
    layout = None  # the dtype of the packed steps the parent was last told of
    while True:
        cmd, data = conn.recv()
        if cmd == "close":
            block.close()
            return
        try:
            out = _answer(block, cmd, data)
            if isinstance(out, np.ndarray):  # packed: its raw bytes, the dtype only when it changes
                if out.dtype != layout:
                    layout = out.dtype
                    conn.send((True, _Layout(layout)))
                out = out.tobytes()
            conn.send((True, out))
        except Exception as exc:  # noqa: BLE001 - sent to the parent, which raises it
            conn.send((False, exc))


def _check_count(n: int) -> None:
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ValueError(f"n must be a whole number >= 1, got {n!r}")


def vector_env(n: int, scenario: str | Scenario | None = None, *, asynchronous: bool = True,
               workers: int | None = None, context: str | None = None,
               **env_kwargs: Any) -> gymnasium.vector.VectorEnv:
    """``n`` :class:`FleetEnv` worlds behind Gymnasium's vector API.

    ``env_kwargs`` go to each ``FleetEnv`` (``duration_s``, ``actions``, ``observations``,
    ``reward_weights``). Observations come batched, shape ``(n, *single_observation_space.shape)``;
    a finished world resets itself at its next step (Gymnasium's next-step autoreset).
    ``workers``: processes the worlds are spread over, this one included (it steps the first
    block while ``workers - 1`` worker processes step theirs, each its block per message;
    1 steps every world here). Default: one per ``WORLDS_PER_PROCESS`` (4) worlds, at most
    the core count; with fewer worlds a process each, the round trips cost what the other
    cores gain. ``asynchronous=False`` runs every world in this process (``SyncVectorEnv``).
    ``context``: the multiprocessing start method of the workers (the platform's default, fork
    on Linux; "spawn" needs the calling script's ``if __name__ == "__main__":`` guard)."""
    _check_count(n)
    if workers is not None and (not isinstance(workers, int) or isinstance(workers, bool) or workers < 1):
        raise ValueError(f"workers must be a whole number >= 1, got {workers!r}")
    if not asynchronous:
        return gymnasium.vector.SyncVectorEnv([_maker(FleetEnv, scenario, env_kwargs, in_worker=False)
                                               for _ in range(n)])
    if workers is None:  # a round trip to a worker costs about what a world's step does
        workers = max(1, min(n // WORLDS_PER_PROCESS, multiprocessing.cpu_count()))
    return FleetVectorEnv(n, scenario, env_kwargs, min(n, workers), context)


def parallel_vector_env(n: int, scenario: str | Scenario | None = None, *, seed: int = 0,
                        num_cpus: int | None = None, base_class: str = "stable_baselines3",
                        **env_kwargs: Any) -> Any:  # noqa: ANN401 - SuperSuit's or SB3's vector env
    """``n`` :class:`FleetParallelEnv` worlds as one SuperSuit vector env whose slots are every
    world's agents (``n`` x devices), for parameter-shared training (e.g. Stable-Baselines3's
    PPO; ``base_class="gymnasium"`` for SuperSuit's own form). Needs the ``supersuit`` extra.

    World i is seeded with ``seed + i`` when it is built, and each later episode draws its seed
    from that world's generator. (SuperSuit's ``concat_vec_envs_v1`` copies one env n times, so
    every copy would play the same episodes, and SB3's ``seed()`` does not reach through its
    wrapper.) ``num_cpus``: worker processes (default: one per world, at most the core count;
    0 or 1 runs every world here)."""
    _check_count(n)
    try:  # optional: only this function needs them
        from supersuit import pettingzoo_env_to_vec_env_v1
        from supersuit.vector import MakeCPUAsyncConstructor
    except ImportError:
        raise ImportError("parallel_vector_env needs SuperSuit: pip install 'cohortsim[supersuit]'") from None
    if base_class not in ("gymnasium", "stable_baselines3"):
        raise ValueError(f"base_class must be 'gymnasium' or 'stable_baselines3', got {base_class!r}")
    if num_cpus is None:
        num_cpus = min(n, multiprocessing.cpu_count())

    in_workers = min(num_cpus, n) > 1  # SuperSuit runs the worlds here with 0 or 1

    def world(i: int, in_worker: bool = in_workers) -> Callable[[], Any]:
        def build() -> Any:  # noqa: ANN401 - SuperSuit's MarkovVectorEnv
            if in_worker:
                _quiet_worker()
            env = FleetParallelEnv(scenario, **env_kwargs)
            env.reset(seed=seed + i)  # seeds the world's generator; its episodes follow from it
            return pettingzoo_env_to_vec_env_v1(env)
        return build

    probe = world(0, in_worker=False)()  # the spaces, read here
    vec = MakeCPUAsyncConstructor(min(num_cpus, n))([world(i) for i in range(n)], probe.observation_space,
                                                     probe.action_space)
    if base_class == "gymnasium":
        return vec
    from supersuit.vector.sb3_vector_wrapper import SB3VecEnvWrapper

    return SB3VecEnvWrapper(vec)
