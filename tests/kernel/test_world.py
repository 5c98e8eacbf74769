"""The World's own duties: its defaults, where it reads profiles from, its refusal of a
scheduler that contradicts the protocol, ``run``'s end and progress, and ``every``."""

from __future__ import annotations

import shutil

import pytest

import cohortsim as cs
from cohortsim.config.loading import with_changes
from cohortsim.core.errors import ConfigError
from cohortsim.kernel.world import World


@pytest.fixture(scope="module")
def sprint():
    return cs.load_scenario("fault-sprint")


def test_the_default_scheduler_is_the_auction_and_the_default_seed_the_scenarios(sprint):
    w = World(with_changes(sprint, {"seed": 7}))
    assert w.scheduler.name == "auction" and w.seed == 7
    assert World(sprint, seed=3).seed == 3


def test_run_stops_at_until_or_at_the_scenarios_end(sprint):
    w = World(sprint, "local", 0)
    w.run(until=2.5)
    assert w.env.now == 2.5
    w = World(with_changes(sprint, {"duration_s": 1.5}), "local", 0)
    w.run()
    assert w.env.now == 1.5


def test_progress_is_reported_a_hundred_times_by_default(sprint):
    w, seen = World(with_changes(sprint, {"duration_s": 2.0}), "local", 0), []
    w.run(progress=seen.append)
    assert seen == pytest.approx([0.02 * k for k in range(1, 101)])
    w, seen = World(sprint, "local", 0), []
    w.run(until=3.0, progress=seen.append, chunks=4)
    assert seen == pytest.approx([0.75, 1.5, 2.25, 3.0]) and w.env.now == 3.0


def test_a_run_in_chunks_is_the_run_in_one_go(sprint):
    sc = with_changes(sprint, {"duration_s": 12.0})
    whole, chunked = World(sc, "auction", 1), World(sc, "auction", 1)
    whole.run()
    chunked.run(progress=lambda t: None, chunks=9)
    assert cs.summarize(whole).to_dict() | {"wall_s": 0} == cs.summarize(chunked).to_dict() | {"wall_s": 0}


def test_profiles_are_read_from_base_dir_when_given(tmp_path, sprint):
    """A member's profile path is relative to ``base_dir`` if given, else to the scenario's."""
    src = cs.load_scenario("fault-sprint").fleet[0].profile
    (tmp_path / "devs").mkdir()
    shutil.copy(cs.config.loading.data_dir("devices") / f"{src}.yaml", tmp_path / "devs" / "mine.yaml")
    sc = with_changes(sprint, {"fleet.0.profile": "devs/mine.yaml"}, base_dir=tmp_path)
    w = World(sc, "local", 0, base_dir=tmp_path)
    assert w.devices[0].profile == World(sprint, "local", 0).devices[0].profile
    w = World(sc, "local", 0)  # the scenario's own base_dir
    assert w.devices[0].profile.name == World(sprint, "local", 0).devices[0].profile.name
    with pytest.raises(ConfigError, match="mine.yaml"):
        World(sc, "local", 0, base_dir=tmp_path / "elsewhere")


def test_every_calls_at_zero_then_each_interval_and_refuses_a_bad_interval(sprint):
    w, ticks = World(sprint, "local", 0), []
    w.scheduler_ctx.every(0.75, lambda: ticks.append(w.env.now))
    w.run(until=3.0)  # the tick due at 3.0 is not run: the run ends before it
    assert ticks == pytest.approx([0.0, 0.75, 1.5, 2.25])
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match=r"^interval_s must be > 0$"):
            w.scheduler_ctx.every(bad, lambda: None)
    w.scheduler_ctx.every(0.5, lambda: None)  # below 1 s is fine


class _Keeps(cs.Scheduler):
    """Keeps the context it is started with; bids like the local scheduler."""

    def start(self, ctx):
        self.ctx = ctx
        self.first_draw = ctx.rng.random()

    def bids(self, request, bidders):
        return [0.0 if b.is_host else float("inf") for b in bidders]


def test_a_scheduler_starts_with_its_own_stream_the_clock_and_the_offer_rule(sprint):
    from cohortsim.core.rng import Streams

    sc = with_changes(sprint, {"protocol.offer": "processor"})
    keeps = _Keeps()
    w = World(sc, keeps, 4)
    # the stream named after the scheduler, from the run's root seed (never the workload's)
    assert keeps.first_draw == Streams(4).py("scheduler", keeps.name).random()
    assert keeps.ctx.offer == "processor" and World(sprint, _Keeps(), 4).scheduler_ctx.offer == "device"
    w.run(until=1.25)
    assert keeps.ctx.now() == 1.25


class _FailsToStart(cs.Scheduler):
    def start(self, ctx):
        raise RuntimeError("no model file")

    def bids(self, request, bidders):
        return [0.0 for _ in bidders]


def test_a_scheduler_that_fails_to_start_is_named_with_its_line(sprint):
    from cohortsim.protocol.registry import SchedulerError

    with pytest.raises(SchedulerError) as info:
        World(sprint, _FailsToStart(), 0)
    line = _FailsToStart.start.__code__.co_firstlineno + 1
    assert str(info.value) == (f"scheduler '_FailsToStart' ({__name__}._FailsToStart) failed in start() at "
                               f"{__file__}:{line} in start(): RuntimeError: no model file")


def test_a_scheduler_is_told_the_fleet_and_every_pipeline_as_configured(sprint):
    """The context's fleet and pipelines are the scenario's, overrides applied: a chain that
    starts with a stage reading the previous stage's output still reads the host's frame."""
    sc = with_changes(sprint, {"fleet.laptop.role": "host", "fleet.laptop.pipelines": [
        {"name": "tail", "stages": ["clip_classify", "yolo"], "fps": 1.0, "latency_budget_s": 2.0,
         "input_bytes": {"yolo": 1234}, "output_bytes": 77, "fps_goal": 0.5}],
        "timeline_bin_s": 2.5})
    keeps = _Keeps()
    w = World(sc, keeps, 0)
    fleet = keeps.ctx.fleet
    assert [(f.id, f.index, f.role, f.profile) for f in fleet] == [
        ("husky", 0, "host", "husky"), ("jackal", 1, "host", "jackal"), ("spot", 2, "host", "spot"),
        ("laptop", 3, "host", "linux-laptop")]
    husky = w.by_id["husky"].placement["clip_vision"]
    facts = fleet[0].stages["clip_vision"]
    assert (facts.processor, facts.mean_s, facts.slots, facts.dyn_power_w) == (
        husky.processor, husky.mean_s, husky.slots, husky.dyn_power_w)
    assert husky.processor == "gpu"
    (tail,) = [p for p in keeps.ctx.pipelines if p.host == "laptop"]
    assert (tail.name, tail.stages, tail.fps, tail.budget_s) == ("tail", ("clip_classify", "yolo"), 1.0, 2.0)
    assert (tail.input_bytes, tail.from_host, tail.output_bytes) == ((4_096, 1234), (True, True), 77)
    stats = next(s.stats for s in w.sources if s.pipeline == "tail")
    assert (stats.fps_goal, stats.bin_s) == (0.5, 2.5)
    clip = next(p for p in keeps.ctx.pipelines if (p.host, p.name) == ("husky", "clip"))
    assert (clip.from_host, clip.output_bytes) == ((True, True, False), 64)


def test_the_telemetry_a_scheduler_reads_says_who_is_up(sprint):
    """fault-sprint: husky crashes at 10 s and the laptop joins only at 15 s."""
    keeps = _Keeps()
    w = World(sprint, keeps, 0)
    w.run(until=11.5)
    up = {dev: row["up"] for dev, row in keeps.ctx.telemetry.items()}
    assert up == {"husky": False, "jackal": True, "spot": True, "laptop": False}
    assert set(keeps.ctx.telemetry["jackal"]) == {
        "battery_horizon_s", "soc", "power_w", "temp_c", "cpu", "gpu", "ram", "queue", "rssi_dbm",
        "rtt_ms", "x_m", "y_m", "up"}
