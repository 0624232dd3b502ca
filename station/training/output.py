"""The training's files in its output folder, rewritten from the ES history after every generation.

- output.txt: the report's file, one line per generation with that generation's best individual
  (the report appends "the currently calculated ones" before the next generation starts) and the
  overall best's fitness; a '#' header names the columns;
- history.csv and history.json: every generation's statistics (best, mean, median, worst, overall
  best, mean step size per gene), for plots and benchmarks;
- best.json: the N best individuals overall (genes, step sizes, fitness, where they were born);
- walk.toml (walk trainings): the overall best as walk parameters the player loads
  (cerberus-player reads player/config/walk.toml; copy it there).

Rewriting the whole files (atomically) rather than appending keeps them consistent with the
checkpoint whatever moment a run was stopped and resumed at.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path

from station.training.es import EvolutionStrategy

OUTPUT_TXT = "output.txt"
HISTORY_CSV = "history.csv"
HISTORY_JSON = "history.json"
BEST_JSON = "best.json"
BEST_WALK = "walk.toml"


def write_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` so that a reader (or a crash) never sees half a file."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def output_txt(es: EvolutionStrategy) -> str:
    """The report's output.txt: per generation its best individual's fitness and genes, and the overall best."""
    names = es.config.gene_names
    lines = [
        "# Cerberus walk training (report Sec. 6.5): the best individual of every generation",
        "# generation evaluations best_fitness overall_best_fitness " + " ".join(names),
    ]
    for r in es.history:
        genes = " ".join(f"{g:.6g}" for g in r.best_genes)
        lines.append(f"{r.generation} {r.evaluations} {r.best:.6f} {r.overall_best:.6f} {genes}")
    return "\n".join(lines) + "\n"


def history_csv(es: EvolutionStrategy) -> str:
    names = es.config.gene_names
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(
        [
            "generation",
            "evaluations",
            "best",
            "mean",
            "median",
            "worst",
            "overall_best",
            *(f"sigma_{n}" for n in names),
            *(f"best_{n}" for n in names),
        ]
    )
    for r in es.history:
        writer.writerow(
            [
                r.generation,
                r.evaluations,
                r.best,
                r.mean,
                r.median,
                r.worst,
                r.overall_best,
                *r.mean_sigma,
                *r.best_genes,
            ]
        )
    return out.getvalue()


class OutputFiles:
    """The output folder of one training; `write(es)` after every generation."""

    def __init__(self, folder: str | Path, save_walk: Callable[[Sequence[float], Path], Path] | None = None) -> None:
        """`save_walk(genes, path)` writes an individual as walk parameters (None: not a walk training)."""
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.save_walk = save_walk

    def write(self, es: EvolutionStrategy) -> None:
        write_atomic(self.folder / OUTPUT_TXT, output_txt(es))
        write_atomic(self.folder / HISTORY_CSV, history_csv(es))
        plain = {"gene_names": list(es.config.gene_names), "generations": [r.to_plain() for r in es.history]}
        write_atomic(self.folder / HISTORY_JSON, json.dumps(plain, indent=1) + "\n")
        best = {"gene_names": list(es.config.gene_names), "best": [b.to_plain() for b in es.best]}
        write_atomic(self.folder / BEST_JSON, json.dumps(best, indent=1) + "\n")
        if self.save_walk is not None and es.best:
            tmp = self.folder / f".{BEST_WALK}.tmp.toml"
            self.save_walk(es.best[0].genes, tmp)
            os.replace(tmp, self.folder / BEST_WALK)
