"""The mutant catalogue (firmware/mutants.toml, ledloc.board.mutants) is sound: every entry applies exactly
once to today's source and its mutant image builds; a stale entry fails the build naming it; the
sampler's mutants apply too; every mutant that must die names its killer (the CI gate's one test for it)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ledloc.board.mutants import CATALOGUE, Mutant, load_catalogue, sample, write_catalogue
from ledloc.build import BuildError, build_firmware, build_mutants

pytestmark = pytest.mark.heavy

FIRMWARE = CATALOGUE.parent
MUTANTS = load_catalogue()
LAYERS = {"search", "estimate", "display", "robot", "radio", "check", "timing", "watchdog"}


@pytest.mark.kill_subset
def test_every_entry_applies_exactly_once() -> None:
    stale = [f"{m.name}: {(FIRMWARE / m.file).read_text().count(m.find)} matches in {m.file}"
             for m in MUTANTS if (FIRMWARE / m.file).read_text().count(m.find) != 1]
    assert not stale, "stale mutants (re-target their find text): " + "; ".join(stale)


def test_the_catalogue_covers_every_layer() -> None:
    live = [m for m in MUTANTS if not m.equivalent]
    assert len(live) >= 30, f"{len(live)} mutants expected to die"
    assert {m.layer for m in MUTANTS} >= LAYERS
    assert all(m.why for m in MUTANTS) and all(m.equivalent for m in MUTANTS if m.equivalent)
    unarmed = [m.name for m in live if not m.killer]
    assert not unarmed, f"no killer for the gate (ledloc mutate --find-killers --record): {unarmed}"


# Board-independent: the same edit of the same source on every board (the gate runs the mutants on the
# first board only, and builds them there again). One make -j run, as the gate builds them.
@pytest.mark.board_independent
def test_every_mutant_builds(board) -> None:  # noqa: ANN001
    build_mutants(board, [m.name for m in MUTANTS])
    for mutant in MUTANTS:
        images = build_firmware(board, mutation=mutant.name)  # up to date: names the images
        assert images[mutant.role].name == f"{mutant.role}-mutant-{mutant.name}.elf"
        other = "robot" if mutant.role == "scanner" else "scanner"
        assert images[other].name == f"{other}.elf"


def test_a_stale_entry_fails_the_build_naming_it(board, tmp_path: Path) -> None:  # noqa: ANN001
    gone = Mutant("gone", "scanner", "search", "scanner/search.c", "no such text in search.c", "x", "stale")
    catalogue = write_catalogue([gone], tmp_path / "stale.toml")
    with pytest.raises(BuildError, match="mutant gone: its find text occurs 0 times in scanner/search.c"):
        build_firmware(board, mutation="gone", catalogue=catalogue)


def test_sampled_mutants_apply_and_replay_by_seed() -> None:
    first, again = sample("scanner/search.c", 20, seed=3), sample("scanner/search.c", 20, seed=3)
    assert first == again and len(first) == 20
    text = (FIRMWARE / "scanner/search.c").read_text()
    for m in first:
        assert m.apply_to(text) != text
