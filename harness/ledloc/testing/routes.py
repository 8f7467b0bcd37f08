"""Hypothesis strategies for a moving robot's routes (:mod:`ledloc.host.route`): the issue's trajectory
kinds — lines, arcs, spins in place, stop-and-go, drives toward the floor's edge — as path-file text,
started from a pose with room, at a drawn speed. Only routes that keep the ring of LDRs over the floor
and that the servos can drive are drawn (the route's own checks decide:
:class:`~ledloc.host.route.RouteError`).
"""

from __future__ import annotations

from hypothesis import strategies as st

from ledloc.board.description import Board
from ledloc.host.route import Route, RouteError, parse_route
from ledloc.reference.geometry import Scene

SEGMENTS = (1, 3)  # segments per route
LINE_PITCHES = (0.5, 5.0)
ARC_RADIUS_PITCHES = (1.5, 5.0)
TURN_DEG = (20.0, 180.0)
STOP_S = (0.2, 1.0)


def _segment() -> st.SearchStrategy[str]:
    turn = st.floats(*TURN_DEG).flatmap(lambda a: st.sampled_from((a, -a)))
    return st.one_of(
        st.floats(*LINE_PITCHES).map(lambda p: f"line {p:.2f}"),
        st.tuples(st.floats(*ARC_RADIUS_PITCHES), turn).map(lambda ra: f"arc {ra[0]:.2f} {ra[1]:.1f}"),
        turn.map(lambda a: f"spin {a:.1f}"),
        st.floats(*STOP_S).map(lambda s: f"stop {s:.2f}"),
    )


def route_texts(board: Board) -> st.SearchStrategy[str]:
    """A path file: a start with the ring over the floor, then SEGMENTS segments."""
    ring = Scene.from_board(board).robot.radius
    m = board.matrix
    start = st.tuples(st.floats(-0.5 + ring, m.cols - 0.5 - ring),
                      st.floats(-0.5 + ring, m.rows - 0.5 - ring), st.floats(0.0, 359.0))
    return st.tuples(start, st.lists(_segment(), min_size=SEGMENTS[0], max_size=SEGMENTS[1])).map(
        lambda sp: "\n".join([f"start {sp[0][0]:.2f} {sp[0][1]:.2f} {sp[0][2]:.1f}", *sp[1]]) + "\n")


def routes(board: Board, speeds: tuple[float, float]) -> st.SearchStrategy[Route]:
    """Routes the robot can drive at a speed drawn from `speeds` (pitches per second), on the floor."""

    def made(text_speed: tuple[str, float]) -> Route | None:
        try:
            return parse_route(board, text_speed[0], text_speed[1], "drawn")
        except RouteError:
            return None

    drawn = st.tuples(route_texts(board), st.floats(*speeds)).map(made)
    return drawn.filter(lambda r: r is not None)  # type: ignore[return-value]
