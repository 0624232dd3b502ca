"""One walk training put together from its options: the init file, the fitness, the backend, the folder.

`cerberus train` and the station's training panel both build their Trainer here, so the two run
the same training. Simulator backends: serial, pool (processes on this machine), ray (a cluster);
`robot` sends the trials to a running player over a PlayerLink.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from player.motion.walk_params import WalkParams
from sim.training_supervisor import TrialSettings
from station.link import PlayerLink
from station.training.evaluators import Evaluator, make_evaluator
from station.training.init_file import load_init_file
from station.training.odometry_trial import OdometryCheck, OdometryWalkFitness
from station.training.robot_fitness import Course, RobotFitness
from station.training.sim_fitness import DEFAULT_FORWARD, SimWalkFitness
from station.training.trainer import Fitness, SimFitness, Trainer, TrainingStatus
from station.training.walk_genes import base_params, check_bounds, gene_names, only_genes, save_best

BACKENDS = ("serial", "pool", "ray", "robot")
DEFAULT_INIT = Path(__file__).resolve().parent / "walk_init.txt"


@dataclass(frozen=True)
class TrainingOptions:
    """Everything a walk training needs besides a robot link."""

    init_file: str | Path = DEFAULT_INIT
    folder: str | Path = "training"
    seed: int = 0
    backend: str = "pool"
    workers: int | None = None  # pool / local Ray processes (default: one per CPU)
    ray_address: str | None = None  # None: a local Ray; "auto" or "ray://host:port": a cluster
    walk_file: str | Path | None = None  # the walk.toml genes are decoded onto (default: the player's)
    motion_time: float = 6.0  # s, MOTIONTIME
    tries: int = 3  # NUMOFTRY (simulator); robot trials use 1 unless robot_tries says otherwise
    robot_tries: int = 1
    forward: float = DEFAULT_FORWARD  # m/s, the simulator trial's walk request
    fall_penalty: float = 1.0  # m
    drift_penalty: float = 0.0  # m per m
    course: Course = Course()
    genes: tuple[str, ...] = ()  # train only these of the init file's genes (empty: all of them)
    odometry: OdometryCheck | None = None  # simulator: judge each candidate's odometry too (None: distance alone)

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}")


class TrainingSession:
    """A Trainer and what it holds (workers, a link): `close()` releases them."""

    def __init__(
        self,
        options: TrainingOptions,
        link: PlayerLink | None = None,
        on_status: Callable[[TrainingStatus], None] | None = None,
    ) -> None:
        """Raises InitFileError, ValueError (bad options or bounds) or CheckpointError before anything starts."""
        self.options = options
        config = load_init_file(options.init_file)
        if options.genes:
            config = only_genes(config, options.genes)
        check_bounds(config)
        self.names = gene_names(config)
        self.base: WalkParams = base_params(options.walk_file)
        self.evaluator: Evaluator | None = None
        fitness: Fitness
        self.trial_settings = TrialSettings(
            motion_time=options.motion_time,
            tries=options.tries,
            fall_penalty=options.fall_penalty,
            drift_penalty=options.drift_penalty,
            seed=options.seed,
        )
        self.sim_trial = SimWalkFitness.create(self.names, self.base, self.trial_settings, options.forward)
        if options.backend == "robot":
            if link is None:
                raise ValueError("the robot backend needs a player (cerberus train --player HOST:PORT)")
            fitness = RobotFitness(link, self.names, self.base, options.course, tries=options.robot_tries)
        else:
            self.evaluator = make_evaluator(options.backend, options.workers, options.ray_address)
            trial: SimWalkFitness | OdometryWalkFitness = self.sim_trial
            if options.odometry is not None:
                trial = OdometryWalkFitness.create(self.sim_trial, options.odometry)
            fitness = SimFitness(trial, self.evaluator)
        self.trainer = Trainer(config, fitness, options.folder, options.seed, self._save_walk, on_status)

    def _save_walk(self, genes: Sequence[float], path: Path) -> Path:
        speed = max(self.options.forward, self.base.max_forward)  # the simulator trained at this request
        overrides = {} if self.options.backend == "robot" else {"max_forward": speed}
        return save_best(genes, self.names, self.base, path, **overrides)

    def run(self) -> TrainingStatus:
        return self.trainer.run()

    def stop(self) -> None:
        self.trainer.stop()

    def close(self) -> None:
        if self.evaluator is not None:
            self.evaluator.close()
            self.evaluator = None

    def __enter__(self) -> TrainingSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
