"""Fault plans as data (ledloc.faults): every kind reads back as written, from TOML and JSON, and a
malformed plan is refused with a message that names the fault, the key and what is allowed."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ledloc.board.description import Board
from ledloc.faults.plan import KINDS, FaultPlan, FaultPlanError, RadioBurst, fault_from_mapping
from ledloc.testing.faults import fault_plans


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_every_kind_round_trips_through_toml_and_json(board: Board, data: st.DataObject) -> None:
    kinds = data.draw(st.lists(st.sampled_from(sorted(KINDS)), min_size=1, max_size=3, unique=True))
    plan = data.draw(fault_plans(board, kinds, at_ms=st.sampled_from((0.0, 250.0, 1500.0))))
    plan.check(board)
    assert FaultPlan.from_mapping(tomllib.loads(plan.to_toml())) == plan
    assert FaultPlan.from_mapping(json.loads(plan.describe())) == plan


def test_a_plan_file_loads_as_written(board: Board, tmp_path: Path) -> None:
    path = tmp_path / "plan.toml"
    path.write_text('seed = 7\n[[fault]]\nkind = "radio-burst"\np_enter = 0.05\np_leave = 0.3\nloss = 1\n'
                    '[[fault]]\nkind = "robot-reset"\nat_ms = 1200\ncause = "brown-out"\nhold_ms = 20\n')
    plan = FaultPlan.load(path, board)
    assert plan.seed == 7
    assert plan.faults[0] == RadioBurst(p_enter=0.05, p_leave=0.3, loss=1.0)
    assert plan.faults[1].to_mapping() == {"kind": "robot-reset", "at_ms": 1200.0, "cause": "brown-out",
                                           "hold_ms": 20.0}
    json_path = tmp_path / "plan.json"
    json_path.write_text(plan.describe())
    assert FaultPlan.load(json_path, board) == plan


BAD_FAULTS = [
    ({"kind": "meteor"}, "kind must be one of"),
    ({"kind": "led-dead", "row": 1, "column": 2}, "unknown key(s) column"),
    ({"kind": "led-dead", "row": 16, "col": 0}, "row must be a row 0..15"),
    ({"kind": "ldr-dead", "sensor": 8}, "sensor must be a sensor 0..7"),
    ({"kind": "latch-stuck", "latch": 4, "bit": 0, "level": 1}, "latch must be a latch 0..3"),
    ({"kind": "latch-stuck", "latch": 0, "bit": 0, "level": 2}, "level must be a level 0..1"),
    ({"kind": "column-dead", "output": 8}, "output must be a decoder output 0..7"),
    ({"kind": "radio-loss", "probability": 1.5}, "probability must be a probability in [0, 1]"),
    ({"kind": "flicker", "mains_hz": 55}, "mains_hz must be 50 or 60"),
    ({"kind": "robot-reset", "cause": "meteor"}, "cause must be one of power-on, external"),
    ({"kind": "robot-reset", "until_ms": 5.0}, "a reset is an event"),
    ({"kind": "ambient-step", "lux": 5, "at_ms": 100, "until_ms": 50}, "until_ms must be after at_ms"),
    ({"kind": "ldr-stuck", "sensor": 0, "ohm": "low"}, "ohm must be a number"),
    ({"kind": "led-dead", "row": 1.5, "col": 0}, "row must be an integer"),
]


@pytest.mark.parametrize(("fault", "reason"), BAD_FAULTS, ids=[r for _, r in BAD_FAULTS])
def test_a_bad_fault_is_refused_by_name(board: Board, fault: dict, reason: str) -> None:
    with pytest.raises(FaultPlanError, match="fault 0") as refused:
        FaultPlan.from_mapping({"seed": 1, "fault": [fault]}).check(board)
    assert reason in str(refused.value)


def test_two_burst_faults_at_once_are_refused(board: Board) -> None:
    burst = {"kind": "radio-burst", "p_enter": 0.1, "p_leave": 0.5, "loss": 1.0}
    plan = FaultPlan.from_mapping({"fault": [burst, dict(burst, at_ms=10.0)]})
    with pytest.raises(FaultPlanError, match="only one burst fault"):
        plan.check(board)
    FaultPlan.from_mapping({"fault": [dict(burst, until_ms=10.0), dict(burst, at_ms=10.0)]}).check(board)


@pytest.mark.parametrize(("text", "reason"), [
    ("seed = \n", "not valid TOML"),
    ('seed = "seven"\n', "seed must be an integer"),
    ("seed = 1\nfaults = []\n", "unknown key(s) faults"),
    ("seed = 1\nfault = 3\n", "fault must be a list of tables"),
])
def test_a_malformed_plan_file_names_the_file_and_the_problem(board: Board, tmp_path: Path, text: str,
                                                               reason: str) -> None:
    path = tmp_path / "plan.toml"
    path.write_text(text)
    with pytest.raises(FaultPlanError, match=str(path)) as refused:
        FaultPlan.load(path, board)
    assert reason in str(refused.value)


def test_a_missing_plan_file_is_one_clear_error(board: Board, tmp_path: Path) -> None:
    with pytest.raises(FaultPlanError, match="cannot read the fault plan"):
        FaultPlan.load(tmp_path / "absent.toml", board)


def test_fault_from_mapping_needs_a_kind() -> None:
    with pytest.raises(FaultPlanError, match="kind must be one of"):
        fault_from_mapping({"row": 1})
