"""The ``earthpressure`` command line (also ``python -m earthpressure``).

Built on typer only (recent typer releases ship their own copy of click; importing the
separate ``click`` package here would mix two incompatible copies).

Exit codes: 0 success; 1 a mechanism or run failed; 2 bad usage, a bad scene or a
back-end whose extra is not installed; 130 interrupted. Errors are one line on stderr;
``--verbose`` adds the traceback.
JSON goes to stdout only.
"""

from __future__ import annotations

import errno
import os
import sys
import traceback
from typing import Any

import typer
from typer.core import TyperGroup

from earthpressure.errors import (
    BackendUnavailableError,
    ConfigurationError,
    EarthPressureError,
    PluginNotFoundError,
)

__all__ = ["app", "build_app", "main"]


#: Longest value quoted in an error message; a longer one is cut and its length given.
MAX_QUOTED = 60


def brief(value: Any, limit: int = MAX_QUOTED) -> str:
    """``repr(value)``, cut to ``limit`` characters with the full length stated (a 100 MB
    string in a scene is not echoed)."""
    text = repr(value)
    if len(text) <= limit:
        return text
    size = f"{len(value)} characters" if isinstance(value, str) else f"{len(text)} characters"
    return f"{text[: limit - 1]}… ({size})"


def _parameter_model(title: str) -> Any:
    """The parameter model (a DEM experiment's specification, a law's or a mechanism's
    parameters) named ``title``, or None."""
    from earthpressure.core.interfaces import ParameterModel

    todo = list(ParameterModel.__subclasses__())
    while todo:
        cls = todo.pop()
        if cls.__name__ == title:
            return cls
        todo.extend(cls.__subclasses__())
    return None


def _bounds(info: Any, name: str) -> str:
    """``lo <= name <= hi`` from a pydantic field's metadata ("" without bounds)."""
    lo = hi = ""
    for m in getattr(info, "metadata", ()):
        for attr, side, op in (("ge", 0, "<="), ("gt", 0, "<"), ("le", 1, "<="), ("lt", 1, "<")):
            v = getattr(m, attr, None)
            if v is not None:
                s = f"{v:g}" if isinstance(v, float) else str(v)
                if side == 0:
                    lo = f"{s} {op} "
                else:
                    hi = f" {op} {s}"
    return f"{lo}{name}{hi}" if lo or hi else ""


def _what_is_invalid(title: str) -> str:
    """ "scene", "retaining-wall specification" (a DEM experiment's, by its kind), or the
    model's name."""
    if title == "Scene":
        return "scene"
    model = _parameter_model(title)
    kind = model.model_fields.get("kind") if model is not None else None
    if kind is not None and isinstance(kind.default, str):
        return f"{kind.default} specification"
    return title


def _validation_lines(exc: Any) -> list[str]:
    """One phrase per pydantic error: field, value, what is wrong and the valid range."""
    from earthpressure.core.models import scene_field

    model = None if exc.title == "Scene" else _parameter_model(exc.title)
    lines = []
    for err in exc.errors():
        loc = ".".join(str(x) for x in err.get("loc", ()))
        msg = err.get("msg", "")
        inp = err.get("input")
        where = loc or "scene"
        rng = ""
        if model is not None:  # a DEM specification or a plugin's parameters
            info = model.model_fields.get(loc)
            if info is not None:
                valid = ", ".join(x for x in (info.description, _bounds(info, loc)) if x)
                rng = f" (valid: {valid})" if valid else ""
        else:
            info = scene_field(loc) if loc else None
            if info is not None and info.description:
                rng = f" (valid: {info.description})"
        if isinstance(inp, dict | list):
            lines.append(f"{where}: {msg}{rng}")
        else:
            lines.append(f"{where} = {brief(inp)}: {msg}{rng}")
    return lines


#: typer's (vendored click's) own exceptions: Exit, Abort and usage errors pass through.
_CONTROL_FLOW: tuple[type[BaseException], ...] = (
    typer.Exit,
    typer.Abort,
    *(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException"),
)


def _origin(exc: BaseException) -> str:
    """ " in module M" for the innermost frame of the traceback, to name a faulty plugin."""
    tb = exc.__traceback__
    module = None
    while tb is not None:
        module = tb.tb_frame.f_globals.get("__name__", module)
        tb = tb.tb_next
    return f" in {module}" if module else ""


#: Core sub-commands, imported only when invoked (or listed by ``-h``): the module
#: and function of each. Plugins' sub-commands come from the plugin host, as lazily.
CORE_COMMANDS: dict[str, str] = {
    "solve": "earthpressure.cli.commands:solve_cmd",
    "compare": "earthpressure.cli.commands:compare_cmd",
    "sweep": "earthpressure.cli.commands:sweep_cmd",
    "curve": "earthpressure.cli.commands:curve_cmd",
    "report": "earthpressure.cli.report:report_cmd",
    "calibrate": "earthpressure.cli.calibrate:calibrate_command",
    "plugins": "earthpressure.cli.commands:plugins_cmd",
    "schema": "earthpressure.cli.commands:schema_cmd",
}


class _Group(TyperGroup):
    """Turns earthpressure and pydantic errors into one line and an exit code, and
    loads sub-commands lazily: a run builds only the command it invokes."""

    mount_plugins = True

    def __init__(self, *args: Any, **kw: Any) -> None:
        super().__init__(*args, **kw)
        #: plugin commands that failed to load: name -> the one-line reason
        self.broken: dict[str, str] = {}

    def _plugin_commands(self) -> dict[str, tuple[Any, str, str]]:
        if not self.mount_plugins:
            return {}
        import warnings

        from earthpressure.core.manager import default_host

        try:
            host = default_host()
            return {
                n: (spec.app, spec.help, str(host.commands.provider(n)))
                for n, spec in host.commands.items()
            }
        except EarthPressureError as exc:  # the core commands still work (and say why)
            warnings.warn(f"plugin commands are not available: {exc}", stacklevel=2)
            return {}

    def list_commands(self, ctx: Any) -> list[str]:
        names = {*super().list_commands(ctx), *CORE_COMMANDS, *self._plugin_commands()}
        return sorted(names)

    def get_command(self, ctx: Any, cmd_name: str) -> Any:
        if cmd_name not in self.commands and cmd_name not in self.broken:
            if cmd_name in CORE_COMMANDS:
                self.commands[cmd_name] = _load_command(CORE_COMMANDS[cmd_name], cmd_name, "")
            else:
                plugin = self._plugin_commands().get(cmd_name)
                if plugin is not None:
                    self._load_plugin_command(cmd_name, *plugin)
        return super().get_command(ctx, cmd_name)

    def _load_plugin_command(self, name: str, target: Any, help_: str, provider: str) -> None:
        """A plugin's command, or (a plugin's fault) a warning naming it and no command."""
        import warnings

        try:
            self.commands[name] = _load_command(target, name, help_)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:
            why = f"{type(exc).__name__}: {exc}"
            self.broken[name] = f"command {name!r} of {provider} cannot be loaded: {why}"
            warnings.warn(f"{self.broken[name]}; it was skipped", stacklevel=3)

    def resolve_command(self, ctx: Any, args: list[str]) -> Any:
        if args:
            self.get_command(ctx, args[0])  # loads it, or records why it cannot be loaded
            if args[0] in self.broken:
                from earthpressure.errors import PluginError

                raise PluginError(self.broken[args[0]])
        return super().resolve_command(ctx, args)

    def main(self, *args: Any, **kw: Any) -> Any:
        """click's main, but a usage error is one line on stderr (``error: ...``), exit 2."""
        import importlib

        click: Any = importlib.import_module("typer._click")  # typer's own copy of click
        standalone_mode = kw.pop("standalone_mode", True)
        kw["standalone_mode"] = False
        try:
            rv = super().main(*args, **kw)
        except click.exceptions.NoArgsIsHelpError as exc:
            exc.show()
            code = exc.exit_code
        except click.exceptions.ClickException as exc:
            hint = ""
            ctx = getattr(exc, "ctx", None)
            if isinstance(exc, click.exceptions.UsageError) and ctx is not None:
                hint = f" (see {ctx.command_path} -h)"
            typer.echo(f"error: {exc.format_message()}{hint}", err=True)
            code = exc.exit_code
        except typer.Abort:
            typer.echo("error: aborted", err=True)
            code = 1
        else:
            code = rv if isinstance(rv, int) else 0
        if standalone_mode:
            sys.exit(code)
        return code

    def invoke(self, ctx: Any) -> Any:
        from pydantic import ValidationError

        # typer's own control-flow exceptions (Exit, Abort, usage errors) pass through
        try:
            return super().invoke(ctx)
        except ValidationError as exc:
            what = _what_is_invalid(exc.title)
            _fail(ctx, f"error: invalid {what}: " + "; ".join(_validation_lines(exc)), 2)
        except (ConfigurationError, PluginNotFoundError, BackendUnavailableError) as exc:
            _fail(ctx, f"error: {exc}", 2)
        except EarthPressureError as exc:
            _fail(ctx, f"error: {exc}", 1)
        except KeyboardInterrupt as exc:  # Ctrl-C 130, SIGTERM 143, SIGHUP 129
            typer.echo(_interrupted(exc), err=True)
            ctx.exit(int(getattr(exc, "exit_code", 130)))
        except OSError as exc:
            if exc.errno == errno.EPIPE:  # `earthpressure ... | head`: stop quietly
                sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - flushed at exit
                ctx.exit(1)
            _fail(ctx, f"error: {exc}", 1)
        except _CONTROL_FLOW:
            raise
        except Exception as exc:  # a bug, ours or a plugin's: still one line and exit 1
            where = _origin(exc)
            message = (
                f"error: internal error{where}: {type(exc).__name__}: {exc} "
                "(rerun with --verbose for the traceback)"
            )
            _fail(ctx, message, 1)


def _interrupted(exc: BaseException) -> str:
    """What an interrupt stopped and what it saved (``checkpoint`` and ``saved_nothing``
    are set on the exception by the DEM runs)."""
    what = str(exc) if str(exc) else "SIGINT"
    line = f"interrupted ({what})"
    checkpoint = getattr(exc, "checkpoint", None)
    if checkpoint is not None:
        line += f": checkpoint written to {checkpoint}; continue with --resume {checkpoint}"
    elif getattr(exc, "saved_nothing", None):
        line += f": nothing was saved ({exc.saved_nothing})"  # type: ignore[attr-defined]
    return line


def _fail(ctx: Any, message: str, code: int) -> None:
    """In an ``except`` block: the traceback with ``--verbose``, the one-line message on
    stderr, then exit with ``code``."""
    if ctx.meta.get("earthpressure.verbose"):
        traceback.print_exc()
    typer.echo(message, err=True)
    ctx.exit(code)


def _load_command(target: Any, name: str, help_: str) -> Any:
    """A click command from a typer app or a command function, or from the string
    ``"module:attribute"`` naming either."""
    if isinstance(target, str):
        import importlib

        module, _, attr = target.partition(":")
        target = getattr(importlib.import_module(module), attr or "app")
    if not isinstance(target, typer.Typer):
        fn = target
        target = typer.Typer(
            add_completion=False, pretty_exceptions_enable=False, rich_markup_mode=None
        )
        target.command(name)(fn)
    cmd = typer.main.get_command(target)
    cmd.name = name
    if help_ and not cmd.help:
        cmd.help = help_
    if cmd.help and not cmd.short_help:  # the first line, whole (the list wraps it)
        cmd.short_help = cmd.help.strip().splitlines()[0].rstrip(".")
    return cmd


def _version(value: bool) -> None:
    if value:
        from earthpressure import __version__

        typer.echo(f"earthpressure {__version__}")
        raise typer.Exit()


def build_app(*, mount_plugins: bool = True) -> typer.Typer:
    """The typer app; sub-commands (core and plugins') are built lazily when invoked."""
    app = typer.Typer(
        cls=_Group,
        name="earthpressure",
        help="Lateral earth pressure on retaining walls: Rankine, Coulomb, narrow-backfill "
        "passive wedges with strain softening, and a 2D DEM back-end.",
        no_args_is_help=True,
        context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 120},
        pretty_exceptions_enable=False,
        add_completion=False,
        rich_markup_mode=None,
    )

    @app.callback()
    def _root(
        ctx: typer.Context,
        version: bool = typer.Option(
            False, "--version", callback=_version, is_eager=True, help="Print the version."
        ),
        verbose: bool = typer.Option(False, "--verbose", "-v", help="Tracebacks on errors."),
    ) -> None:
        ctx.meta["earthpressure.verbose"] = verbose

    if not mount_plugins:
        app.info.cls = _WithoutPlugins
    return app


class _WithoutPlugins(_Group):
    mount_plugins = False


def _one_line_warning(message, category, filename, lineno, line=None):  # type: ignore[no-untyped-def]
    return f"warning: {message}\n"


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point."""
    import warnings

    warnings.formatwarning = _one_line_warning
    try:
        app = build_app()
    except EarthPressureError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(1) from None
    app(args=argv, prog_name="earthpressure")


def __getattr__(name: str) -> Any:
    if name == "app":
        return build_app()
    raise AttributeError(name)
