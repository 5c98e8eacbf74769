"""The ansi rendering, character by character: who won and how, each device's mask bit and bid,
the end of the episode; and the record of the auction it is drawn from."""

from __future__ import annotations

from types import SimpleNamespace as NS

from cohortsim.env.render import LastAuction, ansi, render


def test_the_text_names_the_winner_and_how_and_each_devices_bid():
    kept = LastAuction(time_s=12.25, stage="sam_encoder", host="husky",
                       mask={"husky": True, "jackal": False, "spot": True},
                       bids={"husky": 120.5, "spot": 7.125}, winner="husky", kept=True)
    assert ansi(kept, 13.0, done=True) == (
        "t=  12.250 s  stage sam_encoder of husky: won by husky (kept by its host)  [episode over]\n"
        "  * husky          available  bid  120.50\n"
        "    jackal         masked     \n"
        "    spot           available  bid    7.12\n")
    lowest = LastAuction(time_s=3.0, stage="clip_text", host="spot", mask={"husky": True, "spot": True},
                         bids={"husky": 1.0, "spot": 2.0}, winner="husky", kept=False)
    assert ansi(lowest, 3.0, done=False).splitlines()[0] == (
        "t=   3.000 s  stage clip_text of spot: won by husky (lowest bid)")
    assert ansi(None, 1.5, done=False) == "t=   1.500 s  no auction resolved yet\n"


def test_the_record_is_taken_from_the_decision_in_bidder_order():
    dev = [NS(index=i, id=name) for i, name in enumerate(["husky", "jackal", "spot"])]
    decision = NS(bidders=[NS(device=dev[2]), NS(device=dev[0])],
                  request=NS(now=4.5, stage="yolo", host=dev[2]))
    last = LastAuction.of(decision, ["husky", "jackal", "spot"], [30.0, 10.0], winner=1, kept=False)
    assert last == LastAuction(time_s=4.5, stage="yolo", host="spot",
                               mask={"husky": True, "jackal": False, "spot": True},
                               bids={"spot": 30.0, "husky": 10.0}, winner="husky", kept=False)


def test_render_needs_a_mode_and_an_episode_and_says_when_it_is_over():
    last = LastAuction(time_s=1.0, stage="s", host="h", mask={"h": True}, bids={"h": 0.0}, winner="h")
    running = NS(world=NS(env=NS(now=2.0)), decision=object())
    over = NS(world=NS(env=NS(now=2.0)), decision=None)
    assert render(None, last, running) is None and render("ansi", last, None) is None
    assert "[episode over]" not in render("ansi", last, running)
    assert render("ansi", last, over).splitlines()[0].endswith("(lowest bid)  [episode over]")
