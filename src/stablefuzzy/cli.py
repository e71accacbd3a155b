"""Command line of stablefuzzy: a thin layer over the library.

Every error caused by bad input is printed as one line on stderr and exits with code 2 (never a traceback).
"""

from __future__ import annotations

import sys

import click

from stablefuzzy import __version__
from stablefuzzy.errors import StableFuzzyError


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="stablefuzzy")
def app() -> None:
    """Design, certify, simulate and compare stable fuzzy controllers for AGV steering."""


def main(argv: list[str] | None = None) -> int:
    """Run the command line; turn library errors into one line on stderr and exit code 2."""
    try:
        app.main(args=argv, prog_name="stablefuzzy", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.ClickException as exc:
        click.echo(f"stablefuzzy: error: {exc.format_message()}", err=True)
        return 2
    except click.exceptions.Abort:
        click.echo("stablefuzzy: aborted", err=True)
        return 130
    except (StableFuzzyError, OSError, ValueError) as exc:
        click.echo(f"stablefuzzy: error: {exc}", err=True)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
