"""The localizer in use, chosen at run time: S-Loc on My Environment, S-Loc on raw percepts, MCL or SRL.

The Core calls `update` once per camera frame whatever runs. `select(name)` (the `set_localizer`
command) starts the chosen localizer from the current estimate, so switching does not lose the
pose; only the localizer in use runs (MCL's 1,000 particles cost nothing while S-Loc runs).
`monitor` yields the messages the stations asked for: the estimate, and a particle filter's samples.
Every localizer works on the map of the goal our team defends; `use_map` gives them a new one when the
teams change ends.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator

from player.commands import CommandTable
from player.localization.landmarks import DEFAULT_MAP, LandmarkMap, pose_on
from player.localization.localizer import Localizer, Placement
from player.localization.mcl import MonteCarloLocalization, load_mcl_params
from player.localization.sloc import SLoc, SLocParams
from player.localization.srl import SensorResettingLocalization, load_srl_params
from protocol.messages import Environment, LinePercepts, Particles, Percepts, Pose2D, PoseEstimate
from protocol.schema import Message

LOCALIZERS: tuple[str, ...] = ("sloc", "sloc_raw", "mcl", "srl")


def make_localizer(name: str, landmarks: LandmarkMap = DEFAULT_MAP, seed: int | None = None) -> Localizer:
    """A localizer by name on `landmarks`, with its shipped parameters (player/config/sloc.toml, mcl.toml).

    `seed`: the run's seed (cerberus-player --seed), replacing mcl.toml's for the particle filters' random
    streams (each filter its own stream of it: protocol.random_streams), so that different seeds give different
    runs; None keeps mcl.toml's."""
    if name in ("sloc", "sloc_raw"):  # the same parameters, the input by name
        return SLoc(dataclasses.replace(SLocParams.load(), input="me" if name == "sloc" else "raw"), landmarks)
    if name in ("mcl", "srl"):
        observation, params = load_mcl_params()
        if seed is not None:
            params = dataclasses.replace(params, seed=seed)
        if name == "mcl":
            return MonteCarloLocalization(params, observation, landmarks)
        return SensorResettingLocalization(params, observation, load_srl_params(), landmarks)
    raise ValueError(f"no localizer {name!r}; localizers: {', '.join(LOCALIZERS)}")


class LocalizerSwitch:
    """Runs the selected localizer; `register` adds the set_localizer command."""

    def __init__(
        self,
        name: str = "sloc",
        factory: Callable[[str, LandmarkMap, int | None], Localizer] = make_localizer,
        landmarks: LandmarkMap = DEFAULT_MAP,
        seed: int | None = None,
    ) -> None:
        """`seed`: the run's seed, given to the factory with each localizer's name (see make_localizer)."""
        self._factory = factory
        self._seed = seed
        self.landmarks = landmarks
        self._made: dict[str, Localizer] = {}
        self.estimate: PoseEstimate | None = None
        self.active = self._get(name)

    @property
    def name(self) -> str:
        """The name of the localizer in use."""
        return self.active.name

    def update(
        self, environment: Environment | None, percepts: Percepts | None, lines: LinePercepts | None, odometry: Pose2D
    ) -> PoseEstimate:
        """One frame of the localizer in use."""
        self.estimate = self.active.update(environment, percepts, lines, odometry)
        return self.estimate

    def use_map(self, landmarks: LandmarkMap) -> None:
        """Localize on `landmarks` from now on (the teams changed ends): the estimate turns with the frame."""
        self.landmarks = landmarks
        for localizer in self._made.values():
            localizer.use_map(landmarks)
        if self.estimate is not None:  # what a switch of localizer would start from, until the next update
            self.estimate = pose_on(self.estimate, landmarks)

    def seed(self, place: Placement) -> None:
        """The robot may have been put at `place` (its kick-off place): the localizer in use holds it beside its
        estimate (Localizer.seed; the others start from the estimate when selected). `estimate` shows it from the
        next update on."""
        self.active.seed(place)

    def select(self, name: str) -> Localizer:
        """Use localizer `name` from now on, starting from the current estimate (ValueError for an unknown name)."""
        localizer = self._get(name)
        if localizer is not self.active:
            localizer.reset(self.estimate)
            self.active = localizer
        return localizer

    def monitor(self, wants: Callable[[str], bool]) -> Iterator[Message]:
        """The estimate and the samples (of a particle filter), if `wants` their stream."""
        if self.estimate is None:
            return
        if wants(PoseEstimate.TYPE):
            yield self.estimate
        if wants(Particles.TYPE):
            particles = self.active.particles(self.estimate.time)
            if particles is not None:
                yield particles

    def register(self, commands: CommandTable) -> None:
        """Add `set_localizer {name}` to the player's commands."""
        commands.add("set_localizer", self.set_localizer)

    def set_localizer(self, name: str = "") -> tuple[str, object]:
        """Switch the localizer: sloc (S-Loc on My Environment), sloc_raw (S-Loc on percepts), mcl or srl."""
        if not isinstance(name, str) or name not in LOCALIZERS:
            raise ValueError(f"name must be one of {', '.join(LOCALIZERS)}; got {name!r}")
        before = self.name
        self.select(name)
        return f"localizer {name} (was {before})", {"localizer": name, "localizers": list(LOCALIZERS)}

    def _get(self, name: str) -> Localizer:
        if name not in LOCALIZERS:
            raise ValueError(f"no localizer {name!r}; localizers: {', '.join(LOCALIZERS)}")
        if name not in self._made:
            self._made[name] = self._factory(name, self.landmarks, self._seed)
        return self._made[name]
