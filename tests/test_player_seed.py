"""`cerberus-player --seed` reaches every random stream: the same seed gives the same run, another seed another.

One seed gives each consumer a stream of its own: the sensor model's noise is not MCL's (their errors would be
correlated). Each run is the player as its composition root builds it (player.__main__: parse_args, make_body,
build_core) on a real SimBody, with the sensor model's percepts (--sim-percepts) and MCL (--localizer mcl),
recording every stream to a real MCAP log for FRAMES camera frames. The logs are then compared message by message.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from player.__main__ import CoreOptions, build_core, make_body, parse_args
from player.dock import Dock
from player.outlets import Outlets
from player.recorder import LogRecorder
from protocol.log_reader import LogReader
from protocol.messages import (
    PLAYER_STREAMS,
    Environment,
    Particles,
    Percepts,
    PlayerStatus,
    PoseEstimate,
    TextLog,
)
from protocol.schema import Message

FRAMES = 45
WALL_CLOCK = (PlayerStatus.TYPE, TextLog.TYPE)  # rates and log lines of the wall clock: not the run's


def recorded_run(seed: int, directory: Path, options: tuple[str, ...] = ("--sim-percepts",)) -> list[Message]:
    """The messages a seeded player records in FRAMES frames (without those of the wall clock)."""
    args = parse_args(["--sim", "--no-camera", "--localizer", "mcl", "--seed", str(seed), *options])
    body = make_body(args)
    try:
        core = build_core(body, CoreOptions.from_args(args))
        dock = Dock(name="p", team=1, number=2, streams=PLAYER_STREAMS, commands=core.commands.names, port=0)
        recorder = LogRecorder(directory)
        core.dock = Outlets(dock, [recorder])
        for _ in range(FRAMES):
            core.step()
        path = recorder.stop()
    finally:
        body.close()
    with LogReader(path) as reader:
        return [m.message for m in reader if m.message.TYPE not in WALL_CLOCK]


def of_type(messages: list[Message], kind: type[Message]) -> list[Message]:
    return [m for m in messages if isinstance(m, kind)]


def differ(a: list[Message], b: list[Message], kind: type[Message]) -> bool:
    """Whether the runs' messages of `kind` (as many in each) differ somewhere."""
    ours, theirs = of_type(a, kind), of_type(b, kind)
    assert len(ours) == len(theirs) >= FRAMES - 1, kind.TYPE
    return any(x != y for x, y in zip(ours, theirs))


def test_the_same_seed_records_the_same_run_and_another_seed_another(tmp_path: Path) -> None:
    a, b, c = (recorded_run(seed, tmp_path / name) for seed, name in ((11, "a"), (11, "b"), (12, "c")))
    assert {"environment", "pose_estimate", "particles", "ground_truth", "joint_states"} <= {m.TYPE for m in a}
    assert len(a) == len(b) and all(type(x) is type(y) and x == y for x, y in zip(a, b))  # identical bodies
    assert differ(a, c, Environment)  # ME is not random: the sensor model's percepts differ
    assert differ(a, c, PoseEstimate) and differ(a, c, Particles)


def test_the_seed_reaches_mcl(tmp_path: Path) -> None:
    """Without percepts (vision on no image) only MCL's own random stream can tell two seeds apart."""
    a, c = (recorded_run(seed, tmp_path / name, ()) for seed, name in ((11, "a"), (12, "c")))
    assert not any(m.objects for m in of_type(a, Percepts))  # nothing seen
    assert not differ(a, c, Environment) and differ(a, c, Particles)


def first_draws(rng: np.random.Generator) -> np.ndarray:
    """The first numbers `rng` drew, however far it has drawn since (a new generator on its seed sequence)."""
    return np.random.default_rng(rng.bit_generator.seed_seq).random(8)


def test_one_seed_gives_the_sensor_model_mcl_and_srl_streams_of_their_own() -> None:
    args = parse_args(["--sim", "--no-camera", "--localizer", "mcl", "--seed", "11", "--sim-percepts"])
    body = make_body(args)
    try:
        core = build_core(body, CoreOptions.from_args(args))
        rngs = {
            "sensor model": core.percept_stand_in.model.rng,  # type: ignore[union-attr]
            "mcl": core.localization.active.rng,  # type: ignore[attr-defined]
            "srl": core.localization.select("srl").rng,  # type: ignore[attr-defined]
        }
    finally:
        body.close()
    assert all(rng.bit_generator.seed_seq.entropy == 11 for rng in rngs.values())  # each of them the run's seed
    draws = {name: first_draws(rng) for name, rng in rngs.items()}
    # SimBody's own streams: SeedSequence(seed).spawn(3) (camera noise, the retired odometry's, accelerometer).
    for i, child in enumerate(np.random.SeedSequence(11).spawn(3)):
        draws[f"body's stream {i}"] = np.random.default_rng(child).random(8)
    for (a, x), (b, y) in itertools.combinations(draws.items(), 2):
        assert not np.array_equal(x, y), f"the {a} and the {b} draw the same numbers from one seed"
