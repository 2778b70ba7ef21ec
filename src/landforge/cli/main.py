"""The ``landforge`` command group and its error policy.

A user mistake (bad option, bad recipe, bad file) prints one line to stderr and
exits 2; an internal error prints one line and exits 1 (set ``LANDFORGE_DEBUG=1``
for the traceback). Successful commands exit 0.
"""

from __future__ import annotations

import os
import sys
import traceback
from typing import Any

import click

from landforge import __version__
from landforge.core.errors import LandforgeError

EXIT_USAGE = 2
EXIT_INTERNAL = 1


def fail(message: str, code: int = EXIT_USAGE) -> None:
    """Print ``landforge: error: message`` on one line to stderr and exit."""
    one_line = " ".join(str(message).split())
    click.echo(f"landforge: error: {one_line}", err=True)
    sys.exit(code)


class LandforgeGroup(click.Group):
    """A click group that turns every failure into one line and an exit status."""

    def main(self, *args: Any, **kwargs: Any) -> Any:
        kwargs["standalone_mode"] = False
        try:
            rv = super().main(*args, **kwargs)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.exceptions.Abort:
            fail("aborted", 130)
        except click.exceptions.NoArgsIsHelpError as exc:  # bare `landforge`: show the help
            click.echo(exc.ctx.get_help() if exc.ctx is not None else exc.format_message())
            sys.exit(0)
        except click.UsageError as exc:
            hint = f" (see `{exc.ctx.command_path} --help`)" if exc.ctx is not None else ""
            fail(exc.format_message() + hint)
        except click.ClickException as exc:
            fail(exc.format_message(), exc.exit_code)
        except LandforgeError as exc:
            fail(str(exc))
        except KeyboardInterrupt:
            fail("interrupted", 130)
        except Exception as exc:  # an internal error: one line, traceback on request
            if os.environ.get("LANDFORGE_DEBUG"):
                traceback.print_exc()
            fail(f"internal error: {type(exc).__name__}: {exc}", EXIT_INTERNAL)
        sys.exit(rv if isinstance(rv, int) else 0)


@click.group(cls=LandforgeGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="landforge")
def cli() -> None:
    """landforge: procedural terrain from TOML recipes.

    \b
    Start with:  landforge generate --preset default -o out/
    List stages: landforge stages
    """


def _register() -> None:
    from landforge.cli import analyze, batch, generate, info, presets, recipe_cmd, stages

    for mod in (generate, batch, presets, stages, recipe_cmd, info, analyze):
        cli.add_command(mod.command)


_register()


def main() -> None:
    """Console-script entry point."""
    cli.main(prog_name="landforge")


if __name__ == "__main__":
    main()
