"""Helpers shared by the ``ascent`` commands: parsing, defaults, the output folder (progress:
cli.progress)."""

from __future__ import annotations

import argparse
import sys
from typing import Any, NoReturn

from robust_ascent.config import load_config, with_law
from robust_ascent.config.io import printable
from robust_ascent.errors import ConfigError, DesignError
from robust_ascent.guidance import LAWS, PAPER_PITCH_PROGRAM, law_of
from robust_ascent.report.output import OutputFolder, check_output_folder, listing

EXIT_USAGE = 2


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (no usage dump) and exit status 2."""

    def error(self, message: str) -> NoReturn:
        print(f"error: {printable(message)} (see '{self.prog} --help')", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def parse_design(text: str, law: Any = None) -> tuple[float, ...]:
    """'V1,V2,...' in the law's order, or 'NAME=V,...' by the law's design names, -> floats,
    with a one-line error naming what is wrong (default law: the paper's eq. 2)."""
    law = law or PAPER_PITCH_PROGRAM
    names = law.design_names
    parts = [p.strip() for p in text.split(",")]
    if any("=" in p for p in parts):
        given: dict[str, str] = {}
        for part in parts:
            name, _, value = part.partition("=")
            if name.strip() in given:
                raise DesignError(f"--design '{text}': {name.strip()} is given twice")
            given[name.strip()] = value.strip()
        unknown = [n for n in given if n not in names]
        if unknown or len(given) != len(names):
            raise DesignError(f"--design '{text}': law '{law.name}' takes "
                              f"{', '.join(names)}, each once")
        parts = [given[n] for n in names]
    if len(parts) != len(names):
        raise DesignError(f"--design '{text}': law '{law.name}' takes {len(names)} numbers "
                          f"{','.join(n.upper() for n in names)}")
    values = []
    for name, part in zip(names, parts, strict=True):
        try:
            values.append(float(part))
        except ValueError:
            raise DesignError(f"--design: {name} '{part}' is not a number") from None
    return tuple(values)


def load_cli_config(args: argparse.Namespace) -> Any:
    """The --config file (or the --vehicle, or the default), with --law applied."""
    config_file = getattr(args, "config", None)
    vehicle = getattr(args, "vehicle", None)
    if config_file is not None and vehicle is not None:
        raise DesignError("--config and --vehicle: give one of them")
    cfg = load_config(config_file, vehicle=vehicle)
    law = getattr(args, "law", None)
    if law is not None:
        if law not in LAWS:
            raise DesignError(f"--law {law}: choose one of {', '.join(LAWS)}")
        cfg = with_law(cfg, law)
    return cfg


def config_and_design(args: argparse.Namespace) -> tuple[Any, tuple[float, ...]]:
    """The configuration (--config/--vehicle, --law) and the --design (or the law's basic
    design)."""
    cfg = load_cli_config(args)
    law = law_of(cfg)
    design = (tuple(float(v) for v in law.basic_design(cfg)) if args.design is None
              else parse_design(args.design, law))
    return cfg, design


def check_out(args: argparse.Namespace, allow: tuple[str, ...] = ()) -> None:
    """Before any work: --out must be able to take the results (and, unless --overwrite,
    hold none)."""
    if args.out is None and getattr(args, "overwrite", False):
        raise DesignError("--overwrite applies to the results in --out: give --out DIR")
    if args.out is not None:
        check_output_folder(args.out, overwrite=args.overwrite, label="--out",
                            overwrite_hint="give --overwrite", allow=allow)


def write_out(args: argparse.Namespace, write: Any) -> None:
    """Stage ``write(folder)`` into --out, all or nothing, and say what was written."""
    staged = OutputFolder(args.out, overwrite=args.overwrite)
    try:
        with staged as folder:
            write(folder)
    except OSError as exc:
        raise ConfigError(f"--out {args.out}: cannot write there "
                          f"({exc.strerror or exc})") from None
    say_written(args.out, staged.written, staged.kept)


def say_written(out: Any, names: list[str], kept: list[str] | None = None) -> None:
    """One line on stderr (stdout may be JSON): where the files went, and which."""
    shown = listing(names) if len(names) > 8 else ", ".join(names)
    print(printable(f"wrote {len(names)} file{'s' if len(names) != 1 else ''} to {out}: "
                    f"{shown}" + (f"; your files of the same names were kept as "
                                  f"{listing(kept)}" if kept else "")), file=sys.stderr)
