"""Config checks at the CLIs' doors, before anything runs or is written.

- :func:`run_cli` checks the command line's overrides for unknown keys (with the nearest valid key) before
  Hydra composes the config; Hydra itself would refuse them, but without a suggestion.
- :class:`ValidateConfig`, a Hydra callback named in each primary config, validates the composed config
  of a run, or of every job of a sweep, before Hydra creates an output folder or launches a job.

Both end the process with exit code 2 and one message on stderr, as argparse does for bad arguments.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from sgnav.config.check import ConfigError, find_key, suggest, validate
from sgnav.config.schema import GROUPS, SCHEMAS, writable

EXIT_CODE = 2
BASIC_SWEEPER = "hydra._internal.core_plugins.basic_sweeper.BasicSweeper"


def refuse(error: ConfigError) -> None:
    """Report ``error`` on stderr and exit with :data:`EXIT_CODE`."""
    sys.stderr.write(f"sgnav: {error}\n")
    sys.stderr.flush()
    raise SystemExit(EXIT_CODE)


def unknown_overrides(overrides: list[str], schema: type) -> list[str]:
    """One problem per ``key=value`` override whose key is not in ``schema`` (``+key`` appends, ``~key``
    deletions, group choices and ``hydra.*`` are left to Hydra and to the composed config's check)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except Exception:  # a syntax error: Hydra reports it in its own words
        return []
    problems = []
    for o in parsed:
        key = o.key_or_group
        if o.is_add() or o.is_force_add() or o.is_delete() or o.package is not None:
            continue
        if key.split(".")[0] == "hydra" or "/" in key or key in GROUPS:
            continue
        if not find_key(key, schema):
            problems.append(f"{key}: unknown key{suggest(key, schema)}")
    return problems


def run_cli(main: Callable[[], Any], schema: str) -> None:
    """Run the Hydra-decorated ``main`` of a CLI whose config follows ``SCHEMAS[schema]``, after checking
    the overrides on its command line."""
    from hydra._internal.utils import get_args_parser

    args, _ = get_args_parser().parse_known_args(sys.argv[1:])
    problems = unknown_overrides(list(args.overrides or []), SCHEMAS[schema])
    if problems:
        refuse(ConfigError(problems))
    main()


def sweep_jobs(config: DictConfig) -> Iterator[DictConfig]:
    """Every job config of the sweep that Hydra's basic sweeper would launch from ``config``."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser

    params = [f"{k}={v}" for k, v in (config.hydra.sweeper.get("params") or {}).items()]
    arguments = [*params, *OmegaConf.to_container(config.hydra.overrides.task, resolve=False)]
    loader = GlobalHydra.instance().config_loader()
    overrides = OverridesParser.create(config_loader=loader).parse_overrides(arguments)
    for batch in BasicSweeper.split_arguments(overrides, None):
        for job in batch:
            yield loader.load_sweep_config(config, list(job))


class ValidateConfig(Callback):
    """Hydra callback: refuse an invalid config before the run (or any job of a sweep) starts."""

    def __init__(self, schema: str) -> None:
        self.schema = SCHEMAS[schema]

    def problems(self, config: DictConfig, folder_key: str) -> list[str]:
        """What is wrong with a job's ``config``, and whether Hydra can create its folder ``folder_key``."""
        folder = str(OmegaConf.select(config, folder_key))
        found = [f"{folder_key} = {folder!r}: {allowed}" for _, _, allowed in writable(folder_key, folder)]
        try:
            validate(config, self.schema)
        except ConfigError as err:
            found = err.problems + found
        return found

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        found = self.problems(config, "hydra.run.dir")
        if found:
            refuse(ConfigError(found))

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        if config.hydra.sweeper._target_ != BASIC_SWEEPER:
            return  # another sweeper picks its own jobs; each job still validates when it starts
        found: dict[str, None] = {}  # ordered and without repeats: sweeps repeat one fault in many jobs
        for job in sweep_jobs(config):
            for problem in self.problems(job, "hydra.sweep.dir"):
                found[problem] = None
        if found:
            refuse(ConfigError(list(found)))
