"""Every command's --help says what each option means and shows its default.

Each console script of pyproject.toml is run up to its argument parsing; the parser it
built (and every sub-command's) is then read option by option.
"""

from __future__ import annotations

import argparse
import importlib
import tomllib
from pathlib import Path

import pytest

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"
SCRIPTS: dict[str, str] = tomllib.loads(PYPROJECT.read_text())["project"]["scripts"]
_NO_DEFAULT_TO_SHOW = (None, False, [], argparse.SUPPRESS)


class _ParserBuilt(Exception):
    def __init__(self, parser: argparse.ArgumentParser) -> None:
        super().__init__(parser.prog)
        self.parser = parser


def _stop_at_parsing(parser: argparse.ArgumentParser, *args: object, **kwargs: object) -> None:
    raise _ParserBuilt(parser)


def built_parser(target: str, monkeypatch: pytest.MonkeyPatch) -> argparse.ArgumentParser:
    """The parser the console script `module:function` builds when run with --help."""
    module_name, function_name = target.split(":")
    main = getattr(importlib.import_module(module_name), function_name)
    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", _stop_at_parsing)
    monkeypatch.setattr(argparse.ArgumentParser, "parse_known_args", _stop_at_parsing)
    try:
        main(["--help"])
    except _ParserBuilt as built:
        return built.parser
    raise AssertionError(f"{target} returned without parsing its arguments")


def help_problems(parser: argparse.ArgumentParser, name: str) -> list[str]:
    """Options (and positionals) of `parser` and its sub-commands without a help text, or
    with a default that --help does not show."""
    problems = []
    formatter = parser._get_formatter()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for command, sub_parser in action.choices.items():
                problems += help_problems(sub_parser, f"{name} {command}")
            continue
        if isinstance(action, argparse._HelpAction):
            continue
        label = f"{name} {'/'.join(action.option_strings) or action.dest}"
        if not action.help:
            problems.append(f"{label}: no help")
        elif action.default not in _NO_DEFAULT_TO_SHOW and "default" not in (
            formatter._expand_help(action)
        ):
            problems.append(f"{label}: default {action.default!r} not shown")
    return problems


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_help_explains_every_option_and_default(
    script: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    parser = built_parser(SCRIPTS[script], monkeypatch)

    assert help_problems(parser, script) == []


def test_the_check_finds_an_option_without_help() -> None:
    parser = argparse.ArgumentParser(prog="demo")
    parser.add_argument("--size", type=int, default=3)
    parser.add_argument("--name", default="x", help="a name")

    assert help_problems(parser, "demo") == [
        "demo --size: no help",
        "demo --name: default 'x' not shown",
    ]
