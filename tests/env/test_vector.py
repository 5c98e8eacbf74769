"""Vector envs: n worlds behind Gymnasium's vector API are n single envs seeded s, s+1, ...,
step for step; bad counts are refused; Ctrl-C reaches the loop and not the workers."""

from __future__ import annotations

import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
import time
from contextlib import closing

import numpy as np
import pytest

from cohortsim.env import FleetEnv
from cohortsim.env.vector import parallel_vector_env, vector_env
from tests.paths import ROOT

SCENARIO, DURATION = "fault-sprint", 20.0


def _actions(space, n: int, steps: int) -> np.ndarray:  # noqa: ANN001
    rng = np.random.default_rng(7)
    return rng.uniform(space.low, space.high, size=(steps, n, *space.shape)).astype(np.float32)


@pytest.mark.parametrize("asynchronous", [False, pytest.param(True, marks=pytest.mark.heavy)])
def test_world_i_is_the_single_env_seeded_s_plus_i_step_for_step(asynchronous: bool) -> None:
    n, steps, seed = 2, 60, 5
    singles = [FleetEnv(SCENARIO, duration_s=DURATION) for _ in range(n)]
    first = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    acts = _actions(singles[0].action_space, n, steps)
    with closing(vector_env(n, SCENARIO, duration_s=DURATION, asynchronous=asynchronous, workers=2)) as vec:
        obs, _ = vec.reset(seed=seed)
        assert obs.shape == (n, *singles[0].observation_space.shape)
        np.testing.assert_array_equal(obs, np.stack(first))
        for t in range(steps):
            obs, rew, term, trunc, _ = vec.step(acts[t])
            for i, e in enumerate(singles):
                o, r, te, tr, _ = e.step(acts[t, i])
                np.testing.assert_array_equal(obs[i], o)
                assert (float(rew[i]), bool(term[i]), bool(trunc[i])) == (r, te, tr)
    # and they are two episodes, not one twice
    assert [e.sim.seed for e in singles] == [seed, seed + 1]
    assert singles[0].sim.history != singles[1].sim.history


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_worlds_in_blocks_give_what_one_process_gives_infos_and_autoresets_included(workers: int) -> None:
    """Three worlds of a 2 s mission (about 60 decisions, so each ends and restarts within
    the 150 steps) over 1, 2 or 3 workers: observations, rewards, flags and every info key
    with its mask equal SyncVectorEnv's over the same worlds, step for step."""
    n, steps = 3, 150
    with closing(vector_env(n, SCENARIO, duration_s=2.0, asynchronous=False)) as ref, \
            closing(vector_env(n, SCENARIO, duration_s=2.0, workers=workers)) as vec:
        assert vec._blocks == [(i * n // workers, (i + 1) * n // workers) for i in range(workers)]
        assert len(vec._procs) == workers - 1  # block 0 is stepped in this process
        assert len(vec._local.envs) == n // workers
        acts = _actions(vec.single_action_space, n, steps)
        got, want = vec.reset(seed=11), ref.reset(seed=11)
        _assert_same(got, want)
        ends = 0
        for t in range(steps):
            got, want = vec.step(acts[t]), ref.step(acts[t])
            _assert_same(got, want)
            ends += int(np.sum(want[2] | want[3]))
        assert ends >= n  # every world finished at least once and was reset by the step after
        assert vec.get_attr("device_ids") == ref.get_attr("device_ids")
        assert vec.call("render") == (None,) * n  # no render mode: nothing drawn


def _assert_same(got: tuple, want: tuple) -> None:
    for g, w in zip(got[:-1], want[:-1], strict=True):
        np.testing.assert_array_equal(g, w)
        assert g.dtype == w.dtype
    assert got[-1].keys() == want[-1].keys()
    for k in want[-1]:
        np.testing.assert_array_equal(got[-1][k], want[-1][k], err_msg=k)
        assert got[-1][k].dtype == want[-1][k].dtype, k


def test_a_reset_mask_resets_only_the_worlds_it_marks() -> None:
    n = 3
    with closing(vector_env(n, SCENARIO, duration_s=DURATION, asynchronous=False)) as ref, \
            closing(vector_env(n, SCENARIO, duration_s=DURATION, workers=2)) as vec:
        acts = _actions(vec.single_action_space, n, 5)
        vec.reset(seed=0)
        ref.reset(seed=0)
        for t in range(5):
            vec.step(acts[t])
            ref.step(acts[t])
        mask = np.array([False, False, True])  # only world 2, in the second worker
        got = vec.reset(seed=[None, None, 40], options={"reset_mask": mask})
        want = ref.reset(seed=[None, None, 40], options={"reset_mask": mask})
        np.testing.assert_array_equal(got[0][2], want[0][2])
        np.testing.assert_array_equal(got[0][:2], ref._observations[:2])  # kept their last step
        _assert_same(vec.step(acts[0]), ref.step(acts[0]))


def test_a_worlds_error_is_raised_here_and_the_workers_end() -> None:
    from cohortsim.core.errors import ConfigError

    with pytest.raises(ConfigError, match="no-such-scenario"):
        vector_env(2, "no-such-scenario", workers=2)
    assert multiprocessing.active_children() == []  # the worker started beside this process's block ended
    with closing(vector_env(2, SCENARIO, duration_s=DURATION, workers=2)) as vec:
        procs = list(vec._procs)
        with pytest.raises(RuntimeError, match="step\\(\\) called on a finished episode; call reset\\(\\)"):
            vec.step(np.zeros((2, *vec.single_action_space.shape), np.float32))  # before any reset
        assert vec.closed and all(not p.is_alive() for p in procs)
    with pytest.raises(ValueError, match="reset: 1 seeds for 2 worlds"), \
            closing(vector_env(2, SCENARIO, duration_s=DURATION, workers=1)) as vec:
        vec.reset(seed=[1])


@pytest.mark.parametrize(("n", "processes"), [(1, 1), (7, 1), (8, 2), (64, 2)])
def test_by_default_a_process_steps_at_least_four_worlds_and_there_are_no_more_than_cores(
        n: int, processes: int, monkeypatch: pytest.MonkeyPatch) -> None:
    from cohortsim.env import vector

    seen = []
    monkeypatch.setattr(vector.multiprocessing, "cpu_count", lambda: 2)
    monkeypatch.setattr(vector, "FleetVectorEnv", lambda n, scenario, kwargs, workers, context: seen.append(workers))
    vector_env(n, SCENARIO)
    assert seen == [processes]


@pytest.mark.parametrize("workers", [0, -2, 1.5, True])
def test_a_bad_worker_count_is_refused(workers) -> None:  # noqa: ANN001
    with pytest.raises(ValueError, match=f"workers must be a whole number >= 1, got {workers!r}"):
        vector_env(2, SCENARIO, workers=workers)


def test_a_finished_world_starts_its_next_episode_by_itself() -> None:
    with closing(vector_env(1, SCENARIO, duration_s=2.0, asynchronous=False)) as vec:
        vec.reset(seed=0)
        act = _actions(vec.single_action_space, 1, 1)[0]
        ends = 0
        for _ in range(400):
            _, _, term, trunc, _ = vec.step(act)
            ends += int(term[0] or trunc[0])
        assert ends >= 2  # a 2 s episode is about 60 decisions


@pytest.mark.parametrize("n", [0, -1, 1.5, True])
def test_a_bad_world_count_is_refused(n) -> None:  # noqa: ANN001
    with pytest.raises(ValueError, match=f"n must be a whole number >= 1, got {n!r}"):
        vector_env(n, SCENARIO)
    with pytest.raises(ValueError, match="n must be a whole number >= 1"):
        parallel_vector_env(n, SCENARIO)


@pytest.mark.parametrize("base_class", ["gymnasium", "stable_baselines3"])
def test_the_pettingzoo_form_is_n_distinct_worlds_each_its_seeded_single_env(base_class: str) -> None:
    from cohortsim.env import FleetParallelEnv

    n, seed = 2, 3
    vec = parallel_vector_env(n, SCENARIO, seed=seed, duration_s=DURATION, num_cpus=0, base_class=base_class)
    try:
        got = vec.reset()
        obs = got[0] if base_class == "gymnasium" else got
        singles = []
        for i in range(n):  # world i: seeded seed + i when built, then its next episode
            e = FleetParallelEnv(SCENARIO, duration_s=DURATION)
            e.reset(seed=seed + i)
            first, _ = e.reset()
            singles.append(np.stack([first[a] for a in e.possible_agents]))
        assert obs.shape == (n * len(e.possible_agents), *singles[0].shape[1:])
        np.testing.assert_array_equal(obs, np.concatenate(singles))
        assert not np.array_equal(singles[0], singles[1])  # not one episode copied n times
    finally:
        vec.close()
    with pytest.raises(ValueError, match="base_class must be 'gymnasium' or 'stable_baselines3', got 'sb'"):
        parallel_vector_env(1, SCENARIO, base_class="sb")


LOOP = textwrap.dedent("""
    import signal, sys, numpy as np
    # Ctrl-C raises here, as in a program started from a terminal: a test suite started in the
    # background (nohup, '&') passes SIGINT on ignored, and the loop would never see the signal
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from cohortsim.env.vector import vector_env
    vec = vector_env(2, "paper-3robots", duration_s=600.0, workers=2)
    vec.reset(seed=0)
    act = np.zeros((2, *vec.single_action_space.shape), dtype=np.float32)
    steps = 0
    try:
        while True:
            vec.step(act)
            steps += 1
            if steps == 20:
                print("running", flush=True)
    except KeyboardInterrupt:
        vec.close()
        print(f"stopped after {steps} steps", flush=True)
""")


@pytest.mark.heavy
def test_ctrl_c_stops_the_loop_and_no_worker_prints_a_traceback(tmp_path) -> None:  # noqa: ANN001
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-c", LOOP], cwd=tmp_path, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    assert proc.stdout.readline().strip() == "running"
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C sends: the whole group
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0 and time.monotonic() - t0 < 10.0, err
    assert out.startswith("stopped after ") and "Traceback" not in err, err
    gone = subprocess.run(["pgrep", "-g", str(proc.pid)], capture_output=True).returncode != 0
    assert gone  # no worker left behind


@pytest.mark.heavy
def test_the_docs_vector_env_example_runs() -> None:
    text = (ROOT / "docs" / "environments.md").read_text(encoding="utf-8")
    block = text.split("## Many worlds at once: vector envs", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    scope: dict = {}
    exec(compile(block, "docs/environments.md", "exec"), scope)  # noqa: S102 - our own docs
    assert scope["obs"].shape[0] == 4 and scope["sb3_env"].num_envs == 4 * 3
    scope["sb3_env"].close()
