"""Genes <-> walk parameters: how an ES individual becomes a WalkParams the player's engine walks with.

The genes are named after the walk engine's parameters (player/motion/walk_params.py; the report's
11 by default). An individual is decoded onto base parameters (the player's walk.toml): integer
parameters (pStep) are rounded, every value is clipped to the engine's own range, and a hermite
locus whose centre would sit above its top (fLocDH > 0.9 fLocH, which the engine refuses) is
repaired by lowering the centre. So every individual the ES can make is a valid parameter set.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

from player.motion.walk_params import (
    DEFAULT_PATH,
    NUMERIC,
    REPORT_PARAMETERS,
    WalkParams,
    load_walk_params,
    save_walk_params,
)
from station.training.es import ESConfig

#: The fraction of the locus height its centre may reach (the engine's rule, walk_params.py).
MAX_DH_RATIO = 0.9
DH_MARGIN = 2e-6  # m
#: The walk training's genes when an init file names none: the report's 11, in its order.
WALK_GENES: tuple[str, ...] = tuple(REPORT_PARAMETERS)


def gene_names(config: ESConfig) -> tuple[str, ...]:
    """The walk parameters the genes stand for; ValueError if one is not a numeric walk parameter."""
    names = config.names or (WALK_GENES if config.n_params == len(WALK_GENES) else ())
    if len(names) != config.n_params:
        raise ValueError(
            f"the init file has {config.n_params} parameters but no 'names' line; a walk training needs the walk "
            f"parameters' names (the report's 11 are assumed for 11 genes: {' '.join(WALK_GENES)})"
        )
    unknown = [n for n in names if n not in NUMERIC]
    if unknown:
        raise ValueError(f"not walk parameters: {', '.join(unknown)}; numeric walk parameters: {', '.join(NUMERIC)}")
    return names


def only_genes(config: ESConfig, keep: Sequence[str]) -> ESConfig:
    """`config` narrowed to the genes named in `keep` (in the init file's order): the others are not trained and
    stay as in the walk.toml the genes are decoded onto. The learning rates follow the report's rules for the
    new number of genes (tau_i = 1 / sqrt(2 sqrt(n)), tau_o = 1 / sqrt(2 n)). ValueError names a gene the init
    file does not have."""
    names = gene_names(config)
    missing = [name for name in keep if name not in names]
    if missing or not keep:
        raise ValueError(
            f"--genes: {', '.join(missing) or 'none given'}: not genes of the init file; its genes: {' '.join(names)}"
        )
    index = [i for i, name in enumerate(names) if name in keep]
    n = len(index)

    def pick(values: tuple[float, ...]) -> tuple[float, ...]:
        return tuple(values[i] for i in index)

    return dataclasses.replace(
        config,
        n_params=n,
        names=tuple(names[i] for i in index),
        base=pick(config.base),
        upper=pick(config.upper),
        lower=pick(config.lower),
        sigma_min=pick(config.sigma_min),
        sigma_max=pick(config.sigma_max),
        tau_i=1 / math.sqrt(2 * math.sqrt(n)),
        tau_o=1 / math.sqrt(2 * n),
    )


def check_bounds(config: ESConfig) -> None:
    """ValueError naming a gene whose init-file bounds leave the walk engine's range."""
    for name, lo, hi in zip(gene_names(config), config.lower, config.upper):
        spec = NUMERIC[name]
        if lo < spec.lower or hi > spec.upper:
            raise ValueError(
                f"{name}: bounds {lo:g}..{hi:g} leave the walk engine's range {spec.lower:g}..{spec.upper:g}"
            )


def decode(genes: Sequence[float], names: Sequence[str], base: WalkParams, **overrides: float) -> WalkParams:
    """The walk parameters of an individual, on top of `base` (and `overrides`, e.g. max_forward)."""
    values: dict[str, float] = {}
    for name, gene in zip(names, genes):
        spec = NUMERIC[name]
        value = min(max(float(gene), spec.lower), spec.upper)
        values[name] = int(round(value)) if spec.integer else value
    values.update(overrides)
    merged = {**base.values(), **values}
    for height, dh in (("fLocH", "fLocDH"), ("bLocH", "bLocDH")):
        # A little below the limit, so that walk.toml's 6 decimals cannot push it over when loaded again.
        merged[dh] = max(0.0, min(merged[dh], MAX_DH_RATIO * merged[height] - DH_MARGIN))
    changed = {k: v for k, v in merged.items() if v != base.values()[k]}
    return base.replace(source="ES individual", **changed)


def base_params(path: str | Path | None = None) -> WalkParams:
    """The walk parameters individuals are decoded onto (the player's walk.toml by default)."""
    return load_walk_params(path if path is not None else DEFAULT_PATH)


def save_best(
    genes: Sequence[float], names: Sequence[str], base: WalkParams, path: str | Path, **overrides: float
) -> Path:
    """Write an individual as a walk.toml the player can load."""
    return save_walk_params(decode(genes, names, base, **overrides), path)
