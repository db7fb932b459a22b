"""The one blueprint builder: how the Rerun viewer lays out a run's recording and a replayed or live
trace's (the same entities, hair.record.entities)."""

from __future__ import annotations

import rerun.blueprint as rrb

from hair.record import entities as E

__all__ = ["blueprint"]


def blueprint(title: str = "", simulated: bool = True, survey: bool = False, two_hands: bool = False,
              safety: bool = False) -> rrb.Blueprint:
    """The 3-D view beside the plots and texts.

    ``simulated``: a run of the workcell (the HMD's rendered view, the ground truth, the robot's events);
    else a trace (the labelled reaches as the truth, nothing rendered). ``survey``: the HMD's survey (cloud,
    arm fits, depth frames) in a tab beside the workcell. ``two_hands``: the active hand and the left hand's
    action beside the estimate. ``safety``: the separation plot (d, S_p, margin, speed scale) in a tab
    beside the ground truth."""
    texts = [rrb.TextDocumentView(origin=E.STATE, name="goal estimate"),
             rrb.TextDocumentView(origin=E.action("right"), name="hand action")]
    if two_hands:
        texts[1:1] = [rrb.TextDocumentView(origin=E.HAND, name="hand")]
        texts.append(rrb.TextDocumentView(origin=E.action("left"), name="left hand action"))
    view = rrb.Spatial3DView(origin="world", name=title or ("workcell" if simulated else "trace"),
                             contents=["+ $origin/**", "- /world/survey/**"])
    if survey:
        view = rrb.Tabs(view, rrb.Spatial3DView(
            origin="world", name="survey", contents=["+ /world/survey/**", "+ /world/table/**", "+ /world/goals/**"]))
    truth = rrb.TimeSeriesView(origin=E.TRUTH, name="ground truth" if simulated else "labelled reaches")
    if safety:
        truth = rrb.Tabs(rrb.TimeSeriesView(origin=E.SAFETY, name="separation"), truth)
    probability = rrb.TimeSeriesView(origin=E.PROBABILITY, name="P(goal)")
    if simulated:
        column = rrb.Vertical(rrb.Spatial2DView(origin=E.HMD, name="HMD view"), probability, truth,
                              rrb.TextLogView(origin=E.ROBOT_EVENTS, name="robot events"), rrb.Horizontal(*texts),
                              row_shares=[3, 3, 1, 2, 1])
    else:
        column = rrb.Vertical(probability, truth, rrb.Horizontal(*texts), row_shares=[3, 1, 1])
    return rrb.Blueprint(rrb.Horizontal(view, column, column_shares=[3, 2]), collapse_panels=True)
