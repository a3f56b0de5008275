"""What every command shares: options, errors, interrupts, output safety and help text.

* **Options** (`OUTPUT_HELP`, `Overwrite`, `Quiet`, `LogFile`, `config_option`): the same flag
  for the same thing in every command.
* **Errors**: bad input ends the command with one line on stderr,
  ``error: <parameter>: <what is wrong>; allowed: <range>``, and exit status 2 (`BadInput`);
  every parameter is checked (`Num`, `OneOf`, `settle`) before any file or folder is created.
* **Interrupts**: SIGINT (Ctrl-C) and SIGTERM end a command with one line saying where it
  stopped and exit status 128 + the signal's number (130, 143), never a traceback (`command`,
  `deferred`, `check_interrupt`); once the command has finished they are ignored to the exit.
* **Output safety** (`claim_folder`, `claim_file`): an output that holds anything but this
  command's own record of the same parameters (``command.json``) or of a run that failed is
  refused unless ``--overwrite``; ``--overwrite`` also does this command's own output again.
* **Help** (`h`, `new_app`): in a terminal, Rich panels with the markup of the texts escaped (so
  ``[σ]`` and ``[packing]`` survive); through a pipe, plain text, one line per option.
"""

from __future__ import annotations

import contextlib
import functools
import json
import logging
import math
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console
from rich.markup import escape

try:  # typer from 0.2x on carries its own copy of click
    from typer._click import core as click_core
    from typer._click import exceptions as click_exceptions
except ImportError:  # pragma: no cover - older typer, on the click package
    from click import core as click_core  # type: ignore[no-redef]
    from click import exceptions as click_exceptions  # type: ignore[no-redef]

__all__ = [
    "RECORD",
    "BadInput",
    "Bool",
    "Interrupted",
    "LogFile",
    "Num",
    "OneOf",
    "Overwrite",
    "Quiet",
    "Rule",
    "Session",
    "Text",
    "check_interrupt",
    "claim_file",
    "claim_folder",
    "command",
    "config_option",
    "deferred",
    "existing_file",
    "file_output",
    "h",
    "is_default",
    "main",
    "new_app",
    "option_rules",
    "read_config",
    "session",
    "settle",
]

F = TypeVar("F", bound=Callable[..., Any])

# ------------------------------------------------------------------------------------------------
# Help text
# ------------------------------------------------------------------------------------------------
#: Rich help panels in a terminal; plain click help (not wrapped) through a pipe or into a file.
RICH_HELP: bool = sys.stdout.isatty() and os.environ.get("TERM") != "dumb"
MARKUP_MODE: Any = "rich" if RICH_HELP else None
#: Plain help is not wrapped: one line per option, whatever reads it.
_PLAIN_WIDTH = 100_000


def h(text: str) -> str:
    """A help text as the help formatter must receive it: Rich markup escaped in a terminal."""
    return escape(text) if RICH_HELP else text


def new_app(help: str, **kwargs: Any) -> typer.Typer:
    """A typer application with the help conventions of this module."""
    settings = dict(kwargs.pop("context_settings", {}))
    if not RICH_HELP:
        settings.update(max_content_width=_PLAIN_WIDTH, terminal_width=_PLAIN_WIDTH)
    return typer.Typer(
        help=h(help),
        rich_markup_mode=MARKUP_MODE,
        pretty_exceptions_enable=False,
        no_args_is_help=kwargs.pop("no_args_is_help", True),
        context_settings=settings,
        **kwargs,
    )


def _print_version(value: bool) -> None:
    if value:
        from foamshear._version import __version__

        typer.echo(f"foamshear {__version__}")
        raise typer.Exit()


def root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_print_version, is_eager=True, help="print the version and exit"
        ),
    ] = False,
) -> None:
    """The options of ``foamshear`` itself (the callback of the top application)."""


# ------------------------------------------------------------------------------------------------
# The option vocabulary
# ------------------------------------------------------------------------------------------------
Overwrite = Annotated[
    bool,
    typer.Option(
        "--overwrite",
        help=h(
            "replace the output there: another one, or this command's own of the same parameters "
            "(done again)"
        ),
    ),
]
Quiet = Annotated[
    bool, typer.Option("--quiet", "-q", help=h("print the result only: no progress, no notes"))
]
LogFile = Annotated[
    Path | None,
    typer.Option(
        "--log-file",
        help=h("append every message, with the time, to this file"),
        dir_okay=False,
    ),
]


def config_option(tables: str) -> Any:
    """The ``--config FILE`` option of a command that reads the TOML ``tables``."""
    return typer.Option(
        "--config",
        "-c",
        help=h(f"TOML file of parameters (tables {tables}); flags override it"),
        dir_okay=False,
    )


# ------------------------------------------------------------------------------------------------
# Errors
# ------------------------------------------------------------------------------------------------
class BadInput(Exception):
    """A parameter or input file that cannot be used: one line, exit status 2."""

    def __init__(self, parameter: str, what: str, allowed: str) -> None:
        super().__init__(f"{parameter}: {what}; allowed: {allowed}")
        self.parameter, self.what, self.allowed = parameter, what, allowed

    @property
    def line(self) -> str:
        """The line printed on stderr."""
        return f"error: {self.parameter}: {self.what}; allowed: {self.allowed}"


def _show(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, str):
        return repr(value)
    return str(value)


@dataclass(frozen=True)
class Num:
    """A number parameter: finite, within bounds, optionally an integer, with its unit."""

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    unit: str = ""
    integer: bool = False

    def allowed(self) -> str:
        """The range as the error message and the help text say it."""
        kind = "an integer" if self.integer else "a number"
        parts = [
            f"{op} {_show(float(v)) if not self.integer else int(v)}"
            for op, v in ((">", self.gt), (">=", self.ge), ("<", self.lt), ("<=", self.le))
            if v is not None
        ]
        text = f"{kind} {' and '.join(parts)}" if parts else f"a finite {kind[2:].lstrip()}"
        return f"{text} {self.unit}".strip()

    def check(self, label: str, value: Any) -> Any:
        """``value`` if allowed, else `BadInput` naming ``label``."""
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise BadInput(label, f"{_show(value)} is not a number", self.allowed())
        if self.integer and (isinstance(value, float) and not float(value).is_integer()):
            raise BadInput(label, f"{_show(value)} is not an integer", self.allowed())
        if not math.isfinite(value):
            raise BadInput(label, f"{_show(value)} is not a finite number", self.allowed())
        bad = (
            (self.gt is not None and not value > self.gt)
            or (self.ge is not None and not value >= self.ge)
            or (self.lt is not None and not value < self.lt)
            or (self.le is not None and not value <= self.le)
        )
        if bad:
            raise BadInput(label, f"{_show(value)} is out of range", self.allowed())
        return int(value) if self.integer else value


@dataclass(frozen=True)
class OneOf:
    """A parameter taking one of a few words."""

    choices: tuple[str, ...]

    def allowed(self) -> str:
        """The words, as the error message says them."""
        return ", ".join(self.choices)

    def check(self, label: str, value: Any) -> Any:
        """``value`` if it is one of the words, else `BadInput` naming ``label``."""
        if value is None or value in self.choices:
            return value
        raise BadInput(label, f"{_show(value)} is not known", self.allowed())


@dataclass(frozen=True)
class Bool:
    """A true/false parameter (from a config file: a TOML boolean)."""

    def allowed(self) -> str:
        """As the error message says it."""
        return "true or false"

    def check(self, label: str, value: Any) -> Any:
        """``value`` if a boolean, else `BadInput` naming ``label``."""
        if value is None or isinstance(value, bool):
            return value
        raise BadInput(label, f"{_show(value)} is not true or false", self.allowed())


@dataclass(frozen=True)
class Text:
    """A free-text parameter (from a config file: a TOML string)."""

    def allowed(self) -> str:
        """As the error message says it."""
        return "a string"

    def check(self, label: str, value: Any) -> Any:
        """``value`` if a string (a path flag's value as its string), else `BadInput` naming
        ``label``."""
        if isinstance(value, os.PathLike):
            return os.fspath(value)
        if value is None or isinstance(value, str):
            return value
        raise BadInput(label, f"{_show(value)} is not a string", self.allowed())


Rule = Num | OneOf | Bool | Text


def flag_name(name: str) -> str:
    """The flag of a Python parameter name: ``omega_min`` -> ``--omega-min``."""
    return "--" + name.replace("_", "-")


#: TOML tables a ``--config`` file may hold (each command reads its own).
CONFIG_TABLES = (
    "packing",
    "oscillatory",
    "steady",
    "quasistatic",
    "analyze",
    "linear",
    "theory",
    "reproduce",
    "experiment.synth",
    "experiment.analyze",
    "experiment.calibrate",
)


def read_config(path: Path | None) -> dict[str, dict[str, Any]]:
    """The tables of a ``--config`` TOML file (nested tables flattened to ``a.b``)."""
    import tomllib

    if path is None:
        return {}
    where = str(path)
    if not path.is_file():
        raise BadInput("--config", f"{where!r} does not exist", "a TOML file")
    try:
        raw = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise BadInput("--config", f"{where!r} is not valid TOML ({exc})", "a TOML file") from None
    tables: dict[str, dict[str, Any]] = {}
    for name, value in raw.items():
        if name == "experiment" and isinstance(value, dict):
            for sub, v in value.items():
                tables[f"experiment.{sub}"] = v
        else:
            tables[name] = value
    for name, value in tables.items():
        if not isinstance(value, dict):  # a key outside every table
            raise BadInput(
                "--config",
                f"{where!r} sets {name} outside a table (put it in one, e.g. [oscillatory])",
                "tables " + ", ".join(f"[{t}]" for t in CONFIG_TABLES),
            )
        if name not in CONFIG_TABLES:
            raise BadInput(
                "--config",
                f"{where!r} holds an unknown table [{name}]",
                "tables " + ", ".join(f"[{t}]" for t in CONFIG_TABLES),
            )
    # the tables of the simulation's parameter models are checked whichever command reads the
    # file: a typo in a table that this command does not use is still one
    from foamshear.model.params import (
        OscillatoryConfig,
        PackingConfig,
        QuasistaticParams,
        SteadyConfig,
    )

    models: dict[str, Any] = {"packing": PackingConfig, "oscillatory": OscillatoryConfig,
                              "steady": SteadyConfig, "quasistatic": QuasistaticParams}  # fmt: skip
    for name, model in models.items():
        for key in tables.get(name, {}):
            if key not in model.model_fields:
                raise BadInput(
                    "--config",
                    f"unknown key {key!r} in {where!r} [{name}]",
                    ", ".join(model.model_fields),
                )
    return tables


def settle(
    ctx: click_core.Context,
    rules: dict[str, Rule],
    config: dict[str, dict[str, Any]] | None = None,
    table: str | None = None,
    config_path: Path | None = None,
) -> dict[str, Any]:
    """The values of a command's parameters, each checked against its rule.

    A flag given on the command line wins over the value of the ``--config`` table, which wins
    over the flag's default.  An error names the flag, or the key, file and table it came from.
    """
    values = {k: ctx.params.get(k) for k in rules}
    labels = {k: flag_name(k) for k in rules}
    given = {
        k
        for k in rules
        if ctx.get_parameter_source(k)
        in (click_core.ParameterSource.COMMANDLINE, click_core.ParameterSource.ENVIRONMENT)
    }
    if config and table and table in config:
        for key, value in config[table].items():
            if key not in rules:
                raise BadInput(
                    "--config",
                    f"unknown key {key!r} in {str(config_path)!r} [{table}]",
                    ", ".join(rules),
                )
            if key not in given:
                values[key] = value
                labels[key] = f"{key} in {config_path} [{table}]"
    return {k: rules[k].check(labels[k], values[k]) for k in rules}


def option_rules(*tables: dict[str, Rule]) -> Callable[[F], F]:
    """Mark a command with the rules of its options (the first table naming one wins), so that
    a value click cannot convert (``--omega abc``) is reported with the range, as `settle` does
    for a value it can."""
    merged: dict[str, Rule] = {}
    for table in tables:
        for name, rule in table.items():
            merged.setdefault(name, rule)

    def mark(fn: F) -> F:
        fn.option_rules = merged  # type: ignore[attr-defined]
        return fn

    return mark


def _rule_of(ctx: click_core.Context | None, name: str) -> Rule | None:
    """The rule `option_rules` gave option ``name`` of the command of ``ctx``, if any."""
    fn = getattr(getattr(ctx, "command", None), "callback", None)
    while fn is not None:
        rules = getattr(fn, "option_rules", None)
        if rules is not None:
            return rules.get(name)  # type: ignore[no-any-return]
        fn = getattr(fn, "__wrapped__", None)
    return None


def is_default(ctx: click_core.Context, name: str) -> bool:
    """True if parameter ``name`` was not given (its value is the default)."""
    source = ctx.get_parameter_source(name)
    return source is None or source is click_core.ParameterSource.DEFAULT


def rules_from_model(model: Any, units: dict[str, str] | None = None) -> dict[str, Rule]:
    """`Num`, `OneOf` and `Bool` rules from the constraints of a pydantic model's fields."""
    import typing

    import annotated_types as at

    units = units or {}
    rules: dict[str, Rule] = {}
    for name, info in model.model_fields.items():
        ann = info.annotation
        args = [a for a in typing.get_args(ann) if a is not type(None)]
        base = args[0] if args and typing.get_origin(ann) is not typing.Literal else ann
        if typing.get_origin(ann) is typing.Literal:
            rules[name] = OneOf(tuple(typing.get_args(ann)))
            continue
        if base is bool:
            rules[name] = Bool()
            continue
        bounds: dict[str, float] = {}
        for m in info.metadata:
            for attr, cls in (("gt", at.Gt), ("ge", at.Ge), ("lt", at.Lt), ("le", at.Le)):
                if isinstance(m, cls):
                    bounds[attr] = getattr(m, attr)
        rules[name] = Num(**bounds, unit=units.get(name, ""), integer=base is int)
    return rules


def existing_file(parameter: str, path: Path, what: str) -> Path:
    """``path`` if it is a file, else `BadInput` (missing, or a folder)."""
    if path.is_dir():
        raise BadInput(parameter, f"{str(path)!r} is a folder", what)
    if not path.is_file():
        raise BadInput(parameter, f"{str(path)!r} does not exist", what)
    return path


# ------------------------------------------------------------------------------------------------
# Output safety
# ------------------------------------------------------------------------------------------------
#: The command's own record in an output folder: the command and its validated parameters.
RECORD = "command.json"


def _differences(old: dict[str, Any], new: dict[str, Any]) -> str:
    keys = [k for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
    shown = [f"{k} {_show(old.get(k))} there, {_show(new.get(k))} asked" for k in keys[:4]]
    return ", ".join(shown) + (", ..." if len(keys) > 4 else "")


def _jsonable(params: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(params, default=str))


@dataclass
class Claim:
    """An output folder a command may write: ``state`` is "new", "same" (its own record of the
    same parameters) or "overwrite" (``--overwrite``, or a run of this command that failed:
    ``failed`` says how)."""

    path: Path
    command: str
    params: dict[str, Any]
    state: str
    failed: str | None = None

    def write_record(self, failed: str | None = None) -> None:
        """Create the folder and write the command's record (once the input is validated); it
        becomes the session's output, marked ``failed`` if the command fails (`command`)."""
        from foamshear._version import __version__

        if failed is None:
            if self.failed is not None:
                session().note(f"replacing the failed '{self.command}' in {self.path}")
            session().claim = self
        self.path.mkdir(parents=True, exist_ok=True)
        record = {
            "command": self.command,
            "parameters": self.params,
            "foamshear_version": __version__,
            "written": time.strftime("%Y-%m-%dT%H:%M:%S"),
        }
        if failed is not None:
            record["failed"] = failed
        tmp = self.path / (RECORD + ".tmp")
        tmp.write_text(json.dumps(record, indent=2) + "\n")
        os.replace(tmp, self.path / RECORD)

    @contextmanager
    def withdrawn_if_refused(self, *scratch: Path) -> Iterator[None]:
        """Inside: work that may still refuse the input (`BadInput`) once the record is
        written; then a folder this command created ("new") is removed again, with its
        ``scratch`` files or folders, so that a refused command leaves nothing behind."""
        import shutil

        try:
            yield
        except BadInput:
            if self.state == "new":
                if session().claim is self:
                    session().claim = None
                for path in scratch:
                    if path.is_dir():
                        shutil.rmtree(path, ignore_errors=True)
                    else:
                        path.unlink(missing_ok=True)
                (self.path / RECORD).unlink(missing_ok=True)
                with contextlib.suppress(OSError):
                    self.path.rmdir()  # only if empty: nothing else is removed
            raise


def claim_folder(
    path: Path,
    command: str,
    params: dict[str, Any],
    overwrite: bool,
    parameter: str = "--output",
    legacy: Callable[[Path], bool] | None = None,
) -> Claim:
    """May ``command`` with ``params`` write into the folder ``path``?

    Yes if it does not exist or is empty ("new"), if it holds this command's record of the same
    parameters ("same": resume or skip), this command's record of a run that failed, or with
    ``overwrite`` (both "overwrite": replace, own output of the same parameters included); else
    `BadInput`.  Nothing else is ever replaced.
    ``legacy(path)`` may recognise the command's output written before records existed.
    """
    params = _jsonable(params)
    allowed = (
        "a new or empty folder, this command's own folder of the same parameters, or --overwrite"
    )
    if path.exists() and not path.is_dir():
        raise BadInput(parameter, f"{str(path)!r} is a file", "a folder")
    if not path.is_dir() or not any(path.iterdir()):
        return Claim(path, command, params, "new")
    record_path = path / RECORD
    if record_path.is_file():
        try:
            record = json.loads(record_path.read_text())
            old_command, old = record["command"], record["parameters"]
            failed = record.get("failed")
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            old_command, old, failed = None, None, None
        if old_command == command and isinstance(failed, str):
            return Claim(path, command, params, "overwrite", failed=failed)
        if old_command == command and old == params and not overwrite:
            return Claim(path, command, params, "same")
        if overwrite:
            return Claim(path, command, params, "overwrite")
        if old_command == command and isinstance(old, dict):
            raise BadInput(
                parameter,
                f"{str(path)!r} holds {'an' if command[:1] in 'aeiou' else 'a'} '{command}' "
                "output of other parameters "
                f"({_differences(old, params)})",
                allowed,
            )
        if not isinstance(old_command, str):
            raise BadInput(
                parameter,
                f"{str(path)!r} holds an unreadable record {RECORD} (not one foamshear wrote)",
                allowed,
            )
        raise BadInput(
            parameter, f"{str(path)!r} holds the output of 'foamshear {old_command}'", allowed
        )
    if legacy is not None and legacy(path):
        return Claim(path, command, params, "same")
    if overwrite:
        return Claim(path, command, params, "overwrite")
    names = sorted(p.name for p in path.iterdir())
    if (path / "store.json").is_file():  # a store has no command record of its own
        raise BadInput(parameter, f"{str(path)!r} is a sweep store", allowed)
    listed = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "")
    raise BadInput(
        parameter, f"{str(path)!r} holds files foamshear did not write ({listed})", allowed
    )


def file_output(path: Path, parameter: str = "--output", what: str = "a file name") -> Path:
    """``path`` if a file may be written there, else `BadInput`: a file output goes into an
    existing folder (a folder output is created with its parents, `Claim.write_record`)."""
    if path.is_dir():
        raise BadInput(parameter, f"{str(path)!r} is a folder", what)
    if not path.parent.is_dir():
        missing = f"folder {str(path.parent)!r} does not exist"
        raise BadInput(parameter, missing, f"{what} in an existing folder")
    return path


def claim_file(path: Path, overwrite: bool, parameter: str = "--output") -> None:
    """A file output: refused if it exists (or is a folder), unless ``overwrite``."""
    file_output(path, parameter)
    if path.exists() and not overwrite:
        raise BadInput(parameter, f"{str(path)!r} exists", "a new file name, or --overwrite")


# ------------------------------------------------------------------------------------------------
# Messages: stdout for results, stderr for notes and progress, a log file for everything
# ------------------------------------------------------------------------------------------------
@dataclass
class Session:
    """The messages of one command: ``quiet`` drops the notes and progress; ``log_file``
    receives every line with its time (written from `start` on, so that rejected input writes
    nothing)."""

    quiet: bool = False
    log_file: Path | None = None
    console: Console = field(default_factory=lambda: Console(stderr=True, highlight=False))
    #: What the interrupt message says (set by the command as it goes).
    where: Callable[[], str] = lambda: "interrupted; run the same command again to start over"
    #: The output folder whose record the command wrote (marked failed if the run fails).
    claim: Claim | None = None
    _pending: list[str] = field(default_factory=list)
    _started: bool = False

    def _log(self, line: str) -> None:
        stamped = f"{time.strftime('%Y-%m-%d %H:%M:%S')} {line}"
        if self.log_file is None:
            return
        if not self._started:
            self._pending.append(stamped)
            return
        with self.log_file.open("a") as f:
            f.write(stamped + "\n")

    def start(self) -> None:
        """Input validated: from now on the log file is written."""
        if self._started:
            return
        self._started = True
        pending, self._pending = self._pending, []
        if self.log_file is not None and pending:
            with self.log_file.open("a") as f:
                f.write("\n".join(pending) + "\n")

    def note(self, line: str) -> None:
        """A note on stderr (not with ``--quiet``)."""
        if not self.quiet:
            self.console.print(line, markup=False, soft_wrap=True)
        self._log(line)

    def result(self, line: str) -> None:
        """A result line on stdout (always)."""
        typer.echo(line)
        self._log(line)

    def error(self, line: str) -> None:
        """An error or interrupt line on stderr (always)."""
        typer.echo(line, err=True)
        self._log(line)

    @contextmanager
    def status(self, line: str) -> Iterator[None]:
        """Work under way: a spinner with ``line`` in a terminal (gone when done), the log."""
        self._log(line)
        if self.quiet or not sys.stderr.isatty():
            yield
            return
        with self.console.status(escape(line)):
            yield

    @contextmanager
    def step_progress(self, label: str) -> Iterator[Callable[[int, int], None]]:
        """A progress bar over engine steps; the speed counts the steps of this call only."""
        from rich.progress import (
            BarColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        start = time.perf_counter()
        first: list[int] = []

        def rate(done: int) -> str:
            if not first:
                first.append(done)
                return ""
            elapsed = max(time.perf_counter() - start, 1e-9)
            return f"{(done - first[0]) / elapsed:,.0f} steps/s"

        if self.quiet or not sys.stderr.isatty():  # no bar where it cannot be redrawn

            def silent(done: int, total: int) -> None:
                check_interrupt()

            yield silent
            return
        columns = (
            TextColumn(f"{escape(label)}"),
            BarColumn(),
            TextColumn("{task.completed:,.0f}/{task.total:,.0f} steps"),
            TextColumn("{task.fields[rate]}"),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
        )
        with Progress(*columns, console=self.console) as bar:
            task = bar.add_task(label, total=1, rate="")

            def update(done: int, total: int) -> None:
                bar.update(task, completed=done, total=total, rate=rate(done))
                check_interrupt()

            yield update

    @contextmanager
    def point_progress(
        self, label: str, total: int
    ) -> Iterator[Callable[[int, int, dict[str, Any]], None]]:
        """A progress bar over state points (failures counted), for ``run_sweep(progress=...)``."""
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        failed = 0

        def count(result: dict[str, Any]) -> None:
            nonlocal failed
            if result.get("status") == "failed":
                failed += 1
                self.note(f"failed {result['key']}: {result.get('error', '?')}")

        if self.quiet or not sys.stderr.isatty():  # no bar where it cannot be redrawn

            def silent(done: int, n: int, result: dict[str, Any]) -> None:
                count(result)

            yield silent
            return
        columns = (
            TextColumn(escape(label)),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("points"),
            TextColumn("{task.fields[failed]}"),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
        )
        with Progress(*columns, console=self.console) as bar:
            task = bar.add_task(label, total=max(total, 1), failed="")

            def update(done: int, n: int, result: dict[str, Any]) -> None:
                count(result)
                bar.update(
                    task, completed=done, total=n, failed=f"{failed} failed" if failed else ""
                )

            yield update


_SESSION = threading.local()


def session() -> Session:
    """The session of the command that is running (a quiet-less one outside commands)."""
    s = getattr(_SESSION, "current", None)
    if s is None:
        s = Session()
        _SESSION.current = s
    return s


# ------------------------------------------------------------------------------------------------
# Interrupts
# ------------------------------------------------------------------------------------------------
class Interrupted(BaseException):
    """SIGINT or SIGTERM arrived (a BaseException, like KeyboardInterrupt: ``except Exception``
    in the library does not swallow it)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@dataclass
class _Signals:
    received: int | None = None
    defer: int = 0


_STATE = _Signals()


def _handler(signum: int, frame: Any) -> None:
    """Record the signal; raise `Interrupted` at once unless compiled code may be running, where
    the next `check_interrupt` (between chunks of engine steps) raises it."""
    first = _STATE.received is None
    _STATE.received = _STATE.received or signum
    _quiet_shutdown()  # what closes next (a Dask cluster) has nothing to tell the user
    _stop_children()
    if _STATE.defer == 0 or not first:
        raise Interrupted(signum)


def check_interrupt() -> None:
    """Raise `Interrupted` if a signal arrived while interrupts were deferred."""
    if _STATE.received is not None:
        raise Interrupted(_STATE.received)


@contextmanager
def deferred() -> Iterator[None]:
    """Inside: a signal is only recorded; the progress callbacks raise it between chunks of
    engine steps (raising inside a call into compiled code would corrupt it)."""
    _STATE.defer += 1
    try:
        yield
    finally:
        _STATE.defer -= 1
    check_interrupt()


@contextmanager
def _signals_handled() -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    _STATE.received, _STATE.defer = None, 0
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        _STATE.received, _STATE.defer = None, 0


def _quiet_shutdown() -> None:
    """After an interrupt, the Dask cluster's shutdown notes are not the user's business (nor
    the complaints of objects collected once its event loop is closed)."""
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    sys.unraisablehook = lambda unraisable: None


def _stop_children() -> None:
    """Kill this process's worker processes (a LocalCluster's) at once: their task stops where
    a checkpoint or an atomic record write leaves nothing half-done, and a killed process says
    nothing, where a worker asked to close mid-task waits, warns and is killed all the same."""
    import psutil  # a dependency of dask.distributed

    for child in psutil.Process().children():
        with contextlib.suppress(Exception):
            if "spawn_main" in " ".join(child.cmdline()):  # the workers, not the tracker
                child.kill()


def _is_simulation_error(exc: BaseException) -> bool:
    """Whether ``exc`` is the engine's `SimulationError` (looked up where it is defined, if it
    was imported: a command that never ran the engine does not import it to find out)."""
    engine = sys.modules.get("foamshear.engine.engine")
    return engine is not None and isinstance(exc, engine.SimulationError)


def command(fn: F) -> F:
    """Wrap a command: its session (``quiet``, ``log_file`` parameters), its signal handlers,
    and one line for bad input (exit 2), an interrupt (128 + signal) or a failed run (exit 1)."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        log_file = kwargs.get("log_file")
        s = Session(quiet=bool(kwargs.get("quiet", False)))
        _SESSION.current = s
        try:
            if log_file is not None:  # checked before the command writes anything
                file_output(Path(log_file), "--log-file", "a file")
                s.log_file = Path(log_file)
            with _signals_handled():
                try:
                    result = fn(*args, **kwargs)
                    _STATE.defer += 1  # done: a signal from now on is recorded, not raised
                    return result
                except Interrupted as exc:
                    _quiet_shutdown()
                    s.start()
                    s.error(s.where())
                    raise typer.Exit(128 + exc.signum) from None
                except Exception as exc:
                    if _STATE.received is None:
                        raise
                    _quiet_shutdown()  # the signal broke compiled code or a worker: still it
                    s.start()
                    s.error(s.where())
                    raise typer.Exit(128 + _STATE.received) from exc
        except BadInput as exc:
            s.error(exc.line)
            raise typer.Exit(2) from None
        except Exception as exc:
            if not _is_simulation_error(exc):
                raise
            s.start()
            if s.claim is not None:  # the same command may replace it, with any parameters
                s.claim.write_record(failed=str(exc))
            s.error(f"error: run: {exc}")
            raise typer.Exit(1) from None
        finally:
            _SESSION.current = None

    return wrapper  # type: ignore[return-value]


# ------------------------------------------------------------------------------------------------
# The entry point: click's usage errors in the same one-line format
# ------------------------------------------------------------------------------------------------
def _is_option(p: Any) -> bool:
    return any(str(o).startswith("-") for o in getattr(p, "opts", []))


def _param_name(p: Any) -> str:
    """How the user names a parameter: its longest flag, or an argument's metavar."""
    if _is_option(p):
        return str(max(p.opts, key=len))
    name = getattr(p, "human_readable_name", None) or getattr(p, "name", None) or "?"
    return str(name).upper()


def _number_kind(param: Any) -> str | None:
    """What option ``param`` takes, if a number: "a number" or "an integer" (else None)."""
    import typing

    annotation = getattr(getattr(param, "type_descriptor", None), "annotation", None)
    types = set(typing.get_args(annotation)) | {annotation}
    name = getattr(getattr(param, "type", None), "name", None)  # click's own types
    types |= {{"integer": int, "float": float}.get(str(name))}
    if int in types:
        return "an integer"
    if float in types:
        return "a number"
    return None


def _usage_line(exc: click_exceptions.UsageError) -> str:
    """A usage error of click (unknown option, unconvertible value, missing one) as one line."""
    ctx = exc.ctx
    params = ctx.command.params if ctx is not None else []
    options = [
        o
        for p in params
        if _is_option(p) and not getattr(p, "hidden", False)
        for o in p.opts
        if o.startswith("--")
    ]
    if isinstance(exc, click_exceptions.NoSuchOption):
        near = sorted(exc.possibilities or [])
        what = f"no such option (did you mean {' or '.join(near)}?)" if near else "no such option"
        return BadInput(exc.option_name, what, ", ".join(options) or "none").line
    if isinstance(exc, click_exceptions.MissingParameter) and exc.param is not None:
        helped = getattr(exc.param, "help", None)  # an argument's help says what it is
        return BadInput(_param_name(exc.param), "missing", helped or "see --help").line
    if isinstance(exc, click_exceptions.BadParameter) and exc.param is not None:
        number = _number_kind(exc.param)
        if number is not None:  # a word where a number goes: say so as `Num.check` does
            rule = _rule_of(ctx, str(exc.param.name))
            allowed = rule.allowed() if isinstance(rule, Num) else number
            errors = getattr(exc.__cause__, "errors", None)
            value = errors()[0].get("input") if callable(errors) and errors() else None
            shown = f"{_show(value)} is" if value is not None else "the value is"
            what = f"{shown} not {number}"
            return BadInput(_param_name(exc.param), what, allowed).line
        ptype = getattr(exc.param, "type", None)
        info = getattr(getattr(exc.param, "type_descriptor", None), "parameter_info", None)
        if getattr(info, "file_okay", True) is False:  # a path option (typer's own types)
            allowed = "a folder"
        elif getattr(info, "dir_okay", True) is False:
            allowed = "a file"
        else:
            allowed = f"a {getattr(ptype, 'name', 'value')}"
        return BadInput(_param_name(exc.param), exc.message.rstrip("."), allowed).line
    where = ctx.command_path if ctx is not None else "foamshear"
    message = exc.format_message()
    unknown = re.match(r"No such command '([^']*)'\.(?: Did you mean '([^']*)'\?)?", message)
    commands = getattr(getattr(ctx, "command", None), "commands", None)
    if unknown is not None and commands:  # click's wording, as this module's one line
        hint = f" (did you mean {unknown[2]!r}?)" if unknown[2] else ""
        names = ", ".join(sorted(n for n, c in commands.items() if not c.hidden))
        return BadInput(where, f"no such command {unknown[1]!r}{hint}", names).line
    return BadInput(where, message.rstrip("."), f"see {where} --help").line


def _ignore_signals() -> None:
    """SIGINT and SIGTERM ignored from here to the exit (the interpreter's shutdown), so that a
    finished command's exit status stays its own."""
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)


def main(app: typer.Typer, args: Sequence[str] | None = None) -> None:
    """Run the command line and exit with its status (usage errors: one line, status 2)."""
    cmd = typer.main.get_command(app)
    try:
        code = cmd.main(args=args, prog_name="foamshear", standalone_mode=False)
        _ignore_signals()  # the command has finished: a late Ctrl-C changes nothing
    except click_exceptions.UsageError as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":  # a group without its command: its help
            typer.echo(exc.format_message(), err=True)
        else:
            typer.echo(_usage_line(exc), err=True)
        sys.exit(2)
    except typer.Abort:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except click_exceptions.ClickException as exc:
        typer.echo(f"error: {exc.format_message()}", err=True)
        sys.exit(exc.exit_code)
    sys.exit(code if isinstance(code, int) else 0)


# ------------------------------------------------------------------------------------------------
# Input files
# ------------------------------------------------------------------------------------------------
_PACKING_ALLOWED = (
    "a packing written by 'foamshear pack', or a 2D GSD frame with positions, diameters, a box "
    "and particle types named bottom, interior and top"
)


def read_packing(path: Path, parameter: str = "--packing") -> Any:
    """The packing in a GSD file, or `BadInput` saying what the file lacks.

    A file of another tool is read if it carries positions, diameters, a box and the wall roles
    (particle types named ``bottom``, ``interior``, ``top``, in any order).
    """
    import gsd.fl
    import gsd.hoomd
    import numpy as np

    from foamshear.model.packing import ROLE_NAMES, Packing

    existing_file(parameter, path, _PACKING_ALLOWED)
    where = repr(str(path))
    try:
        with gsd.hoomd.open(path, "r") as traj:
            if len(traj) == 0:
                raise BadInput(parameter, f"{where} holds no frame", _PACKING_ALLOWED)
            frame = traj[0]
            log = dict(frame.log)
            present = {
                name: traj.file.chunk_exists(frame=0, name=chunk)
                for name, chunk in (
                    ("positions", "particles/position"),
                    ("diameters", "particles/diameter"),
                    ("box", "configuration/box"),
                )
            }
    except BadInput:
        raise
    except Exception as exc:  # gsd raises RuntimeError, OSError, ... on a corrupt file
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BadInput(
            parameter, f"{where} is not a readable GSD file ({reason})", _PACKING_ALLOWED
        ) from None
    if "foamshear/position" in log:
        try:
            return Packing.load(path)
        except ValueError as exc:
            raise BadInput(parameter, f"{where}: {exc}", _PACKING_ALLOWED) from None
    types = list(frame.particles.types)
    roles_ok = set(ROLE_NAMES) <= set(types)
    missing = [name for name, ok in present.items() if not ok]
    if not roles_ok:
        missing.append(f"wall roles (particle types {types} instead of bottom, interior, top)")
    if missing:
        raise BadInput(parameter, f"{where} has no {' and no '.join(missing)}", _PACKING_ALLOWED)
    box = frame.configuration.box
    lx, ly = float(box[0]), float(box[1]) / 1.25
    p = np.asarray(frame.particles.position, np.float64)
    positions = np.column_stack([p[:, 0] + lx / 2, p[:, 1] + ly / 2])
    roles = np.array(
        [
            ROLE_NAMES.index(types[t]) if types[t] in ROLE_NAMES else -1
            for t in frame.particles.typeid
        ],
        np.int8,
    )
    try:
        return Packing(positions, np.asarray(frame.particles.diameter, np.float64), roles, (lx, ly))
    except ValueError as exc:
        raise BadInput(parameter, f"{where}: {exc}", _PACKING_ALLOWED) from None


def file_digest(path: Path) -> str:
    """SHA-256 (first 16 hex digits) of a file: an input's identity in a command's record."""
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]
