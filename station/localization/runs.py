"""Recording scripted runs: the walking robot in the simulator, its percepts, odometry and ground truth in an MCAP log.

The player's own Core runs the robot (real walk engine, real motion odometry) with the scenario's
Driver as its planner, on sim.harness (station.player_controllers.CoreController). Percepts come
either from the player's vision on the rendered camera image (`source="vision"`), or from the
simulated-percept sensor model (`source="model"`, sim.percept_model: ground truth plus noise, no
camera: faster, and independent of vision). Per camera frame the log holds, in this order: Percepts,
LinePercepts, Odometry (the Core's motion odometry, what the localizers are given), GroundTruth, and
the Core's own Environment and PoseEstimate (for viewing the run in the station's replay). A TextLog
from "scenario" at the start names the run (JSON), one from "kidnap" marks each kidnap. Replaying
such a log (station.localization.evaluation) gives every localizer exactly the same input.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from protocol.log_writer import LogWriter
from protocol.messages import GroundTruth, LinePercepts, Odometry, Percepts, SensorFrame, TextLog
from sim.body import SimBody
from sim.config import SimConfig
from sim.harness import Harness
from sim.percept_model import PerceptModelConfig, SimulatedPercepts, StandIn
from station.localization.scenarios import Driver, Scenario
from station.player_controllers import CoreController

SCENARIO_SOURCE = "scenario"
KIDNAP_SOURCE = "kidnap"
FPS = 30  # camera frames per simulated second


SOURCES = ("vision", "model")


class _Recording(StandIn):
    """The stand-in, remembering what it gave the Core this frame."""

    last: tuple[Percepts, LinePercepts | None]

    def __call__(self, frame: SensorFrame) -> tuple[Percepts, LinePercepts]:
        self.last = super().__call__(frame)
        return self.last  # type: ignore[return-value]


class _Watched:
    """The Core's vision, remembering the percepts and lines of its last frame (everything else passes through)."""

    def __init__(self, vision: Any) -> None:
        self._vision = vision
        self.last: tuple[Percepts, LinePercepts | None] = (Percepts(0.0, -1), None)

    def process(self, frame: SensorFrame, *args: Any) -> Any:
        self.last = (Percepts(frame.time, frame.frame), None)  # what the Core falls back to if vision raises
        result = self._vision.process(frame, *args)
        self.last = (result.percepts, result.lines)
        return result

    def __getattr__(self, name: str) -> Any:
        return getattr(self._vision, name)


def record(
    scenario: Scenario, path: str | Path, percepts: PerceptModelConfig | None = None, source: str = "model"
) -> Path:
    """Run `scenario` in a fresh simulator and write its log to `path` (a new file); returns the path.

    `source`: "vision" (the player's vision on the camera image) or "model" (the sensor model, with
    `percepts` as its settings)."""
    if source not in SOURCES:
        raise ValueError(f"source must be one of {', '.join(SOURCES)}, got {source!r}")
    start = scenario.start
    camera = source == "vision"
    kidnaps = list(scenario.kidnaps)
    description = {
        "name": scenario.name,
        "duration": scenario.duration,
        "seed": scenario.seed,
        "start": [start.x, start.y, start.theta],
        "kidnaps": [k.time for k in kidnaps],
        "percepts": "player.vision" if camera else "sim.percept_model.SimulatedPercepts",
    }
    with SimBody(SimConfig(seed=scenario.seed, camera=camera, start_pose=(start.x, start.y, start.theta))) as body:
        player = CoreController(body, planner=Driver(scenario, body))
        core = player.core
        watched: _Recording | _Watched
        if camera:
            watched = core.vision = _Watched(core.vision)
        else:
            watched = core.percept_stand_in = _Recording(body, SimulatedPercepts(percepts, seed=scenario.seed))
        with LogWriter(path) as log:

            def log_frame(frame: SensorFrame, truth: GroundTruth) -> None:
                seen, lines = watched.last
                log.write(seen)
                if lines is not None:
                    log.write(lines)
                log.write(Odometry(frame.time, core.motion.odometry))
                log.write(truth)
                for message in (core.me.environment, core.localization.estimate):
                    if message is not None:
                        log.write(message)

            harness = Harness(body, player, on_frame=log_frame, answer_last=True)
            log.write(TextLog(0.0, "INFO", SCENARIO_SOURCE, json.dumps(description)))
            for _ in range(round(scenario.duration * FPS)):
                if kidnaps and body.time >= kidnaps[0].time:
                    to = kidnaps.pop(0).destination(body.ground_truth().robot)
                    body.place_robot(to.x, to.y, to.theta)  # carried away: the player is not told (no restart)
                    log.write(TextLog(body.time, "INFO", KIDNAP_SOURCE, json.dumps([to.x, to.y, to.theta])))
                harness.run(frames=1)
    return Path(path)
