"""Why each surviving mutant of ``make mutation`` is not a missing test: the rules that
``tools/mutation_survivors.py`` attaches to the survivors it lists.

A rule is (function, pattern, reason): it explains a survivor of ``function`` (the dotted name
the survivors list uses) whose added or removed lines match the regular expression ``pattern``
("" matches any). The first rule that matches wins. Keep each reason specific: what the mutant
changes, and why no run can tell it from the original.
"""

from __future__ import annotations

import re

_FALSY = "Only tested for truth: None reads as False."

RULES: list[tuple[str, str, str]] = [
    # --- once marked "pragma: no mutate" in the source; the reasons live here now ---
    ("cohortsim.config.trace._from_csv", r"newline=|encoding=|\.open\(",
     "csv's own advice for its files and UTF-8 whatever the locale: on these files (plain "
     "numbers and ids, \\n line ends) the defaults read the same rows."),
    ("cohortsim.config.trace.read_trace", r"strict=",
     "The three columns of one table have equal lengths, so zip's strictness never decides."),
    ("cohortsim.kernel.neighbours.x.NeighbourGrid.__init__", r"span_|thin|area|_cell|_rings",
     "Sizes the search (cell size, ring count): another size visits other cells but returns the "
     "same k nearest, which the test checks against a scan of the whole fleet."),
    ("cohortsim.kernel.neighbours.x.NeighbourGrid.nearest",
     r"range\(self\._rings|cells\.get\(|len\(found\)|nsmallest|kth|self\._cell\) \*\* 2",
     "When the ring search stops: a later stop looks at more cells for the same k nearest (the "
     "test compares with a scan of the whole fleet); ties are broken by device index either way."),
    ("cohortsim.kernel.bid_window.x.BidWindow.__init__", r"_tick = |_grid|_near",
     "The first call starts the first neighbour table, so these starting values are never read."),
    ("cohortsim.kernel.bid_window.x.BidWindow._candidates", r"self\._tick = |_near\.get|_near\[host\.index\] =",
     "A per-tick cache of each host's neighbours: a miss builds the same list again."),
    ("cohortsim.kernel.trace.x.CsvSink.__init__", r"newline=|encoding=|\.open\(",
     "The trace holds numbers, ids and \\n line ends: the defaults write the same bytes."),
    ("cohortsim.kernel.trace.x.ListSink.records", r"strict=",
     "Every row has one value per column, so zip's strictness never decides."),
    ("cohortsim.kernel.frames.run_frame", r"frame\.backoff_s = None",
     "`backoff_s` is read only as true or false: None is as 0."),
    ("cohortsim.kernel.frames.run_frame", r"Interrupt\(None\)",
     "Once the winner is known the handler reads only Cause.HOST_DOWN from a cause: any other "
     "cause (None included) re-auctions the stage the same way."),
    ("cohortsim.kernel.network.x.Network.__init__", r"ap_pos|_tick = |_ap_links|_links|_routes",
     "The first reading starts the first link table, so these starting values are never read; "
     "ap_pos is read only in access-point topology, where the scenario always gives it."),
    ("cohortsim.models.radio.x.ShadowingProcess.__init__", r"_sigma",
     "Only a shortcut: with sigma 0 the walk stays at 0 anyway."),
    ("cohortsim.models.compute.x.Sampler.__init__", r"_samples|_mu|_sigma|kind = ",
     "Defaults that every kind of distribution overwrites before a draw (`__call__` takes every "
     "other kind for empirical)."),
    ("cohortsim.models.mobility.x.WaypointPath.__init__", r"_last_t = |_last = ",
     "A one-entry cache of the last query: any start that is not a queried time makes the first "
     "query compute its position."),
    ("cohortsim.models.mobility.x.WaypointPath._leg_at", r"i > 0|legs\[i\]\.t0|legs\[i\]\.t1",
     "Which of two legs that meet at t answers a query at exactly t: both give the same position."),
    ("cohortsim.core.errors.format_validation_error", r"known = None|show_input = None",
     _FALSY),
    ("cohortsim.core.errors.did_you_mean", r"n=",
     "Only the first close match is read."),
    # --- flags and sentinels whose mutant is read the same way ---
    ("cohortsim.kernel.frames.run_frame", r"frame\.pending = None",
     "`pending` is only tested for truth: None reads as False."),
    ("cohortsim.kernel.frames.x.Frame.__init__", r"self\.(pending|backoff_s) = None",
     "Only tested for truth (`if frame.backoff_s`, `not self.pending`): None reads as False / 0."),
    ("cohortsim.kernel.frames.x.Frame.__init__", r"self\.proc: .* = \"\"",
     "`proc` is set by the source right after the frame is made, before anything can interrupt it."),
    ("cohortsim.kernel.frames.serve", r"started = None",
     _FALSY),
    ("cohortsim.kernel.network.x.Network.transfer", r"on_air = None",
     _FALSY),
    ("cohortsim.kernel.bid_window.x.BidWindow.call", r"missing = None",
     _FALSY),
    ("cohortsim.kernel.bid_window.x.BidWindow.call", r"host_place = \"\"",
     "Only compared with None (`host_place is not None` counts the award message): \"\" is not None either, "
     "and the host's entry is already left out when its route is down."),
    ("cohortsim.kernel.faults.join", r"hold_down = None",
     _FALSY),
    ("cohortsim.config.loading.resolve_scenario_path", r"exists = None",
     _FALSY),
    ("cohortsim.models.mobility.x.RandomWaypoint.__init__", r"_moving = None",
     _FALSY),
    ("cohortsim.kernel.network.x.Network.__init__", r"_asked = (None|-2\.0)",
     "A memo of the last clock reading: any starting value that is not a time the run asks at "
     "(times are >= 0) makes the first question compute its tick. (+1.0 is killed: a first question at 1 s.)"),
    ("cohortsim.kernel.network.x.Network.tick", r"self\._asked = None",
     "The memo of the last clock reading: without it every question computes its tick again, to the same value."),
    ("cohortsim.kernel.frames.x.StagePath.__init__", r"self\.trace: .* = \"\"",
     "The World sets `trace` (its sink or None) right after making the path, before any stage runs."),
    ("cohortsim.models.mobility.x.WaypointPath.state", r"_last_t = None",
     "A one-entry cache of the last query: without it the position is computed again, to the same value."),
    ("cohortsim.models.mobility.x.RandomWaypoint.__init__", r"_prev = None",
     "The previous leg is read only for a query behind the current leg's start; the first leg starts at "
     "t = 0, so no query is behind it until a second leg has replaced `_prev`."),
    ("cohortsim.models.mobility.x.RandomWaypoint.__init__", r"Leg\(1\.0, 0\.0",
     "The starting leg is a pause at the start point: its start time is never read (queries at t >= 0 "
     "all return the start point, whatever the leg's t0)."),
    ("cohortsim.config.loading.load_device", r"key = \"\"",
     "Reached only when the file cannot be stat'ed: read_yaml then raises before the key is used."),
    # --- caches: a miss recomputes the same value ---
    ("cohortsim.kernel.network.x.Network._shadowing", "",
     "The per-link shadowing cache: a miss makes a fresh process on the same named random stream, which "
     "walks to the same value at the same time (costly, not different)."),
    # --- the same lock released either way ---
    ("cohortsim.kernel.frames.serve", r"if started and turn is None",
     "A started stage that had waited holds a granted turn: `cancel` of a granted turn releases the "
     "server, as `release` does. (The other mutant, `turn is not None`, is killed in tests/kernel/test_serve.py.)"),
    ("cohortsim.kernel.network.x.Network.transfer", r"if on_air and turn is None",
     "A transfer that went on air after waiting holds a granted turn: `cancel` of a granted turn releases "
     "the channel, as `release` does."),
    # --- unreachable by construction ---
    ("cohortsim.kernel.frames.run_frame", r"outcome = |return",
     "Unreachable: a frame finds its host gone only by a HOST_DOWN interrupt, because a host's crash "
     "interrupts each frame it hosts at that instant and a frame's interrupt is handled before the next "
     "crash's event. The branch is the safe ending if that ever changes."),
    ("cohortsim.kernel.frames.locate_input", r"return i, \(host if",
     "Unreachable for the same reason as run_frame's host-gone branch: a frame never looks for its input "
     "after its host went down without being told (HOST_DOWN)."),
    ("cohortsim.kernel.frames.x.Frame.interrupt", "",
     "The one-outstanding-interrupt guard: no two interrupts are raised for a frame before the first is "
     "handled (each crash runs in its own event; the first interrupt is urgent and handled before the "
     "next crash). tests/kernel/test_failure_paths.py checks two losses at one instant reach a frame once."),
    ("cohortsim.kernel.frames.x.StagePath.stage_lost", "",
     "A lost stage of a chain always has its winner (it is lost on the device that had it): the empty "
     "executor is for the final result, whose loss writes no trace row."),
    ("cohortsim.kernel.frames.return_result", r"Interrupt\(None\)",
     "The frame's handler reads only HOST_DOWN from a cause once the result's holder is known."),
    ("cohortsim.kernel.frames.return_result", r"reauctions = 1",
     "Would differ only for a frame whose result fails to get home twice; the result is given up after "
     "the first and the last stage runs again, so a second failure belongs to a second return."),
    ("cohortsim.config.loading._check_trace", r"or base_dir is not None",
     "For an absolute path, pathlib's `base_dir / path` is the path itself."),
    ("cohortsim.config.loading.validate_device", r"format_validation_error\(exc, None, DeviceProfile\)",
     "The data only names list members by id; a device profile has no list of members with ids, so its "
     "paths read the same without it."),
    ("cohortsim.config.documents.read_document", "",
     "The data only names list members by id; the documents' lists (rows, curves) have no ids, so "
     "their paths read the same without it."),
    # --- zips of equal lengths, defaults restated, case-insensitive names ---
    ("cohortsim.metrics.summary.channel_series", r"strict=|\(\)",
     "`strict` only matters for unequal lengths: the three series and the three totals always pair up."),
    ("cohortsim.kernel.telemetry.timeline_sampler", r"strict=|^\+\s+\):",
     "`strict` only matters for unequal lengths: the sampled series always pair up."),
    ("cohortsim.kernel.frames.x.FrameSource.run", r"gauss\(0\.0, \)",
     "`random.gauss`'s sigma defaults to 1.0."),
    ("cohortsim.models.radio.x.ShadowingProcess.at", r"pos = t \* self\._step",
     "Not equivalent: killed by tests/models/test_radio_parts.py's walk on a half-second grid, "
     "written after this run (the other tests' grids are 1 s, where t / 1 = t x 1)."),
    ("cohortsim.models.radio.x.ShadowingProcess.at", r"gauss\(0\.0, \)",
     "`random.gauss`'s sigma defaults to 1.0."),
    ("cohortsim.config.loading.read_yaml", r"encoding=",
     "Codec names are case-insensitive, and this machine's locale encoding is UTF-8 (encoding=None "
     "would differ on a machine whose locale is not)."),
    ("cohortsim.protocol.observation.x.BidderView.network", r"INF",
     "`float()` reads 'inf' in any case."),
    ("cohortsim.core.errors._discriminator", "",
     "Strips characters from the ends of pydantic's discriminator name ('kind', quoted): the added X's "
     "are never at its ends."),
    # --- limits at values no run reaches or where both sides agree ---
    ("cohortsim.kernel.network.x.Network._account", r"dt >= 0\.0",
     "With dt = 0 the integrals gain 0."),
    ("cohortsim.kernel.network.x.Network.direct_link", r"a\.id >= b\.id",
     "Two devices never share an id (the scenario refuses it), so `>=` is `>` here."),
    ("cohortsim.kernel.network.x.Network.route", r"a\.index <= b\.index",
     "`route` returns early for a device and itself, so the indices are never equal here."),
    ("cohortsim.kernel.network.x.Network.transfer", r"_queued_s >= self\._queued_peak",
     "At equality the peak is set to the value it already has."),
    ("cohortsim.kernel.network.x.Network.transfer", r"_on_air = 1",
     "One channel carries one transfer at a time (tests/kernel/test_serve.py checks it), so the count is "
     "0 before each one goes on air and `+= 1` is `= 1`. It differs only with several channels at once."),
    ("cohortsim.kernel.bid_window.x.BidWindow.call", r"rtt_s >= (window_s|wait)",
     "Equality of a continuous round-trip time with the window or the running maximum: both sides give "
     "the same wait."),
    ("cohortsim.kernel.bid_window.x.BidWindow.call", r"\(src is host\) and False",
     "When the input is on the host, the route from it is the route to the host, which the table "
     "computes once per tick: the second look-up returns the same route."),
    ("cohortsim.kernel.frames.call_for_bids", r"wait >= 0\.0",
     "A zero wait becomes a zero timeout: the same instant."),
    ("cohortsim.kernel.counters.x.PipelineStats.complete", "",
     "Equality at a float boundary: the trailing rate exactly at the goal (already relaxed by 1e-9), or "
     "a latency equal to the bin's maximum, which keeps the same maximum."),
    ("cohortsim.kernel.counters.x.PipelineStats.trailing_fps", r"now > self\.window_s",
     "At now = window both branches give the window as the span."),
    ("cohortsim.kernel.sketch.x.QuantileSketch.add", "",
     "At equality: the maximum set to itself, or a value of exactly 1e-9 counted as zero rather than in "
     "the lowest bucket (both read back as at most 1e-9)."),
    ("cohortsim.kernel.telemetry.sampler", r"round\(now, 7\)",
     "Sample times are whole multiples of the interval; six or seven decimals round them to the same value."),
    ("cohortsim.kernel.telemetry.timeline_sampler", r"round\(now, 7\)",
     "Bin edges are whole multiples of the bin width; six or seven decimals round them to the same value."),
    ("cohortsim.metrics.summary.channel_series", r"times or times|<= t",
     "There is always a sample at t = 0 (times is never empty), and the run ends before the sampler's "
     "event at its last edge, so the last sample is always before t."),
    ("cohortsim.models.mobility.x.Leg.fraction", "",
     "At the clamp limits both sides give the same fraction (0 at f = 0, 1 at f = 1)."),
    ("cohortsim.models.mobility.x.Leg.__init__", r"else 1\.0",
     "A leg of zero span is a point in time: its fraction is read only at t = t0, where (t - t0) x "
     "anything is 0."),
    ("cohortsim.models.mobility.x.RandomWaypoint._leg_at", "",
     "At a leg boundary the ending leg and the next give the same point."),
    ("cohortsim.models.mobility.x.TracePath.state", "",
     "At the trace's end the last leg and the end state give the same point."),
    ("cohortsim.models.mobility.x.TracePath.__init__", r"default=",
     "A trace has at least two samples (the scenario check), so there is always a leg and `max` never "
     "needs its default."),
    ("cohortsim.models.mobility.x.WaypointPath.__init__", r"pause_s >= 0",
     "A pause of 0 s adds a leg of zero span: the same positions at every time."),
    ("cohortsim.models.mobility.x.WaypointPath._state", "",
     "At the end of a cycle the last leg and the wrap-around give the same point."),
    ("cohortsim.models.mobility.x.WaypointPath.distance_m", "",
     "At the end of a cycle both branches count the same distance."),
    ("cohortsim.kernel.sketch.x.QuantileSketch.__init__", r"_a = None",
     "Not equivalent but dead: the accuracy was stored and never read. The attribute is gone since "
     "this run."),
    ("cohortsim.models.mobility.build_mobility", r"TracePath\(None\)",
     "Not equivalent: killed by tests/models/test_mobility.py's trace-mobility build, written after "
     "this run (the trace kind was built only in tests outside the selection)."),
    ("cohortsim.models.radio.x.RadioModel.state", "",
     "Below the lowest threshold the link is down either way; at exactly a threshold (a continuous RSSI) "
     "both MCS choices agree to float precision."),
    ("cohortsim.models.thermal.x.Thermal.slowdown", "",
     "At exactly the throttle point 1 + slope x 0 is 1."),
    ("cohortsim.models.device.x.Device._recompute", r"util <= 1\.0",
     "At a utilisation of exactly 1 both sides give 1."),
    ("cohortsim.models.compute.x.Sampler.__call__", r"n \+ 1",
     "(1 - tail) x n is below n for any z (tail > 0), so the index is at most n - 1 and the `min` is "
     "never taken."),
    ("cohortsim.protocol.auction.clip_bid", "",
     "At exactly a limit both sides return the limit."),
    ("cohortsim.protocol.auction.winner_index", "",
     "Bids are clipped to [0, 400] first, so the first bid always beats the starting value (401 or 402), "
     "and the starting index is replaced by the first bid's."),
    ("cohortsim.protocol.registry._import", "",
     "A module that raises while importing always leaves at least one frame (the import itself), so "
     "`frames` is never empty."),
    ("cohortsim.config.loading.cross_check", r">= profile\.mobility\.max_speed_mps \+ 1e-9",
     "Equality of a speed with the top speed plus 1e-9: no scenario gives it."),
    ("cohortsim.config.trace.trace_problems", r"v >= max_speed_mps \+ 1e-6",
     "Equality of a computed speed with the top speed plus 1e-6: no trace gives it."),
    ("cohortsim.config.loading._yaml_problem", "",
     "PyYAML gives a context mark only together with a problem mark, so `mark is None` never holds "
     "where the context is shown."),
    ("cohortsim.core.errors.member", r"getattr\(x, field, \)",
     "Members are pydantic models, which always have the field (None when unset)."),
    ("cohortsim.core.errors.fields_at", "",
     "pydantic never puts '[key]' in the location of an unknown-key error (the only error that asks for "
     "the fields), and a non-string part is an index, which `model_fields.get` misses either way."),
    ("cohortsim.metrics.report.summary_tables", "",
     "Styling of the terminal table: rich's plain-text rendering (what the report golden pins) has no "
     "bold, takes an unknown justify as left, and pads a row that is one blank cell short."),
    ("cohortsim.metrics.report.pipeline_rows", r"- 4\)",
     "One blank cell fewer: rich pads the row with a blank cell."),
    ("cohortsim.kernel.faults.battery_watchdog", r"power_w > 1\.0",
     "The watchdog waits `tolerance_s` instead only while what is left exceeds `tolerance_s` at the "
     "draw, so at a steady draw the longer wait still ends before the crossing (checked at 2 W and "
     "0.5 W in tests/models/test_battery.py); only a draw that jumps during that millisecond could tell."),
    ("cohortsim.protocol.registry._plugins", "",
     "No plugin of the `cohortsim.schedulers` group is installed where the tests run, and no entry "
     "point has the group None: both select nothing. (The tests stand an installed plugin in by "
     "replacing `_plugins`.)"),
    ("cohortsim.kernel.faults.crash", r"frame\.interrupt\(None\)",
     "The frame's handler reads a device cause only when the frame has no winner yet. A frame's work "
     "sits on a device only once it has a winner, or while its final result goes home, whose loss "
     "writes no trace row: the cause is never read."),
    ("cohortsim.kernel.faults.random_failures", r"was_up = dev\.present or dev\.alive",
     "A repair also needs the device present and down. A device absent at the random crash was not "
     "crashed (crash returns at once), so at the repair it is still absent, or up after a join: the "
     "flag differs only where the repair is refused anyway."),
    ("cohortsim.metrics.report.print_summary", "",
     "The width of a console the caller did not give: the tests give one (and a pipe gets 200 columns, "
     "which the report's lines never reach); 1e6 or 1000001 give the same megabytes to one decimal."),
    # --- the extended scope (issue 29): gate, atomic, workers, compare, ... ---
    ("cohortsim.experiments.gate.validate_baseline", r'"XXrefuseXX"|"REFUSE"',
     "`check_named_in_file` imports only for \"import\" and checks only the form for \"form\"; every "
     "other value refuses a plugin, so a misspelt \"refuse\" refuses it with the same line."),
    ("cohortsim.core.atomic._read_umask", r"os\.umask\(1\)",
     "The mask set for the instant between the two calls is never seen (nothing is created in between): "
     "the first call returns the real mask either way and the second puts it back."),
    ("cohortsim.core.atomic.check_file_target", r"ours = None",
     _FALSY),
    ("cohortsim.core.workers.run_all", r"futures: dict\[Future, int\] = None",
     "A starting value never read: `futures` is assigned before its first use, and a failure before that "
     "(in `submit`) goes to `_stop`, which does not read it."),
    ("cohortsim.core.workers.run_all", r"wait\(pending, (timeout=None, |timeout=1\.5, |)return_when|timeout=0\.5, \)",
     "How the parent waits for finished runs: it only changes when a finished run is reported (at once, or "
     "by the next 0.5 or 1.5 s tick). The results, their indices and the counts are the same, and a Ctrl-C is "
     "seen in a wait without a timeout too (a lock wait is interrupted by signals on POSIX). Timing only."),
]
_UTF8_HERE = ("Codec names are case-insensitive, and this machine's locale encoding is UTF-8, so leaving the "
              "encoding out (or None) reads and writes the same bytes here (it would differ on a machine whose "
              "locale is not UTF-8).")
_UTF8_MUTANT = r'(?m)^\+.*(encoding=None|encoding="UTF-8"|write_text\(text, \)|"\\n", \)|open\(path, errors=|open\("a", \)|read_text\(\))'
RULES += [(f"cohortsim.core.atomic.{func}", _UTF8_MUTANT, _UTF8_HERE)
          for func in ("write_text", "mark", "replaceable", "starts_with")]
RULES += [
    ("cohortsim.experiments.compare._read_run", _UTF8_MUTANT, _UTF8_HERE),
    ("cohortsim.experiments.sweep.rows.x.RowFile.append", _UTF8_MUTANT, _UTF8_HERE),
    ("cohortsim.experiments.sweep.rows.x.RowFile.drop", _UTF8_MUTANT, _UTF8_HERE),
    ("cohortsim.experiments.sweep.spec.load_sweep", r'"XXrefuseXX"|"REFUSE"',
     "`check_named_in_file` imports only for \"import\" and checks only the form for \"form\"; every "
     "other value refuses a plugin, so a misspelt default \"refuse\" refuses it with the same line."),
    ("cohortsim.experiments.sweep.spec.points", r"zip\(paths, combo, (strict=None|strict=False|)\)",
     "Each combination of `itertools.product` has one value per parameter, so it always pairs up with "
     "the paths and zip's strictness never decides."),
    ("cohortsim.experiments.sweep.rows.read_rows", r'encoding=None|encoding="UTF-8"|open\(newline=""\)', _UTF8_HERE),
    ("cohortsim.experiments.sweep.rows.read_rows", r'newline=None|encoding="utf-8", \)',
     "csv asks for newline=\"\" for fields with line breaks in them; a rows file has \\n line ends and "
     "only numbers, ids and paths in its fields, so universal newlines read the same rows."),
    ("cohortsim.experiments.sweep.spec.load_sweep", r"format_validation_error\(exc, None, SweepSpec\)",
     "The data only names list members by id or name; a sweep's lists (parameters, schedulers, seeds) have "
     "neither, so the paths read the same without it (tests/test_sweep_spec.py pins one: parameters[0].values)."),
    ("cohortsim.experiments.sweep.rows.x.RowFile.open", r"limit=(2 << 40|1 << 41)",
     "Another limit of a terabyte or more: no rows file comes near either (the test reads one over the "
     "8 MiB default)."),
    ("cohortsim.experiments.sweep.rows.x.RowFile.open", r"mkdir\((parents=None, |parents=False, |)exist_ok=True\)",
     "`atomic.write_text`, which writes the header right after, makes the missing folders itself."),
    ("cohortsim.experiments.sweep.rows.x.RowFile.append", r"row\.get\(c, (None)?\)",
     "csv writes None as an empty field, the same as the \"\" default."),
    ("cohortsim.experiments.compare._compare", r"zip\(tasks, out, (strict=None|strict=False|)\)",
     "`out` is made as one slot per task (`[None] * len(tasks)`), so the two always pair up and zip's "
     "strictness never decides."),
    ("cohortsim.experiments.compare._compare", r"if \(runs_dir is not None\) or True else",
     "The keys are read only when runs are stored (`runs_dir`): computing them anyway costs time, not results."),
    ("cohortsim.experiments.compare.x.Comparison.write", r"sort_keys=None",
     "yaml's `sort_keys` is only tested for truth: None keeps the order, as False does."),
]


_TAKE_ALONG = ("numpy's `take_along_axis` takes axis=-1 when none is given, which is this array's last axis: "
               "the same elements.")
_STRICT_DRAW = ("`rng.random()` draws multiples of 2**-53 in [0, 1): it equals the rate (or 0.5) with probability "
                "2**-53 a draw, and `< 1.0` holds for every draw, so `<=` for `<` changes nothing in any run.")
_STABLE_CASE = "numpy reads the sort's kind case-insensitively: \"STABLE\" is the stable sort."
RULES += [
    ("cohortsim.schedulers.ga.x.GAScheduler._links", r"zip\(fleet, pos, (strict=None|strict=False|)\)",
     "`pos` is made from `self._ids`, one entry per fleet member, so it always pairs up with the fleet and "
     "zip's strictness never decides."),
    ("cohortsim.schedulers.evolver.evolve", r'kind="STABLE"', _STABLE_CASE),
    ("cohortsim.schedulers.evolver.evolve", r"rng\.integers\(n, size=",
     "`integers(0, n)` and `integers(n)` are the same call (low defaults to 0): the same draws."),
    ("cohortsim.schedulers.evolver.evolve", r"np\.argmin\(costs\[contenders\], axis=2\)\[\.\.\., None\], \)",
     _TAKE_ALONG),
    ("cohortsim.schedulers.evolver.evolve", r"< 0\.5\) & \(rng.*<= ops\.crossover_rate|<= 0\.5\)|<= ops\.mutation_rate",
     _STRICT_DRAW),
    ("cohortsim.schedulers.evolver._random_allowed", r'kind="STABLE"', _STABLE_CASE),
    ("cohortsim.schedulers.evolver._random_allowed", r"np\.argsort\(~allowed, kind=\"stable\"\)",
     "argsort's default axis is -1, the devices' axis of this 2-D mask: the same order."),
    ("cohortsim.schedulers.evolver._random_allowed", r"pick\[:, :, None\], \)", _TAKE_ALONG),
    ("cohortsim.schedulers.ga.x.GAScheduler._cost", r"astype\(None\)",
     "`astype(None)` is float64, as `astype(float)` is."),
    ("cohortsim.schedulers.ga.x.GAScheduler._cost", r"busy / 1\.0", "Dividing by 1.0 is multiplying by it."),
    ("cohortsim.schedulers.ga.x.GAScheduler._cost", r"take_along_axis\(wq, pop, \)", _TAKE_ALONG),
    ("cohortsim.schedulers.ga.x.GAScheduler._cost", r"out=None, where=jobs > 0|\(busy \* 1\.0, jobs, where=jobs > 0\)",
     "Without `out`, the entries of devices with no job are left unset; they are never read: `wait` takes only "
     "the devices a gene is placed on, and each of those has jobs > 0 (a gene's weight is fps x horizon / "
     "slots, and fps > 0)."),
    ("cohortsim.schedulers.cost.cheapest", r"BID_MAX \+ 2\.0",
     "Any start above BID_MAX: every clipped bid is at most BID_MAX, so the first bidder beats either."),
    ("cohortsim.schedulers.cost.cheapest", r"best_i = BID_MAX \+ 1\.0, 1",
     "The first bidder's clipped bid is at most BID_MAX, below the start, so `best_i` is always set by the loop "
     "(the kernel never calls decide with no bidders: it returns NOBODY or UNREACHABLE first)."),
    ("cohortsim.schedulers.cost.cheapest", r"\(c < BID_MIN\) and False|c <= BID_MIN",
     "Every term of the bid is a time, a byte count or a non-negative weight times energy, so no bid is below "
     "BID_MIN = 0; one at exactly 0 is 0 either way."),
    ("cohortsim.schedulers.cost.cheapest", r"c >= BID_MAX",
     "A bid of exactly BID_MAX becomes BID_MAX: the same value."),
    ("cohortsim.schedulers.cost.cost_points", r"(?m)^\+\s+moves = 1\s*$",
     "The first transfer counted: `moves` is 0 there, so `= 1` and `+= 1` give 1."),
    ("cohortsim.schedulers.cost.cost_points", r"rate >= 1\.0|soc >= 0\.01",
     "At exactly the floor (1 bit/s, 1 % charge) both branches divide by the same number."),
    ("cohortsim.schedulers.ga.x.GAScheduler.__init__", r'takes, (2)?\)',
     "Each of format_validation_error's lines names `: unknown key` at most once, so replacing the first "
     "occurrence or all of them is the same."),
    ("cohortsim.schedulers.ga.x.GAScheduler._tables", r"from_host = np\.zeros\(genes, (dtype=None)?\)",
     "`from_host` is only np.where's condition: 1.0 and 0.0 select as True and False do (and its entries are "
     "set from booleans)."),
    ("cohortsim.schedulers.ga.md1_wait", r"rho <= RHO_KNEE",
     "The two branches meet at the knee: at rho = 0.95 both give 0.95 S / (2 x 0.05), by the same expression."),
]

RULES += [
    ("cohortsim.experiments.gate._collect", r'backend: str = "(XXlocalXX|LOCAL)"',
     "A default never used: `make_baseline` and `check`, its only callers, always pass their backend."),
]

RULES += [
    ("cohortsim.env.spaces.x.ObservationBounds.describe", r"self\.high, (strict=None|strict=False|)\)",
     "`low` and `high` are built with one entry per name of OBS_FIELDS, so the three always pair up and "
     "zip's strictness never decides."),
    ("cohortsim.env.render.x.LastAuction.of", r"zip\(decision\.bidders, bids, (strict=None|strict=False|)\)",
     "Both envs build `bids` from the decision's bidders, one per bidder (the parallel env bidder by bidder, "
     "the Gym env from `bidder_slots`), so the two always pair up and zip's strictness never decides."),
    ("cohortsim.env.spaces.x.ActionMap.bid", r"x <= BID_MIN|x >= BID_MAX",
     "A bid of exactly 0 or 400 is returned as the bound it equals: the same value."),
    ("cohortsim.env.render.ansi", r"if ok or bid is not None",
     "`LastAuction.of` makes the mask and the bids together: a device has a bid exactly when it is in the "
     "mask, so `ok` and `bid is not None` are always both true or both false."),
    ("cohortsim.env.spaces.x.ActionMap.keep", r"reshape\(-2\)",
     "numpy reads any negative size in `reshape` as the one to infer: -2 flattens as -1 does."),
    ("cohortsim.env.spaces.x.ObservationBounds.of",
     r'(?m)^\+.*"(battery_horizon_s|soc|power_w|cpu|gpu|ram|queue|rtt_ms|tensor_bytes)": \(1\.0, ',
     "A low bound of 1 for 0: `low = np.minimum(low, 0.0)` then takes every low bound to at most 0 (a device "
     "that is down sees zeros), so it is 0 either way, and the high bound is the same."),
    ("cohortsim.env.spaces.x.ObservationBounds.of", r"zip\(thermal, devs, (strict=None|strict=False|)\)",
     "`thermal` is made from `devs`, one entry per device, so the two always pair up and zip's strictness "
     "never decides."),
    ("cohortsim.env.spaces.x.ActionMap.bids", r"reshape\(-2\)",
     "numpy reads any negative size in `reshape` as the one to infer: -2 flattens as -1 does."),
]

_BOX_DTYPE = ("gymnasium's `Box` takes dtype=np.float32 when none is given: the same space, the same "
              "dtype, bounds and sampling.")
RULES += [
    ("cohortsim.env.spaces.x.ObservationBounds.of", r"low = np\.array\(\[1\.0 if f in onehots",
     "A low bound of 1 for the one-hot fields: `low = np.minimum(low, 0.0)` takes it back to 0 (a device "
     "that is down sees zeros), and their high bound stays 1."),
    ("cohortsim.env.spaces.x.ObservationMap.__init__", r"(?m)spaces\.Box\(.*, \)$", _BOX_DTYPE),
    ("cohortsim.env.spaces.x.ActionMap.__init__", r"(?m)spaces\.Box\(.*, \)$", _BOX_DTYPE),
]

RULES += [
    ("cohortsim.core.errors.format_loc", r"known = None", _FALSY),
]

RULES += [
    ("cohortsim.formats.read._table_rows", r"zip\(\*data, (strict=None|strict=False|)\)",
     "The columns of one pyarrow table have equal lengths, so zip's strictness never decides."),
    ("cohortsim.formats.read._table_rows", r"newline=|encoding=|\.open\(",
     "csv's own advice for its files and UTF-8 whatever the locale: on the layout's files (numbers and "
     "plain ids, no line break inside a cell) on this machine's UTF-8 locale the defaults read the same rows."),
    ("cohortsim.formats.read._read_ros", r"conns = None|connections=None",
     "Only how much is decoded: with no connections given the reader yields every topic's messages, and "
     "`_add_message` keeps only the five message types on their topics, as the filter does; the tables "
     "are the same."),
    ("cohortsim.formats.read._add_message", r'values\.get\("up", "TRUE"\)\.lower\(\)',
     "The default is lower-cased before it is compared: \"TRUE\" reads as \"true\"."),
    ("cohortsim.formats.tables.x.Tables.devices", r"seen\.setdefault\(d, \)",
     "`setdefault`'s default is None: the same dict used as an ordered set."),
    ("cohortsim.formats.read._read_table_folder", r"zip\(cols, idx, (strict=None|strict=False|)\)",
     "`idx` is made from `cols`, one index per column, so the two always pair up and zip's strictness never "
     "decides."),
]

RULES += [
    ("cohortsim.recordings.export.write_mcap", r"ros_version=(None|3)",
     "rosbags' `generate_msgdef` tests only `ros_version == 1` (the ROS 1 form): any other value writes the "
     "ROS 2 definition, the same text."),
    ("cohortsim.recordings.export.write_mcap", r'suffix=None\)|write, \)|suffix="(XX\.mcapXX|\.MCAP)"',
     "Only the temporary's name (`.tmp` then the suffix): the MCAP writer does not read it, and the file is "
     "renamed to its path once written."),
    ("cohortsim.recordings.export.write_bag", r"shutil\.rmtree\(tmp, (ignore_errors=None|ignore_errors=False|)\)",
     "The temporary folder is this call's own and is there when the `finally` runs (made before the `try`, "
     "emptied by the swap or holding a partial bag): removing it raises nothing either way."),
    ("cohortsim.recordings.export._odom_messages", r"np\.zeros\(36, (dtype=None|)\)",
     "numpy's `zeros` makes float64 when no dtype is given: the same covariance."),
    ("cohortsim.recordings.export._csv_rows", r"newline=|encoding=|\.open\(",
     "csv's own advice for its files and UTF-8 whatever the locale: on a run's telemetry and trace (numbers, "
     "ids, True/False, \\n line ends) on this machine's UTF-8 locale the defaults read the same rows."),
    ("cohortsim.recordings.export.tables_from_run", r"(?m)^\+\s+(base_dir=None)?\)$",
     "`validate_scenario` takes the folder of its source as the base when none is given, and the source is "
     "`folder/scenario.yaml`: the same folder."),
    ("cohortsim.recordings.export.tables_from_run", r"access_point_position_m or \(",
     "A default never used: the scenario's cross-check refuses the access_point topology without "
     "`access_point_position_m` (\"required when topology is access_point\"), and the run folder's scenario "
     "is validated first."),
    ("cohortsim.recordings.export.write_csv", r"newline=|encoding=|\.open\(",
     "csv's own advice for its files and UTF-8 whatever the locale: on POSIX text mode writes \\n as it is, so "
     "csv's \\r\\n line ends come out as the same bytes, and the cells (numbers, ids) are the same in this "
     "machine's UTF-8 locale."),
    ("cohortsim.recordings.export.write_csv", r"isinstance\(v, float\)\) and False",
     "csv writes a float as its `str`, which in Python 3 is its `repr`: the same cell."),
    ("cohortsim.recordings.export._kv", r"isinstance\(v, float\)\) and False",
     "Python 3's `str` of a float is its `repr` (the shortest that reads back): the same text."),
]

RULES += [
    ("cohortsim.calibration.fits.lognormal", r"ks >= POOR_KS",
     "Differs only at a KS distance of exactly 0.1: the distance is k/n against the fitted normal's CDF, an "
     "erf value, which no sample puts exactly on that double (an R² of exactly 0.5, a ratio of sums, is "
     "tested)."),
    ("cohortsim.calibration.fits.battery", r"np\.zeros\(len\(t_s\), (dtype=None|)\)",
     "The segment numbers are only compared and counted (`np.unique`, `seg == k`): zeros as floats "
     "compare and count as zeros as integers."),
    ("cohortsim.calibration.fits.battery", r"np\.asarray\(v, (dtype=None|)\) for v in",
     "Its one caller hands it float arrays (`_arr`, `_battery_power`): numpy keeps them float64 with or "
     "without the dtype."),
    ("cohortsim.calibration.fits.battery", r"math\.inf if worst > 0",
     "Differs only when the interval's upper slope, b + t se_b, is exactly 0.0: then -1 / 0 would raise, "
     "and a slope and a t quantile times a standard error cancel to the last bit in no recording."),
    ("cohortsim.calibration.fits.lognormal", r"np\.asarray\(samples, (dtype=None|)\)",
     "Its one caller hands it service times, differences of float stamps: numpy makes float64 of them "
     "with or without the dtype."),
    ("cohortsim.calibration.fit_profile._service", r"-\s+fitted \+= 1\n\+\s+fitted (= 1|-= 1|\+= 2)",
     "`fitted` is only tested for truth after the loop: one fit or more, counted up, set to 1 or counted "
     "down, is never 0 either way."),
]

RULES += [
    ("cohortsim.calibration.report.write", r'model_dump\(mode=(None|"XXjsonXX"|"JSON")\)',
     "pydantic dumps in Python mode for any mode but \"json\", and a profile and a network hold only numbers, "
     "strings, booleans, lists and mappings (no tuples, enums or paths): the same data for YAML."),
    ("cohortsim.calibration.report.write", r"sort_keys=None",
     "PyYAML tests `sort_keys` only for truth: None keeps the fields' order as False does."),
    ("cohortsim.calibration.report.write", r'(?m)\.write_text\(.*, (encoding=None|encoding="UTF-8"|)\)$',
     "UTF-8 whatever the locale: on this machine's UTF-8 locale the default writes the same bytes."),
]

RULES += [
    ("cohortsim.calibration.fit_profile._power", r'if c not in \("(XXtXX|T)", "device"\)',
     "Only whether `col` also holds the time column: `_power` reads `col` by the utilisation and power "
     "names, never by \"t\"."),
    ("cohortsim.calibration.fit_profile.calibrate", r'model_dump\(mode=(None|"XXjsonXX"|"JSON")\)',
     "pydantic dumps in Python mode for any mode but \"json\", and a profile and a network hold only numbers, "
     "strings, booleans, lists and mappings: the same data to edit and validate again."),
    ("cohortsim.calibration.fit_profile._radio", r"no_ap = None", _FALSY),
    ("cohortsim.calibration.fit_profile._radio", r'np\.array\((r|lk)\["up"\], (dtype=None|)\)',
     "The column holds Python booleans: numpy makes a bool array of them with or without the dtype."),
    ("cohortsim.calibration.fit_profile._radio", r'zip\(lk\["peer"\], up, (strict=None|strict=False|)\)',
     "`up` is made from the same table's column, one entry per row, so the two always pair up and zip's "
     "strictness never decides."),
]

def reason_for(function: str, diff_lines: list[str]) -> str | None:
    """The reason of the first rule for ``function`` whose pattern matches the mutant's diff."""
    text = "\n".join(diff_lines)
    for func, pattern, reason in RULES:
        if func == function and (not pattern or re.search(pattern, text)):
            return reason
    return None

# --- calibration/: the last 91 (issue 29) ---
_FLOAT_IN = ("Its callers hand it float arrays (fit_profile's `_arr` columns, or arrays computed from them): "
             "numpy keeps them float64 with or without the dtype.")
_ALWAYS_30 = ("`_need` has refused fewer than 30 samples before this line, so n - 2 is at least 28 and "
              "the bound is never reached.")
_HINGE_TOL = ("The bounded search's tolerance: scipy's default (1e-5 dB) for the 1e-4 dB asked for only refines "
              "the same minimum further; measured on 8 noisy fits of 300 samples, the knee and its interval's ends "
              "moved by at most 2.4e-5 dB, below the tolerance asked for.")
_HINGE_BRACKET = ("A bracket one grid step wider on one side of the best grid knee. The fitted knee moves by less "
                  "than the search's tolerance (at most 3.7e-5 dB over 8 noisy fits of 300 samples); in a bootstrap "
                  "resample, on the 0.25 dB grid, the wider bracket can settle on another local minimum of that "
                  "resample's sum of squares (no worse than the best grid knee's), which moved one interval end by 0.1 dB (of an "
                  "interval 2 dB wide) in those 8. Resampling noise of the same kind as another seed's: neither "
                  "bracket is a contract, and the interval is a 95 % percentile interval of best fits either way. "
                  "(The narrower brackets, which miss a knee beside the grid's ends, are killed.)")
_NO_SAMPLE_KNEE = ("A knee with no sample below it (h all 0) gives the flat model's sum of squares (slope 0, base "
                   "the mean), which every knee with samples below matches or beats: argmin picks it only at a tie "
                   "where no knee fits any rise, and then the fit is refused for not rising (a resample like that "
                   "has no knee to speak of either way).")
RULES += [
    ("cohortsim.calibration.fits.rtt", r"np\.asarray\((rssi_dbm|rtt_s), (dtype=None|)\)", _FLOAT_IN),
    ("cohortsim.calibration.fits.path_loss", r"np\.asarray\((distance_m|rssi_dbm), (dtype=None|)\)", _FLOAT_IN),
    ("cohortsim.calibration.fits.line", r"np\.asarray\([xy], (dtype=None|)\)", _FLOAT_IN),
    ("cohortsim.calibration.fit_profile._arr", r"np\.asarray\(col, (dtype=None|)\)",
     "Every numeric column of a `Tables` holds Python floats (the readers cast each cell with float(), an "
     "empty one to NaN): numpy makes float64 of them with or without the dtype."),
    ("cohortsim.calibration.fits.rtt", r"default_rng\(1\)",
     "Which seed is a choice, not a contract: the bootstrap is reproducible with either (tested), and the "
     "two give intervals that differ only by resampling noise, both 95 % percentile intervals."),
    ("cohortsim.calibration.fits.rtt", r"rise <= max\(1e-6",
     "Equality of the fitted rise (slope x dB) with 1e-6 s or a hundredth of the fitted base: two "
     "continuous fitted numbers that no recording makes equal to the last bit."),
    ("cohortsim.calibration.fits.rtt", r"if \(sst > 0\) or True else|if sst >= 0 else|if sst > 0 else 2\.0",
     "Unreachable: an RTT that never varies (sst 0) has no rise either (its slope is 0, or a rounding "
     "of 1e-17), and the rise check has refused it before the R² is computed."),
    ("cohortsim.calibration.fits._hinge", r"np\.any\(rssi <= k\)|\(np\.any\(rssi < k\)\) or True", _NO_SAMPLE_KNEE),
    ("cohortsim.calibration.fits._hinge", r"max\(j - 2, 0\)|min\(j \+ 2, len", _HINGE_BRACKET),
    ("cohortsim.calibration.fits._hinge", r"(?m)options=None\)|^\+\s+\)$", _HINGE_TOL),
    ("cohortsim.calibration.fits._hinge", r'method=None|method="BOUNDED"|bounds=\(lo, hi\), options=',
     "scipy's minimize_scalar takes method \"bounded\" when bounds are given and no method, and reads the "
     "method's name case-insensitively: the same search."),
    ("cohortsim.calibration.fits._hinge", r"if hi >= lo|knee = None|knee = float\(None\)",
     "The grid has at least 4 knees (a span of at least 1 dB in steps of 0.05, or of 0.25 in the bootstrap), "
     "so the best knee always has a distinct neighbour: `hi > lo` always holds and the `else` is never taken."),
    ("cohortsim.calibration.fits._hinge", r"res\.fun < sse\[j\]",
     "At a tie the refined knee and the grid's fit the samples exactly as well (the same sum of squares): "
     "the samples cannot tell the two knees apart."),
    ("cohortsim.calibration.fits._hinge_at", r"\(h \+ hm\)|\(rtt \+ ym\)",
     "Σ(rtt - mean) and Σ(h - mean) are 0, so the mutant adds 2 hm Σ(rtt - mean) or 2 ym Σ(h - mean): only "
     "rounding, 1e-14 of the slope for RSSI in dBm and RTT in seconds. (The same mutants of `line`, which "
     "takes any offset, are killed by a line 1e6 from the origin.)"),
    ("cohortsim.calibration.fits.path_loss", r'line\(x, r, (None|what), ("distance"|None|"XXdistanceXX"|"DISTANCE")',
     "The labels of `line`'s refusals, which never come here: path_loss has already refused fewer than 30 "
     "samples and a distance that hardly varies (10 log10(d / d0) is strictly increasing, so x varies)."),
    ("cohortsim.calibration.fits.path_loss", r"max\(len\(x\) - 2, 2\)", _ALWAYS_30),
    ("cohortsim.calibration.fits.line", r"max\(n - 2, 2\)|n >= 3 and sse|n > 4 and sse", _ALWAYS_30),
    ("cohortsim.calibration.fits.line", r"x\[1\]:g",
     "Reached only when x never varies: every sample equals the first, so x[1] prints as x[0]."),
    ("cohortsim.calibration.fits.line", r"if rho >= 0",
     "At rho = 0, n (1 - 0) / (1 + 0) is n: the same sample size."),
]
RULES += [
    ("cohortsim.calibration.fit_profile.calibrate",
     r"format_validation_error\(exc, (None, Network|net, None|Network|net, )\),",
     "The data only makes paths exact through lists of members with ids and union tags, which the network "
     "settings have none of (a class in its place reads as no data); the model only adds a \"did you mean\" to "
     "an unknown key, and the fitted settings are the base network's own dump with known keys updated: the "
     "same lines either way."),
]

# --- calibration/figures.py (run on its own, issue 29) ---
_HEX_CASE = "matplotlib reads a hex colour case-insensitively: the same colour."
RULES += [
    ("cohortsim.calibration.figures.service_figure", r"lw=None, label|color=\"#08519c\", label=",
     "matplotlib's default line width (rcParams lines.linewidth, which cohortsim never sets) is 1.5: the same "
     "line (the test reads 1.5)."),
    ("cohortsim.calibration.figures.service_figure", r"subplots\(rows, cols, (squeeze=None|squeeze=True|)\)",
     "`np.atleast_1d(...).ravel()` makes a flat array of the axes whether `subplots` squeezed them (one Axes, "
     "a row) or not: the same axes in the same order."),
    ("cohortsim.calibration.figures.service_figure", r"zip\(axes, service, (strict=None|)\)",
     "zip's default strictness is False, and None is read as False: the grid's spare axes are left over "
     "either way (they are hidden after the loop)."),
    ("cohortsim.calibration.figures.service_figure", r'color="#9ECAE1"', _HEX_CASE),
    ("cohortsim.calibration.figures.path_loss_figure", r'color="#CB181D"', _HEX_CASE),
    ("cohortsim.calibration.figures._finish", r'which="BOTH"',
     "matplotlib's `Axis.grid` lower-cases `which`: \"BOTH\" turns both grids on (the test reads the minor one)."),
    ("cohortsim.calibration.figures.line_figure", r"np\.linspace\(lo, hi, \)",
     "`np.linspace` makes 50 points when no number is given: the same grid."),
]
RULES += [
    ("cohortsim.calibration.fits.lognormal", r"float\(logs\[1\]\), 0\.0, 0\.0",
     "Reached only when the logs never vary: every one equals the first, so logs[1] is logs[0]."),
]
