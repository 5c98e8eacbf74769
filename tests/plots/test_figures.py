"""The figures that explain a run: the latency breakdown's arithmetic, the events drawn with
their legend, and `run --out` / `plot` writing them for a run folder."""

from __future__ import annotations

import numpy as np
import pytest

import cohortsim as cs
from cohortsim.plots import run_data
from cohortsim.plots.breakdown import FrameTimes, breakdown, breakdown_figure
from cohortsim.plots.events import event_class, legend_handles
from cohortsim.plots.fleet_map import fleet_map_figure
from cohortsim.plots.phase_timeline import bin_for, phase_timeline_figure
from cohortsim.plots.timeline import timeline_figure
from tests.clirun import run_cli


def _row(fid, t_req, t_start, wait, service, transfer, outcome="done", host="h", pipeline="p"):  # noqa: ANN001, ANN202
    return {"frame_id": fid, "host": host, "pipeline": pipeline, "t_request": t_req, "t_start": t_start,
            "queue_wait_s": wait, "service_s": service, "transfer_s": transfer, "outcome": outcome}


def test_the_breakdown_sums_each_frames_stages_then_averages_frames():
    rows = [  # frame 1: two stages; frame 2: one stage; a lost stage counts for nothing
        _row(1, 0.0, 0.5, 0.2, 0.3, 0.1), _row(1, 0.8, 1.0, 0.0, 0.4, 0.15),
        _row(2, 2.0, 2.3, 0.1, 0.2, 0.0), _row(2, 2.5, 2.5, 0.0, 0.0, 0.0, outcome="lost"),
    ]
    got = breakdown(rows)[("h", "p")]
    # bid window = t_start - t_request - wait - transfer: frame 1 0.2 + 0.05, frame 2 0.2
    # a trace without the phase columns (written before them) shows the service as the kernels
    assert got == pytest.approx({"bid_window_s": (0.25 + 0.2) / 2, "transfer_s": (0.25 + 0.0) / 2,
                                 "queue_wait_s": (0.2 + 0.1) / 2, "deserialize_s": 0.0, "pre_s": 0.0,
                                 "kernel_s": (0.7 + 0.2) / 2, "post_s": 0.0, "serialize_s": 0.0})
    strings = [{k: str(v) for k, v in r.items()} for r in rows]  # as csv.DictReader gives them
    assert breakdown(strings)[("h", "p")] == pytest.approx(got)


def test_the_breakdown_over_time_bins_frames_by_their_first_call_and_leaves_empty_bins_empty():
    rows = [  # frame 1 starts at 0.5 s (its second stage at 10.2 s still counts in bin 0)
        _row(1, 0.5, 0.7, 0.1, 0.3, 0.0), _row(1, 10.2, 10.2, 0.2, 0.4, 0.0),
        _row(2, 9.0, 9.1, 0.0, 0.2, 0.1),  # bin 0 too: the mean of frames 1 and 2
        _row(3, 25.0, 25.0, 0.5, 1.0, 0.0),  # bin 2; bin 1 has no frame
        _row(4, 3.0, 3.0, 0.0, 0.1, 0.0, pipeline="q"),
    ]
    frames = FrameTimes.from_trace(rows)
    got = frames.over_time(10.0)
    starts, parts = got[("h", "p")]
    assert list(starts) == [0.0, 10.0, 20.0]
    assert parts["queue_wait_s"][0] == pytest.approx((0.3 + 0.0) / 2)
    assert parts["kernel_s"][0] == pytest.approx((0.7 + 0.2) / 2)
    assert np.isnan(parts["queue_wait_s"][1]) and parts["queue_wait_s"][2] == pytest.approx(0.5)
    assert list(got[("h", "q")][0]) == [0.0, 10.0, 20.0]  # every series spans the same bins
    # the mean over time and the breakdown's mean are one computation
    assert frames.mean() == breakdown(rows)
    with pytest.raises(ValueError, match="bin_s must be > 0, got 0.0"):
        frames.over_time(0.0)


def test_the_bin_is_the_smallest_round_one_within_eighty_bins():
    assert [bin_for(d) for d in (20.0, 80.0, 81.0, 600.0, 4200.0, 1e6)] == [1.0, 1.0, 2.0, 10.0, 60.0, 300.0]


def test_the_latency_over_time_figure_has_a_panel_per_pipeline_and_host(battery_run):
    summary = battery_run.to_dict()
    fig = phase_timeline_figure(summary, FrameTimes.from_trace(battery_run.trace))
    axes = fig.axes
    assert [a.get_title() for a in axes] == ["husky / clip", "jackal / clip", "spot / clip",
                                            "husky / sam", "jackal / sam", "spot / sam"]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[:3] == ["bid window (call, bids, award)", "input transfer", "executor wait"]
    assert "kernels (GPU or CPU)" in labels and "latency budget" in labels


def test_the_breakdown_shows_a_callbacks_phases_and_they_add_up_to_its_service():
    """On the callback model each stage's phases (deserialize, pre, kernels, post, serialize)
    sum to its service; the breakdown's phases, summed, are the mean service per frame."""
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": 30.0})
    rows = cs.run(sc, "auction", seed=1, trace=True).trace
    done = [r for r in rows if r["outcome"] == "done"]
    assert len(done) > 500
    for r in done:
        phases = [r[p] for p in ("deserialize_s", "pre_s", "kernel_s", "post_s", "serialize_s")]
        assert min(phases) >= 0.0 and sum(phases) == pytest.approx(r["service_s"], abs=1e-12)
    parts = breakdown(rows)[("spot", "sam")]
    frames = {r["frame_id"] for r in done if (r["host"], r["pipeline"]) == ("spot", "sam")}
    service = sum(r["service_s"] for r in done if r["frame_id"] in frames) / len(frames)
    phases = [parts[p] for p in ("deserialize_s", "pre_s", "kernel_s", "post_s", "serialize_s")]
    assert sum(phases) == pytest.approx(service)
    assert parts["pre_s"] > 0 and parts["post_s"] > 0 and parts["kernel_s"] > 0


def test_every_event_kind_has_a_style_and_the_legend_lists_what_is_shown():
    kinds = ["fail:fail", "fail:random", "fail:battery", "repair", "join", "leave",
             "leave:out-of-range", "join:in-range"]
    assert [event_class(k) for k in kinds] == ["crash", "crash", "battery", "repair", "join", "leave",
                                               "out", "back"]
    assert [h.get_label() for h in legend_handles({"back", "crash"})] == ["crash", "back in range"]


def _battery_scenario():  # noqa: ANN202 - a Scenario
    return cs.with_changes(cs.load_scenario("jackal-battery-dies"), {
        "duration_s": 30.0, "fleet.jackal.battery.capacity_wh": 0.25, "timeline_bin_s": 2.0,
        "faults.scheduled": [{"at_s": 14.5, "kind": "join", "device": "laptop"}]})


@pytest.fixture(scope="module")
def battery_run():
    """Jackal's pack of 0.25 Wh runs out at 14.3 s; the laptop joins at 14.5 s."""
    return cs.run(_battery_scenario(), "auction", seed=0, trace=True)


def test_timeline_and_fleet_map_mark_the_battery_cutoff_and_the_join(battery_run):
    summary = battery_run.to_dict()
    fig = timeline_figure(run_data(summary), None, "auction")
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "battery cutoff" in labels and "join" in labels and "crash" not in labels
    husky_fps, jackal_fps = fig.axes[0], fig.axes[1]  # husky, jackal, spot on the first row
    # a 30 s run: the time axis is in seconds, and each event line is named by its device
    assert fig.axes[4].get_xlabel() == "time (s)"
    assert any(abs(line.get_xdata()[0] - 14.330376) < 1e-6 for line in jackal_fps.get_lines()
               if len(line.get_xdata()) == 2 and line.get_xdata()[0] == line.get_xdata()[1])
    assert sorted(t.get_text() for t in jackal_fps.texts) == ["jackal", "laptop"]
    assert [t.get_text() for t in husky_fps.texts] == ["laptop"]  # the executor, in every column
    # goal and budget are named on the right-hand axis, outside the data; one latency range
    (goal_axis,) = husky_fps.child_axes
    assert [t.get_text() for t in goal_axis.get_yticklabels()] == ["sam goal 2", "clip goal 4"]
    assert [t.get_text() for t in fig.axes[3].child_axes[0].get_yticklabels()] == ["budget 1.8 s"]
    assert len({ax.get_ylim() for ax in fig.axes[3:6]}) == 1
    fig = fleet_map_figure(summary)
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts == ["husky", "jackal", "spot", "laptop", "access point", "battery cutoff", "join",
                     "down, or not in the fleet"]


def test_the_fleet_map_lists_only_what_occurs_and_fans_out_events_at_one_place():
    summary = cs.run(cs.load_scenario("fault-sprint"), "auction", seed=0, duration_s=60).to_dict()
    fig = fleet_map_figure(summary)
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    # ad hoc: no access point; husky is down 10-25 s and the laptop outside the fleet
    assert texts == ["husky", "jackal", "spot", "laptop", "crash", "join", "leave",
                     "down, or not in the fleet"]
    ax = fig.axes[0]
    fig.canvas.draw()
    # husky (static at 20, 20) crashes and rejoins there: two markers side by side, 13 points apart
    marks = [c for c in ax.collections if c.get_offsets().shape == (1, 2)]
    at_husky = sorted(c.get_offset_transform().transform(c.get_offsets())[0][0] for c in marks
                      if tuple(c.get_offsets()[0]) == (20.0, 20.0))
    assert len(at_husky) == 2 and at_husky[1] - at_husky[0] == pytest.approx(13 * fig.dpi / 72)
    quiet = cs.run(cs.load_scenario("paper-3robots"), "local", seed=0, duration_s=30).to_dict()
    fig = fleet_map_figure(quiet)
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["husky", "jackal", "spot", "access point"]
    assert fig.legends[0].get_title().get_text() == "devices (marker; colour = RSSI) and access point"


def test_the_breakdown_figure_has_a_bar_per_pipeline_and_the_budget(battery_run):
    summary = battery_run.to_dict()
    fig = breakdown_figure(summary, battery_run.trace)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == [
        "husky / clip", "husky / sam", "jackal / clip", "jackal / sam", "spot / clip", "spot / sam"]
    # bid window, transfer, executor wait and the callback's five phases
    assert len(ax.patches) == 8 * 6
    assert "executor wait" in [t.get_text() for t in fig.legends[0].get_texts()]


def test_the_channel_figure_draws_each_bin_the_budget_and_the_events(battery_run):
    from cohortsim.plots.channel import channel_figure

    summary = battery_run.to_dict()
    ch = summary["timeline"]["channel"]
    fig = channel_figure(run_data(summary))
    ax_u, ax_q = fig.axes
    util = next(line for line in ax_u.get_lines() if len(line.get_xdata()) == len(ch["utilisation"]))
    assert list(util.get_ydata()) == pytest.approx([100 * u for u in ch["utilisation"]])
    assert list(util.get_xdata()) == pytest.approx([(k + 0.5) * 2.0 for k in range(15)])  # seconds
    assert ax_q.get_xlabel() == "time (s)"
    assert "1.8 s latency budget" in [t.get_text() for t in ax_q.texts]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[:3] == ["Auction", "mean over the bin", "peak within the bin"]
    assert {"battery cutoff", "join"} <= set(labels)
    assert fig.legends[0].get_title().get_text() == "scheduler, queue, events"
    assert ax_q.get_ylim()[1] >= 1.15 * 1.8  # the budget's label sits below the top edge
    quiet = run_data(cs.run("paper-3robots", "auction", seed=0, duration_s=20).to_dict())
    assert channel_figure(quiet).legends[0].get_title().get_text() == "scheduler, queue"  # no events
    del summary["timeline"]["channel"]  # a summary written before the channel was recorded
    with pytest.raises(ValueError, match="no run in these results has the channel series"):
        channel_figure(run_data(summary))


def test_run_out_writes_the_figures_and_plot_redraws_a_run_folder(tmp_path):
    out = tmp_path / "run"
    p = run_cli("run", "fault-sprint", "--duration", "20", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().endswith("command.txt and the figures channel, fleet-map, latency-breakdown, "
                                     "latency-over-time, timeline (PNG + SVG)")
    names = {"timeline", "fleet-map", "latency-breakdown", "latency-over-time", "channel"}
    assert {f.name for f in out.iterdir()} >= {f"{n}.{e}" for n in names for e in ("png", "svg")}
    for f in out.glob("*.png"):
        f.unlink()
    p = run_cli("plot", str(out))
    assert p.returncode == 0 and p.stdout.strip() == f"wrote 10 files to {out}"
    p = run_cli("plot", str(tmp_path))
    assert p.returncode == 2 and "give a folder written by `cohortsim compare --out` or `cohortsim run --out`" in p.stderr


@pytest.mark.slow  # 14 s of GIF frames; in make test-slow
def test_replay_writes_one_gif_frame_per_bin_and_names_the_events(tmp_path):
    from PIL import Image

    from cohortsim.plots.replay import flows, replay_figure_frames

    out = tmp_path / "run"
    p = run_cli("run", "fault-sprint", "--duration", "20", "--set", "timeline_bin_s=2", "--out", str(out))
    assert p.returncode == 0, p.stderr
    p = run_cli("replay", str(out), "--fps", "5")
    assert p.returncode == 0 and p.stdout.strip() == f"wrote {out / 'replay.gif'} (10 frames)"
    with Image.open(out / "replay.gif") as gif:
        assert gif.n_frames == 10 and gif.size == (640, 480)
    import csv
    import json

    summary = json.loads((out / "summary.json").read_text())
    rows = list(csv.DictReader((out / "trace.csv").open()))
    moved = flows(rows, 2.0)
    assert sum(sum(c.values()) for c in moved.values()) == sum(r["outcome"] == "done" for r in rows)
    fig, draw, frames = replay_figure_frames(summary, rows, max_frames=4)  # 10 bins thinned to every 3rd
    assert frames == [0, 3, 6, 9]
    draw(5)  # from bin 5 (t = 10 s, the crash) over three bins: to 16 s, the laptop's join too
    ax = fig.axes[0]
    assert ax.get_title().endswith("t = 10-16 s   husky fail:fail, laptop join")
    # husky crashed (down); the laptop has not joined yet (absent, not down)
    said = {t.get_text().split("\n")[0] for t in ax.texts}
    assert {"husky (down)", "laptop (absent)", "jackal", "spot"} <= said
    # the work moved is drawn as arrows, host to executor, and a colour bar and a legend explain it
    arrows = [a for a in ax.texts if getattr(a, "arrow_patch", None) is not None]
    assert arrows and all(a.arrow_patch.get_arrowstyle().__class__.__name__ == "CurveFilledB" for a in arrows)
    assert any("RSSI" in a.get_ylabel() for a in fig.axes[1:])  # the colour bar
    assert "stages moved, host to executor" in [t.get_text() for t in fig.legends[0].get_texts()]
    draw(0)
    assert "laptop (absent)" in {t.get_text().split("\n")[0] for t in ax.texts}
    p = run_cli("replay", str(tmp_path))
    assert p.returncode == 2 and "summary.json not found" in p.stderr


def _training_log(n: int = 4) -> list[dict]:
    return [{"update": k + 1, "success_rate_a": 0.1 * k, "success_rate_clip": 0.2, "success_rate_sam": 0.5,
             "miss_rate": 0.6, "energy_w_a": 50.0 + k, "mean_reward_a": float(k), "lambda_deadline": 0.1 * k,
             "lambda_energy_a": 0.0, "lambda_miss_sam": 0.05 * k} for k in range(n)]


def test_the_constraints_figure_draws_each_quantity_against_its_limit():
    from cohortsim.plots.training import constraints_figure

    fig = constraints_figure(_training_log(), ["a"], 0.4, {"sam": 0.3}, {"a": 100.0})
    ax_r, ax_p, ax_m, ax_e = fig.axes
    assert [t.get_text() for t in ax_p.get_legend().get_texts()] == ["clip", "sam"]
    lines = {line.get_label(): line for line in ax_m.get_lines()}
    assert list(lines["limit (all frames)"].get_ydata()) == [40, 40]
    assert list(lines["limit (sam)"].get_ydata()) == pytest.approx([30, 30])
    assert list(lines["sam"].get_ydata()) == pytest.approx([50] * 4)  # missed = 1 - success
    assert list(lines["all frames"].get_ydata()) == pytest.approx([60] * 4)
    energy = {line.get_label(): line for line in ax_e.get_lines()}
    assert list(energy["a"].get_ydata()) == pytest.approx([0.50, 0.51, 0.52, 0.53])
    floored = constraints_figure(_training_log(), ["a"], 0.4, {}, {}, {"a": 0.75})
    success = {line.get_label(): line for line in floored.axes[0].get_lines()}
    assert list(success["floor (a)"].get_ydata()) == pytest.approx([25, 25])  # 1 - the host's miss limit


def test_the_loss_figure_draws_the_cost_critic_beside_the_critic():
    from cohortsim.plots.training import loss_figure

    log = [r | {"critic_loss": 1.0 / (r["update"]), "cost_critic_loss": 2.0, "actor_loss_a": 0.0}
           for r in _training_log()]
    ax = loss_figure(log, ["a"]).axes[1]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["critic loss", "cost critic loss"]


def test_a_dual_that_never_moves_is_dashed_and_says_so():
    from cohortsim.plots.training import reward_figure

    fig = reward_figure(_training_log(), ["a"])
    labels = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
    assert labels == ["deadline", "energy_a (0 throughout)", "miss_sam"]


def test_the_energy_figure_tells_coinciding_schedulers_apart_and_keeps_the_legend_below():
    from cohortsim.experiments.compare import compare
    from cohortsim.plots.bars import energy_figure

    data = compare(cs.load_scenario("paper-3robots"), ["local", "auction", "ga"], [0], duration_s=30).to_dict()
    fig = energy_figure(data)
    husky = fig.axes[0]
    # (the dash pattern itself: get_linestyle() calls every custom pattern '--')
    styles = [(line.get_color(), line._unscaled_dash_pattern, line.get_linewidth()) for line in husky.get_lines()]
    assert len({s[1] for s in styles}) == 3  # a dash style per scheduler, not only a colour
    assert styles[0][2] > styles[1][2]  # the solid first line is wide, underneath the others
    assert husky.get_xlabel() == "time (s)"
    # one SoC range for every robot, so the slopes compare; the seed on every panel, and the bars
    # say what they average
    assert len({ax.get_ylim() for ax in fig.axes[:3]}) == 1 and fig.axes[0].get_ylim()[1] == 101.0
    lowest = min(100 * min(r[0]["timeline"]["devices"][h]["soc"]) for r in data["results"].values()
                 for h in ("husky", "jackal", "spot"))
    assert lowest - 7.0 <= fig.axes[0].get_ylim()[0] < lowest
    assert [ax.get_title() for ax in fig.axes[:3]] == [f"{h}: SoC at seed 0" for h in ("Husky", "Jackal", "Spot")]
    assert fig.axes[3].get_title() == "compute energy, seed 0 (paper Table I)"
    fig.canvas.draw()
    legend = fig.legends[0].get_window_extent()
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["Baseline (local)", "Auction", "GA"]
    assert all(legend.y1 < ax.get_window_extent().y0 for ax in fig.axes)  # below every panel


def test_the_dual_legend_sits_beside_its_panel_and_epochs_tick_in_whole_numbers():
    from cohortsim.plots.training import offline_figure, reward_figure

    fig = reward_figure(_training_log(), ["a"])
    fig.canvas.draw()
    duals = fig.axes[-1]
    assert duals.get_legend().get_window_extent().x0 > duals.get_window_extent().x1  # off the curves
    offline = [{"phase": "A", "epoch": k, "loss": 1.0 / (k + 1), "train_agreement": 0.69 + 0.003 * k}
               for k in range(5)]
    fig = offline_figure(offline)
    fig.canvas.draw()
    for ax in fig.axes:
        ticks = [t for t in ax.get_xticks() if ax.get_xlim()[0] <= t <= ax.get_xlim()[1]]
        assert ticks == [0, 1, 2, 3, 4]
    # agreement from 69 % to 70.2 %: the axis spans whole tens around it, not the 1.2 points
    assert fig.axes[1].get_ylim() == (60.0, 80.0)
    # the agreement is with the scheduler that made the dataset
    assert fig.axes[1].get_title() == "Phase A: agreement on the training rows (%)\nwith the logged winners"
    assert offline_figure(offline, "time_sharing:TimeSharing").axes[1].get_title() == (
        "Phase A: agreement on the training rows (%)\nwith time_sharing:TimeSharing")


def test_the_success_figure_says_when_its_runs_are_not_the_papers_and_shows_whiskers_below_zero():
    from cohortsim.experiments.compare import compare
    from cohortsim.plots.bars import success_figure

    data = compare(cs.load_scenario("paper-3robots"), ["local", "auction"], [0, 1], duration_s=30).to_dict()
    fig = success_figure(data)
    ax = fig.axes[0]
    assert ax.get_title().endswith("mean of 2 seeds, whiskers = 95 % CI; these runs are 0.5 min, the paper's 70")
    assert "paper (Fig. 8, 70 min)" in [t.get_text() for t in fig.legends[0].get_texts()]
    assert ax.get_ylim()[0] == 0 or min(r["success_pct"] - r["success_ci95_pct"] for r in data["table"]) < 0
    # a wide interval on a low mean reaches below 0: the axis follows it instead of cutting it off
    for row in data["table"]:
        row["success_pct"], row["success_ci95_pct"] = 50.0, 1.0
    assert success_figure(data).axes[0].get_ylim() == (0.0, 100.0)
    data["table"][0]["success_pct"], data["table"][0]["success_ci95_pct"] = 3.0, 10.0
    assert success_figure(data).axes[0].get_ylim() == (-9.0, 100.0)


def test_a_long_timeline_merges_bins_exactly():
    from cohortsim.plots.timeline import MAX_POINTS, merged

    fps = [4.0, 2.0, 0.0, 3.0, 1.0]
    lat = [1.0, 4.0, 9.9, 2.0, 5.0]  # the 9.9 of a bin with no frame is not a latency
    f, lat_k = merged(fps, lat, 2)
    assert list(f) == [3.0, 1.5, 1.0]  # the mean FPS over each pair of bins; the last bin alone
    assert list(lat_k) == pytest.approx([(4 * 1 + 2 * 4) / 6, 2.0, 5.0])  # weighted by frames
    f, lat_k = merged([0.0, 0.0], [1.0, 1.0], 2)
    assert list(f) == [0.0] and np.isnan(lat_k[0])
    f, lat_k = merged(fps, lat, 1)  # no merging: the series itself, no latency without frames
    assert list(f) == fps and list(lat_k[[0, 1, 3, 4]]) == [1.0, 4.0, 2.0, 5.0] and np.isnan(lat_k[2])
    # 70 minutes of 10 s bins (420) are drawn in 4-bin points: at most MAX_POINTS a line
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": 4200.0 / 14, "timeline_bin_s": 10.0 / 14})
    data = compare_data(sc)
    fig = timeline_figure(data, "local", "auction")
    lines = [ln for ln in fig.axes[0].get_lines() if len(ln.get_xdata()) > 2]
    assert lines and all(len(ln.get_xdata()) <= MAX_POINTS for ln in lines)
    assert max(len(ln.get_xdata()) for ln in lines) == 105  # 420 bins in groups of 4
    assert fig.axes[0].get_ylabel() == f"achieved FPS (per {4 * 10.0 / 14:g} s)"


def compare_data(sc):  # noqa: ANN001, ANN201
    from cohortsim.experiments.compare import compare

    return compare(sc, ["local", "auction"], [0]).to_dict()


def test_the_fleet_map_greys_positions_without_a_link_and_names_the_seed(battery_run):
    """Jackal's battery dies at 14.3 s: from then on its positions have no link, and are drawn
    in the colour bar's grey, not in the colour of the weakest RSSI."""
    from matplotlib.colors import to_rgba

    from cohortsim.plots.fleet_map import fleet_map_figure

    summary = battery_run.to_dict()
    fig = fleet_map_figure(summary)
    ax = fig.axes[0]
    assert "(seed 0)" in ax.get_title()
    d = summary["timeline"]["devices"]["jackal"]
    up = d["up"]
    jackal = next(c for c in ax.collections if c.get_array() is not None
                  and [tuple(o) for o in c.get_offsets()] == list(zip(d["x_m"], d["y_m"], strict=True)))
    colours = jackal.to_rgba(jackal.get_array())  # what the colour map draws for each position
    grey = to_rgba("lightgrey")
    assert not all(up) and len(colours) == len(up)
    assert all((tuple(c) == grey) == (not u) for c, u in zip(colours, up, strict=True))


def test_a_comparison_draws_one_fleet_map_unless_the_schedulers_events_differ(battery_run):
    """Movement is the same under every scheduler; events need not be (Jackal's pack dies at a
    different time under local than under the auction)."""
    from cohortsim.plots import fleet_maps

    auction = battery_run.to_dict()
    local = cs.run(_battery_scenario(), "local", seed=0).to_dict()
    assert local["events"] != auction["events"]
    assert [m[0] for m in fleet_maps({"local": [local], "auction": [auction]})] == [
        "fleet-map-local", "fleet-map-auction"]
    ((stem, drawn, title),) = fleet_maps({"auction": [auction], "again": [auction]})
    assert (stem, drawn, title) == ("fleet-map", auction, "every scheduler (same movement and events)")
    assert fleet_map_figure(drawn, title).axes[0].get_title().startswith(
        "jackal-battery-dies / every scheduler (same movement and events) (seed 0)")
    assert [m[0] for m in fleet_maps({"auction": [auction]})] == ["fleet-map-auction"]
