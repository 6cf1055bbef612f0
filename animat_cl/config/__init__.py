"""Run configuration: frozen dataclasses grouped by concern, TOML in and out.

The sections live in ``config.sections`` (every constant of the model, with
its default from the paper, Tables 1-3, or from docs/model.md, and a
one-line description in the field's metadata ``doc``), their checks in
``config.fields``; ``Config`` joins them.  ``Config.from_dict`` overlays a nested dict on
the defaults and rejects unknown sections, unknown keys, wrongly typed and
out-of-range values with a ``ConfigError`` (a ``UserError``, so a
``ValueError``) that names the offending field.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import get_type_hints

import tomli_w

from animat_cl.config.fields import ConfigError, _coerce, read_toml, tomllib
from animat_cl.config.sections import (ALGORITHMS, DIVISIONS, FOLDS, GUARDS, INTEGRATORS, MATERNAL_X, MAX_STEPS, PRECISIONS,
                                       REST_MODES, STROKES, BodyConfig, CPGConfig, DevConfig, ESConfig, FitnessConfig,
                                       GenomeConfig, GRNConfig, SearchConfig, SwimConfig)

__all__ = ["ALGORITHMS", "BodyConfig", "CPGConfig", "Config", "ConfigError", "DevConfig", "DIVISIONS", "ESConfig", "FitnessConfig",
           "FOLDS", "GenomeConfig", "GRNConfig", "GUARDS", "INTEGRATORS", "LEGACY", "MATERNAL_X", "MAX_STEPS",
           "PRECISIONS", "REST_MODES", "STROKES", "SearchConfig", "SwimConfig", "_coerce", "field_docs", "read_toml", "tomllib"]

# Fields added after run files were already being written, with the value that
# gives the behaviour those files were made with.  A stored config that lacks
# one of them is read back with this value (``Config.from_stored_toml``), so an
# old run replays and resumes exactly as it was made; a new config gets the
# field's default.
LEGACY = {
    "body.spring_local": 0.0,          # no local spring rule (issue "Physical bodies")
    "body.min_area": 0.0,              # flat bodies swim (before the paper runs found them, docs/model.md)
    "body.stroke": "relative",         # stroke proportional to the rest length
    "es.reevaluate": False,            # elitists keep their first draw (issue "Trustworthy fitness")
    "fitness.guard": "off",            # no convergence guard (issue "Trustworthy fitness")
    "fitness.fold": "off",             # folding bodies swim (before the paper runs found them, docs/model.md)
    "dev.maternal_x": "linear",        # the paper's cues (issue 14: these three are also the defaults)
    "dev.division": "absolute",
    "dev.founders": 1,
    "swim.precision": "float64",       # the default before float32 (issue 11); every run file stores it anyway
    "es.draws": 1,                     # one draw per candidate, the latest draw for a parent (the paper's ES)
    "es.parent_mean": False,
    "es.novel_target": 0.0,            # the step-size floor is es.sigma_min
    "es.novel_gain": 2.0,
    "es.plan_quota": 0,                # no limit on parents of one body plan
    "es.restart_after": 0,             # no restarts: one population for the whole run
    "es.restart_gain": 0.05,
    "es.swim_budget": 0,               # no swim budget: es.generations alone ends a run
    "search.algorithm": "es",          # the evolution strategy
}


@dataclass(frozen=True)
class Config:
    """The whole configuration; one attribute per concern."""

    cpg: CPGConfig = field(default_factory=CPGConfig)
    body: BodyConfig = field(default_factory=BodyConfig)
    swim: SwimConfig = field(default_factory=SwimConfig)
    genome: GenomeConfig = field(default_factory=GenomeConfig)
    grn: GRNConfig = field(default_factory=GRNConfig)
    dev: DevConfig = field(default_factory=DevConfig)
    fitness: FitnessConfig = field(default_factory=FitnessConfig)
    es: ESConfig = field(default_factory=ESConfig)
    search: SearchConfig = field(default_factory=SearchConfig)

    @classmethod
    def sections(cls) -> dict[str, type]:
        hints = get_type_hints(cls)
        return {f.name: hints[f.name] for f in dataclasses.fields(cls)}

    @classmethod
    def from_dict(cls, data: dict) -> "Config":
        """Overlay ``{section: {key: value}}`` on the defaults (raises ``ConfigError``)."""
        if not isinstance(data, dict):
            raise ConfigError(f"config must be a table of sections, got {type(data).__name__}")
        sections = cls.sections()
        kwargs = {}
        for sec, values in data.items():
            if sec not in sections:
                raise ConfigError(f"config: unknown section [{sec}] (known: {', '.join(sections)})")
            if not isinstance(values, dict):
                raise ConfigError(f"config [{sec}] must be a table, got {type(values).__name__}")
            known = {f.name for f in dataclasses.fields(sections[sec])}
            for key in values:
                if key not in known:
                    raise ConfigError(f"config: unknown key {sec}.{key} (known: {', '.join(sorted(known))})")
            kwargs[sec] = sections[sec](**values)
        return cls(**kwargs)

    @classmethod
    def from_toml(cls, path: str | Path) -> "Config":
        """Read a TOML file; errors name the file."""
        path = Path(path)
        data = read_toml(path, "config file")
        try:
            return cls.from_dict(data)
        except ConfigError as e:
            raise ConfigError(f"config file {path}: {e}") from None

    @classmethod
    def from_toml_text(cls, text: str) -> "Config":
        return cls.from_dict(tomllib.loads(text))

    @classmethod
    def from_stored_toml(cls, text: str) -> "Config":
        """A config stored by an earlier run: fields it lacks take their ``LEGACY`` value, not the default."""
        data = tomllib.loads(text)
        for key, value in LEGACY.items():
            sec, name = key.split(".")
            if isinstance(data.get(sec, {}), dict):
                data.setdefault(sec, {}).setdefault(name, value)
        return cls.from_dict(data)

    def to_dict(self) -> dict:
        return {name: dataclasses.asdict(getattr(self, name)) for name in self.sections()}

    def to_toml(self, path: str | Path | None = None) -> str:
        """The config as TOML text; also written to ``path`` when given."""
        text = tomli_w.dumps(self.to_dict())
        if path is not None:
            Path(path).write_text(text)
        return text

    def replace(self, **sections: dict) -> "Config":
        """A copy with some fields changed: ``cfg.replace(swim={"dt": 0.01})``."""
        merged = self.to_dict()
        for sec, values in sections.items():
            if sec not in merged:
                raise ConfigError(f"config: unknown section [{sec}]")
            merged[sec].update(values)
        return Config.from_dict(merged)


def field_docs() -> dict[str, str]:
    """``{"section.key": description}`` for every field (for docs and --help)."""
    out = {}
    for sec, typ in Config.sections().items():
        for f in dataclasses.fields(typ):
            out[f"{sec}.{f.name}"] = f.metadata["doc"]
    return out
